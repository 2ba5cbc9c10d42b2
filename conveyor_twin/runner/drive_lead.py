"""Faster than real time, the sim waits for its drive instead of outrunning it (ROS-free).

The drive ticks on the sim's /clock and answers with a motor supply stamped with that time; the
sim judges the supply by its stamp (``watchdog/supply.py``). At real time a supply
``supply_timeout_s`` old means a drive silent that long in wall time too: dead or stuck, and the
motors coast. Fast-forwarding, the same age in simulation time is a fraction of it in wall time
(25 ms at 20x): a drive that the host did not schedule for that long, alive and well, would
unpower the motors, and the vibrators would leave their synchronisation (seen at 17-20x on a fast
host, 1 run in 3: amplitude 0.22 mm instead of 1.09 mm).

So, when the sim runs faster than real time (factor 0 or above 1) and its drive has spoken, it
integrates a chunk only if the chunk ends at most ``lead_s`` (half the timeout) of simulation time
after the newest supply's stamp, and otherwise waits for a newer supply, but only until
``supply_timeout_s`` of wall time has passed since the last one arrived. A drive silent that long
is judged as at real time: the sim runs on, and the supply's age unpowers the motors as before. At
a factor up to 1 nothing waits: the supply's age in simulation time is its silence in wall time.
"""

from __future__ import annotations

import threading
import time


class DriveLead:
    """How far the sim may run ahead of its drive's newest supply, and the waits that keeps."""

    def __init__(self, supply_timeout_s: float):
        self.lead_s = 0.5 * supply_timeout_s
        self.grace_s = supply_timeout_s
        self._newest: tuple[float, float] | None = None  # (newest stamp s, last arrival wall s)
        self._news = threading.Event()
        self._holding = False
        #: times the sim stopped to wait for its drive, and the wall seconds it waited in all
        self.waits = 0
        self.waited_s = 0.0

    def heard(self, stamp_s: float, wall_s: float) -> None:
        """A supply stamped ``stamp_s`` arrived at ``wall_s`` (any thread; judged or not)."""
        newest = self._newest
        self._newest = (stamp_s if newest is None else max(stamp_s, newest[0]), wall_s)
        self._news.set()

    def restart(self, start_s: float, wall_s: float) -> None:
        """A reset at simulation time ``start_s``: a drive that has spoken is waited for from
        there (its supplies stamped before the reset no longer count)."""
        if self._newest is not None:
            self._newest = (start_s, wall_s)

    def wake(self) -> None:
        """End a wait early (a request for the worker, or a stop)."""
        self._news.set()

    def applies(self, real_time_factor: float) -> bool:
        """Whether the sim may have to wait at all: faster than real time, its drive heard."""
        return self._newest is not None and not 0.0 < real_time_factor <= 1.0

    def wait_s(self, chunk_end_s: float, real_time_factor: float, now_wall_s: float) -> float:
        """Wall seconds to wait for a newer supply before integrating the chunk that ends at
        ``chunk_end_s`` (0: integrate it now)."""
        if not self.applies(real_time_factor):
            return 0.0
        stamp_s, arrived_s = self._newest
        if chunk_end_s - stamp_s <= self.lead_s:
            return 0.0
        return max(0.0, arrived_s + self.grace_s - now_wall_s)

    def hold(self, chunk_end_s: float, real_time_factor: float, before_wait) -> bool:
        """Wait (``before_wait()`` first) if the chunk must; True if it waited: the caller checks
        again, as the wait ends at any supply or request."""
        if not self.applies(real_time_factor):  # at real time: no event or clock per chunk
            self._holding = False
            return False
        self._news.clear()  # before the check: a supply arriving after it ends the wait
        wait = self.wait_s(chunk_end_s, real_time_factor, time.monotonic())
        if wait <= 0.0:
            self._holding = False
            return False
        if not self._holding:
            self.waits += 1
            self._holding = True
        before_wait()
        started = time.monotonic()
        self._news.wait(wait)
        self.waited_s += time.monotonic() - started
        return True
