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


#: distributed's address schemes but inproc, which only the scheduler's own process can reach
_DASK_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")


def check_dask_address(address: str) -> None:
    """:class:`ConfigError` saying why, unless ``address`` reads as a dask scheduler's
    ``[SCHEME://]HOST:PORT``: distributed refuses a malformed one with a ValueError from inside
    its connection attempt, which would end the sweep in a traceback."""
    from conveyor_twin.errors import ConfigError

    scheme, sep, location = address.rpartition("://")
    host, colon, port = location.rpartition(":")
    why = None
    if sep and scheme not in _DASK_SCHEMES:
        why = f"unknown scheme {scheme!r}"
    elif not colon:
        why = "no port"
    elif not (port.isascii() and port.isdigit()) or not 1 <= int(port) <= 65535:
        why = f"port {port!r} is not a number in 1-65535"
    elif host in ("", "[]"):
        why = "no host"
    elif ":" in host and not (host.startswith("[") and host.endswith("]")):
        why = "an IPv6 host needs brackets, as in [::1]:8786"
    if why is not None:
        raise ConfigError(
            f"--dask {address!r} is not HOST:PORT ({why}); allowed: [SCHEME://]HOST:PORT of a "
            f"dask scheduler, SCHEME one of {', '.join(_DASK_SCHEMES)} (default tcp), "
            "e.g. 127.0.0.1:8786"
        )


class DaskBackend:
    """The points as tasks on an existing dask.distributed cluster (the scheduler's address)."""

    def __init__(self, address: str, timeout_s: float = 10.0):
        from distributed import Client

        from conveyor_twin.errors import ConfigError

        check_dask_address(address)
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
