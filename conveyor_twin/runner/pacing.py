"""When the twin integrates and what it records: sampling plan and real-time pacer (ROS-free).

Both were sim_node's; the live twin and the headless runs share them (``runner.twin.TwinRunner``).
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from conveyor_twin.errors import ConfigError


class SamplingPlan:
    """Which samples of a chunk each stream publishes.

    The chunk is recorded on one grid, the fastest stream's period rounded to whole integration
    steps; every stream takes the grid samples at which its own count of periods ticks over, so its
    average rate is exact and its samples sit on integration steps. The chunk is a whole number of
    grid periods, so no simulated time falls between chunks.
    """

    STREAMS = ("displacement", "joint_state", "particles", "clock")

    def __init__(self, values: Mapping[str, Any]):
        dt = values["time_step_s"]
        rates = {s: values[f"{s}_rate_hz"] for s in self.STREAMS}
        for stream, rate in rates.items():
            if rate * dt > 1.0 + 1e-9:
                raise ConfigError(
                    f"parameter '{stream}_rate_hz' = {rate!r} is above the "
                    f"integration rate 1/time_step_s = {1.0 / dt:g} Hz; "
                    f"allowed: at most {1.0 / dt:g}"
                )
        self.decimation = max(1, int(round(1.0 / (max(rates.values()) * dt))))
        self.period_s = self.decimation * dt
        periods = max(1, int(round(values["chunk_duration_s"] / self.period_s)))
        self.chunk_s = periods * self.period_s
        #: grid periods per stream period (<= 1)
        self.fraction = {s: min(1.0, rate * self.period_s) for s, rate in rates.items()}
        #: samples of a stream in one chunk, at most
        self.burst = {s: math.ceil(periods * f) for s, f in self.fraction.items()}

    def select(self, stream: str, t: np.ndarray) -> np.ndarray:
        """Indices into ``t`` (grid sample times) that ``stream`` publishes."""
        k = np.rint(t / self.period_s)
        f = self.fraction[stream]
        # 1e-9: k * f lands on whole numbers up to rounding, which must count as reached
        return np.nonzero(np.floor(k * f + 1e-9) > np.floor((k - 1.0) * f + 1e-9))[0]


class Pacer:
    """Keeps simulation time on a wall-clock schedule at a target real-time factor.

    The chunk that ends at simulation time t starts when t is due. A chunk that takes longer than
    its share of wall time is an overrun; the deficit is caught up by running flat out, but only
    up to ``MAX_LAG_S``: beyond that the schedule is moved (``slipped_s`` grows), so that a machine
    that cannot keep pace runs slower instead of racing afterwards. Simulation time never jumps.
    """

    MAX_LAG_S = 0.2

    def __init__(self, real_time_factor: float):
        self.real_time_factor = real_time_factor
        self._anchor: tuple[float, float] | None = None  # (wall s, simulation s)
        self.lag_s = 0.0
        self.slipped_s = 0.0
        self.overruns = 0

    def restart(self) -> None:
        """Start a new schedule at the next chunk (resume, reset, new factor): no debt carried."""
        self._anchor = None
        self.lag_s = 0.0

    def _due(self, t_s: float) -> float:
        wall0, sim0 = self._anchor
        return wall0 + (t_s - sim0) / self.real_time_factor

    def delay_s(self, chunk_end_s: float, now: float) -> float:
        """Wall seconds to wait before integrating the chunk that ends at ``chunk_end_s``."""
        if self._anchor is None or self.real_time_factor == 0.0:
            return 0.0
        return self._due(chunk_end_s) - now

    def chunk_done(self, chunk_s: float, chunk_end_s: float, started: float, now: float) -> None:
        if self.real_time_factor == 0.0:
            return
        if self._anchor is None:
            # the first chunk of a schedule sets it (and takes the JIT compile at start-up)
            self._anchor = (now, chunk_end_s)
            return
        if now - started > chunk_s / self.real_time_factor:
            self.overruns += 1
        self.lag_s = max(0.0, now - self._due(chunk_end_s))
        if self.lag_s > self.MAX_LAG_S:
            self.slipped_s += self.lag_s
            self._anchor = (now, chunk_end_s)
            self.lag_s = 0.0
