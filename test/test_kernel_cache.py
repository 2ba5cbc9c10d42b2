"""The kernels' disk cache is invalidated by an edit of any kernel file, not only its own."""

import ast
import os
import subprocess
import sys
import textwrap
from pathlib import Path

from conveyor_twin.physics import kernel

PHYSICS = Path(kernel.__file__).parent

_PACKAGE = {
    "kernels.py": """
        from pathlib import Path
        from conveyor_twin.physics.kernel import KERNEL_OPTIONS, kernel_decorator
        from numba import njit
        FILES = [Path(__file__).with_name(n) for n in ("kernels.py", "inner.py", "outer.py")]
        kernel = kernel_decorator(FILES, KERNEL_OPTIONS)
        plain = njit(cache=True, **KERNEL_OPTIONS)  # numba's own cache, for comparison
        """,
    "inner.py": """
        from pkg.kernels import kernel, plain
        @kernel
        def inner(x):
            return x + 1.0
        @plain
        def plain_inner(x):
            return x + 1.0
        """,
    "outer.py": """
        from pkg.inner import inner, plain_inner
        from pkg.kernels import kernel, plain
        @kernel
        def outer(x):
            return 2.0 * inner(x)
        @plain
        def plain_outer(x):
            return 2.0 * plain_inner(x)
        """,
}


def _run(root: Path) -> tuple[float, float, int]:
    """outer(1.0), plain_outer(1.0) in a fresh interpreter, and how many came from the cache."""
    code = (
        "from pkg.outer import outer, plain_outer; a, b = outer(1.0), plain_outer(1.0); "
        "print(a, b, sum(outer.stats.cache_hits.values()))"
    )
    env = {**os.environ, "PYTHONPATH": f"{root}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    env.pop("NUMBA_CACHE_DIR", None)  # in-tree: the cache sits in the temporary package
    out = subprocess.run(
        [sys.executable, "-c", code],
        env=env,
        capture_output=True,
        text=True,
        check=True,
        timeout=120,
    ).stdout.split()
    return float(out[0]), float(out[1]), int(out[2])


def test_editing_an_inlined_kernel_recompiles_its_callers_in_other_files(tmp_path):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    for name, text in _PACKAGE.items():
        (pkg / name).write_text(textwrap.dedent(text))
    assert _run(tmp_path) == (4.0, 4.0, 0)  # compiled and written to the cache
    assert _run(tmp_path) == (4.0, 4.0, 1)  # loaded from the cache
    inner = pkg / "inner.py"
    inner.write_text(inner.read_text().replace("return x + 1.0\n@plain", "return x + 3.0\n@plain"))
    outer, plain_outer, hits = _run(tmp_path)
    assert (outer, hits) == (8.0, 0)  # the edit of inner.py recompiled outer (in outer.py)
    # numba's own per-file stamp would have served the stale outer: this is what the digest fixes
    assert plain_outer == 4.0


def _defines_kernels(path: Path) -> bool:
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef):
            for d in node.decorator_list:
                name = d.func if isinstance(d, ast.Call) else d
                decorator = getattr(name, "id", getattr(name, "attr", ""))
                if decorator in ("kernel", "checked_kernel", "njit"):
                    return True
    return False


def test_every_physics_file_with_kernels_is_in_the_digested_set():
    with_kernels = {p.name for p in PHYSICS.glob("*.py") if _defines_kernels(p)}
    assert with_kernels, "no kernel found: the scan is broken"
    assert with_kernels <= set(kernel.KERNEL_MODULES)
    assert all((PHYSICS / name).exists() for name in kernel.KERNEL_MODULES)
