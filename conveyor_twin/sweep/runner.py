"""Runs a grid of points in parallel on a backend (backends.py): processes or a dask cluster.

Every chain has at most one point in flight (a continuation point needs its predecessor's end
state); independent points are single-point chains, so they all run at once. Each finished point is
stored before the next is handed out, so an interruption loses only the points being computed.
"""

from __future__ import annotations

import os
import queue
import time
from dataclasses import dataclass, field
from typing import Any, Callable

from conveyor_twin.sweep.continuation import PointJob, SteadySettings, run_point
from conveyor_twin.sweep.grid import PointSpec
from conveyor_twin.sweep.progress import Progress
from conveyor_twin.sweep.store import PointStore


@dataclass
class _Chain:
    specs: list[PointSpec]
    pos: int = 0
    start: dict | None = None


@dataclass
class Extra:
    """A job outside the grid run on the same workers (the Fig. 8 ramp-down): fn(arg) -> result."""

    label: str
    fn: Callable
    arg: Any
    on_result: Callable[[Any], None]


@dataclass
class RunStats:
    total: int = 0
    reused: int = 0
    computed: int = 0
    errors: list[str] = field(default_factory=list)
    wall_time_s: float = 0.0
    workers: int = 0


def _note(rec: dict) -> str:
    where = (
        f"{rec['excitation_n']} N, {rec['feed_mass_kg']:g} kg, {rec['omega_ss_rad_s']:g} rad/s "
        f"{rec['continuation']}"
    )
    if rec.get("error"):
        return f"{where}: error: {rec['error']}"
    flags = "" if rec["synchronised"] else " NOT synchronised"
    flags += "" if rec["settled"] else " not settled"
    return (
        f"{where}: speed {rec['speed_rad_s']:.2f} rad/s, v {rec['transport_velocity_m_s']:.3f} "
        f"m/s, A {rec['trough_amplitude_m'] * 1e3:.3f} mm{flags}"
    )


def run_grid(
    store: PointStore,
    chains: list[list[PointSpec]],
    values: dict,
    settings: SteadySettings,
    fingerprint: str,
    make_backend: Callable[[int], Any],
    progress_stream=None,
    show_progress: bool = True,
    extras: list[Extra] = (),
    on_core_free: Callable[[], None] | None = None,
) -> RunStats:
    """Compute every point of ``chains`` not yet in ``store`` (and the ``extras``),
    storing as they finish.

    ``make_backend(n)`` is called only if there is work, with the number of jobs that can run at
    once. ``on_core_free()`` is called once, as soon as fewer jobs are in flight than this machine
    has cores (at once for a grid narrower than the machine, else for its last points): work of
    the caller's that can start before the grid ends (the figures' import).
    """
    store.check_fingerprint(fingerprint)
    state = []
    for specs in chains:
        c = _Chain(specs)
        for spec in specs:
            rec = store.done(spec, fingerprint)
            if rec is None:
                break
            c.pos += 1
            c.start = rec.get("end_state")
        state.append(c)
    stats = RunStats(
        total=sum(len(s) for s in chains) + len(extras), reused=sum(c.pos for c in state)
    )
    progress = Progress(stats.total, stats.reused, progress_stream, enabled=show_progress)
    results: queue.Queue = queue.Queue()
    in_flight: dict[int, Any] = {}
    wall0 = time.perf_counter()

    def submit_next(i: int) -> None:
        c = state[i]
        if c.pos < len(c.specs):
            job = PointJob(values, settings, c.specs[c.pos], fingerprint, c.start)
            in_flight[i] = c
            backend.submit(run_point, job, lambda outcome, _i=i: results.put((_i, outcome)))

    parallel = sum(c.pos < len(c.specs) for c in state) + len(extras)
    progress.start()
    if parallel == 0:
        progress.finish()
        return stats
    backend = make_backend(parallel)
    stats.workers = backend.workers
    cores = os.cpu_count() or 1

    def core_free() -> None:
        nonlocal on_core_free
        if on_core_free is not None and len(in_flight) < cores:
            call, on_core_free = on_core_free, None
            call()

    try:
        for i in range(len(state)):
            submit_next(i)
        for j, extra in enumerate(extras):
            token = -1 - j
            in_flight[token] = extra
            backend.submit(
                extra.fn, extra.arg, lambda outcome, _t=token: results.put((_t, outcome))
            )
        while in_flight:
            core_free()
            try:
                token, outcome = results.get(timeout=0.5)
            except queue.Empty:
                continue
            item = in_flight.pop(token)
            value = outcome()  # re-raises a worker's unexpected exception here
            stats.computed += 1
            if isinstance(item, Extra):
                item.on_result(value)
                progress.advance(f"{item.label}: done")
                continue
            store.append(value)
            if value.get("error"):
                stats.errors.append(f"{value['key']}: {value['error']}")
            progress.advance(_note(value))
            item.pos += 1
            item.start = value.get("end_state")
            submit_next(token)
    except BaseException:
        backend.abort()
        raise
    finally:
        progress.finish()
    backend.close()
    stats.wall_time_s = time.perf_counter() - wall0
    return stats
