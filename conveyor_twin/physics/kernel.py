"""The numba options of the physics kernels, and a disk cache that cannot go stale across files.

The kernels are inlined into the integrators (``inline="always"``: no call and no reference
counting of array arguments per evaluation), so the machine code cached for
``integrator.run_multirate`` contains the machine and feed kernels of other files. numba's own
cache keys a function's entry on its own file only (modification time and size): after an edit
of machine.py, integrator.py's cache would still load the old equations. Here every kernel's
cache entry is stamped with one digest of the contents of all :data:`KERNEL_MODULES`, so an edit
of any of them recompiles every kernel; test_kernel_cache.py checks this end to end.

Every module of physics/ that defines a kernel is listed in :data:`KERNEL_MODULES` (a test checks
that too); a kernel module imports kernels only from the listed ones.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Callable, Iterable

from numba import njit
from numba.core.caching import FunctionCache, IndexDataCacheFile

#: the files of physics/ whose code ends up in the compiled kernels
KERNEL_MODULES = (
    "layout.py",
    "kernel.py",
    "workspace.py",
    "rk4.py",
    "trig.py",
    "machine.py",
    "machine_solve.py",
    "feed.py",
    "model.py",
    "machine_step.py",
    "surface_interpolation.py",
    "feed_step.py",
    "integrator.py",
    "engineering.py",
)

#: numba options of the physics kernels. ``fastmath`` lets LLVM contract and reassociate (the
#: particle loops vectorise); the result is still deterministic for a given build.
KERNEL_OPTIONS = dict(
    nogil=True,
    inline="always",
    error_model="numpy",
    fastmath={"nsz", "arcp", "contract", "reassoc"},
)
#: for the finiteness check: no fastmath, under which LLVM may fold a NaN test away
CHECK_OPTIONS = dict(nogil=True)


def source_digest(files: Iterable[Path]) -> str:
    """One digest of the contents of ``files`` (contents, not times: a fresh checkout of the same
    code keeps its cache)."""
    h = hashlib.sha256()
    for f in files:
        h.update(Path(f).name.encode())
        h.update(Path(f).read_bytes())
    return h.hexdigest()


def kernel_decorator(files: Iterable[Path], options: dict) -> Callable:
    """A decorator compiling with numba ``options`` and caching on disk, each entry stamped with
    :func:`source_digest` of ``files`` (an entry with another stamp is recompiled and replaced)."""
    stamp = source_digest(files)

    class _SetCache(FunctionCache):
        def __init__(self, py_func):
            super().__init__(py_func)
            self._cache_file = IndexDataCacheFile(
                cache_path=self._cache_path,
                filename_base=self._impl.filename_base,
                source_stamp=stamp,
            )

    def decorate(fn):
        dispatcher = njit(**options)(fn)
        dispatcher._cache = _SetCache(dispatcher.py_func)
        return dispatcher

    return decorate


def compile_target() -> tuple[str, str, str]:
    """What numba compiles the kernels for: (target triple, CPU name, CPU features), the key its
    disk cache uses too.

    On one target a run repeats bit for bit. Another target rounds differently in the last bits:
    LLVM vectorises and contracts (fastmath) the loops for the vector units it is given, and the
    same step on an AVX2 CPU (znver3) and on the AVX-512 one of earlier sessions differed by up
    to 5e-13 after 0.05 s (test_physics_reference.py)."""
    from numba.core.registry import cpu_target

    return cpu_target.target_context.codegen().magic_tuple()


_FILES = [Path(__file__).with_name(name) for name in KERNEL_MODULES]
#: decorator of the physics kernels (:data:`KERNEL_OPTIONS`, cached per kernel-set digest)
kernel = kernel_decorator(_FILES, KERNEL_OPTIONS)
#: decorator of the finiteness check (:data:`CHECK_OPTIONS`, same cache rule)
checked_kernel = kernel_decorator(_FILES, CHECK_OPTIONS)
