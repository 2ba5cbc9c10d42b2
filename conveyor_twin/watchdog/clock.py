"""Simulation time that stops advancing: what a node on /clock reports instead of claiming health.

A node running on simulation time sees nothing happen when the sim dies: its clock simply stops,
and its last state (a drive at reference, a full camera window) would be reported as healthy for
ever. The node samples its clock against the wall clock (at its diagnostics period); time that has
not moved for ``timeout_s`` wall seconds is stale. Time that moves again, also backwards (a sim
reset or a restarted sim), ends it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from conveyor_twin.errors import ConfigError


@dataclass(frozen=True)
class ClockState:
    stale: bool
    #: the simulation time last seen, s (0: none yet)
    sim_time_s: float
    #: wall seconds since simulation time last moved (or since the watch started, if it never did)
    still_for_s: float
    #: set once, on the observation at which time went back: the time it came from
    went_back_from_s: float | None = None
    #: what changed since the last observation, for the log ('' if nothing)
    news: str = ""
    #: where the node reads simulation time from
    source: str = "/clock"

    def describe(self) -> str:
        if self.sim_time_s == 0.0:
            return f"no simulation time ({self.source}) for {self.still_for_s:.1f} s"
        return (
            f"simulation time stopped at t = {self.sim_time_s:.3f} s for {self.still_for_s:.1f} s "
            "(wall clock): the sim is paused, stalled or gone"
        )


class ClockWatchdog:
    """Watches one node's simulation time against the wall clock."""

    def __init__(self, timeout_s: float, wall_s: float, source: str = "/clock"):
        if not (math.isfinite(timeout_s) and timeout_s > 0.0):
            raise ConfigError(
                f"clock timeout {timeout_s!r} s is not allowed; allowed: a finite value > 0"
            )
        self.timeout_s = timeout_s
        self.source = source
        self._time_s = 0.0
        self._moved_wall_s = wall_s
        self._stale = False

    def observe(self, sim_time_s: float, wall_s: float, logger=None) -> ClockState:
        """The node's simulation time ``sim_time_s`` seen at wall time ``wall_s`` (monotonic).

        ``logger`` (``warning``/``info``, as rclpy's and the logging module's) is told the news.
        """
        went_back = None
        if sim_time_s != self._time_s:
            if sim_time_s < self._time_s:
                went_back = self._time_s
            self._time_s = sim_time_s
            self._moved_wall_s = wall_s
        still = wall_s - self._moved_wall_s
        state = ClockState(still > self.timeout_s, sim_time_s, still, went_back, "", self.source)
        news = ""
        if state.stale and not self._stale:
            news = state.describe()
        elif went_back is not None:
            news = (
                f"simulation time went back from {went_back:.3f} s to {sim_time_s:.3f} s "
                "(sim reset or restarted)"
            )
        elif self._stale and not state.stale:
            news = f"simulation time moves again at t = {sim_time_s:.3f} s"
        self._stale = state.stale
        if logger is not None and news and state.stale:
            logger.warning(news)
        elif logger is not None and news:
            logger.info(news)
        return ClockState(state.stale, sim_time_s, still, went_back, news, self.source)
