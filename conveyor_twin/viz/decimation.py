"""Decimation in simulation time and a moving average (plain Python, no Rerun, no ROS)."""

from __future__ import annotations

import math
from collections import deque

from conveyor_twin.errors import ConfigError

# Stamps are k / f_pub in float seconds; a sample that lands a rounding error below a slot
# boundary must still open the new slot, or the decimated counts would depend on float noise.
_SLOT_EPS = 1e-6

#: Simulation time that goes back by more than this is a sim reset; less is only messages of
#: different topics arriving out of order.
RESET_JUMP_S = 1.0


def is_reset(t: float, latest: float) -> bool:
    return t < latest - RESET_JUMP_S


def _positive(value: float, what: str, unit: str) -> float:
    if not (value > 0.0 and math.isfinite(value)):
        raise ConfigError(f"{what} {value!r} {unit} must be a positive finite number")
    return float(value)


class Decimator:
    """Keeps the first sample of each 1/rate slot of simulation time.

    Over a duration D of input faster than ``rate_hz`` it keeps D * rate_hz (+1) samples; slower
    input passes untouched. Samples from an earlier slot are refused, unless time went back by
    more than :data:`RESET_JUMP_S` (a sim reset), which starts over.
    """

    def __init__(self, rate_hz: float):
        self.set_rate(rate_hz)

    def set_rate(self, rate_hz: float) -> None:
        self.rate_hz = _positive(rate_hz, "decimation rate", "Hz")
        self._slot: int | None = None

    def accept(self, t: float) -> bool:
        slot = math.floor(t * self.rate_hz + _SLOT_EPS)
        if (
            self._slot is not None
            and slot <= self._slot
            and not is_reset(t, self._slot / self.rate_hz)
        ):
            return False
        self._slot = slot
        return True


class MovingAverage:
    """Mean of the samples of the last ``window_s`` of simulation time (every sample, not
    decimated)."""

    def __init__(self, window_s: float):
        self.set_window(window_s)

    def set_window(self, window_s: float) -> None:
        self.window_s = _positive(window_s, "averaging window", "s")
        self._samples: deque[tuple[float, float]] = deque()
        self._sum = 0.0

    def add(self, t: float, value: float) -> float:
        """Add one sample; return the mean over the window ending at ``t``."""
        if self._samples and t < self._samples[-1][0]:
            if not is_reset(t, self._samples[-1][0]):
                return self._sum / len(self._samples)  # out of order: the window has moved past it
            self.set_window(self.window_s)
        self._samples.append((t, value))
        self._sum += value
        while self._samples[0][0] <= t - self.window_s:
            _, old = self._samples.popleft()
            self._sum -= old
        return self._sum / len(self._samples)
