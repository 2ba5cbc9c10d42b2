"""Where a sweep's points run: worker processes on this machine, or a dask cluster.

Light to import on purpose: the sweep command starts its workers before it imports the physics
itself, so that the workers' own start (the physics' imports, numba's set-up) overlaps the
parent's instead of following it.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from typing import Any, Callable

from conveyor_twin.lifetime import die_with_parent
from conveyor_twin.process_exit import skip_final_collection


def _worker_setup(parent_pid: int, warm: bool) -> None:
    # Ctrl+C reaches the whole process group; only the parent decides (it terminates the pool).
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # A parent killed outright leaves no one to terminate the pool: the kernel ends the workers.
    die_with_parent(parent_pid)
    # the sweep waits for its workers to end: without this, 0.4 s each after the physics ran
    skip_final_collection()
    if warm:
        _warm_up()


def _warm_up() -> None:
    """What a worker's first point would do before it computes: import the physics and let numba
    set up its compiler target (0.4 and 0.5 s here), while the parent is still importing."""
    import conveyor_twin.sweep.continuation  # noqa: F401  (the imports are the point)

    try:  # numba's own API has no call for this; without it the first point does it
        from numba.core.registry import cpu_target

        cpu_target.target_context.refresh()
    except (ImportError, AttributeError):
        pass


class ProcessBackend:
    """A pool of worker processes (spawned: no forked threads; numba loads its cached kernels).
    ``warm``: each worker imports the physics as it starts, not with its first point."""

    def __init__(self, workers: int | None = None, warm: bool = False):
        self.workers = max(1, workers or os.cpu_count() or 1)
        self.pool = multiprocessing.get_context("spawn").Pool(
            self.workers, initializer=_worker_setup, initargs=(os.getpid(), warm)
        )

    def submit(self, fn: Callable, arg: Any, done: Callable) -> None:
        def failed(exc, _done=done):
            def raise_it():
                raise exc

            _done(raise_it)

        self.pool.apply_async(
            fn, (arg,), callback=lambda r, _done=done: _done(lambda: r), error_callback=failed
        )

    def close(self) -> None:
        self.pool.close()
        self.pool.join()

    def abort(self) -> None:
        self.pool.terminate()
        self.pool.join()


class DaskBackend:
    """The points as tasks on an existing dask.distributed cluster (the scheduler's address)."""

    def __init__(self, address: str, timeout_s: float = 10.0):
        from distributed import Client

        from conveyor_twin.errors import ConfigError

        try:
            self.client = Client(address, timeout=f"{timeout_s}s")
        except (OSError, TimeoutError) as exc:
            raise ConfigError(f"cannot reach the dask scheduler at {address!r}: {exc}") from None
        self.workers = max(1, len(self.client.scheduler_info().get("workers", {})))
        self.futures = []

    def submit(self, fn: Callable, arg: Any, done: Callable) -> None:
        fut = self.client.submit(fn, arg, pure=False)
        self.futures.append(fut)
        fut.add_done_callback(lambda f, _done=done: _done(f.result))

    def close(self) -> None:
        self.client.close()

    def abort(self) -> None:
        self.client.cancel(self.futures)
        self.client.close()
