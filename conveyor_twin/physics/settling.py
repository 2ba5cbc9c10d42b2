"""When a run is detectably steady: the criterion of ``steady`` and of a scenario's wait for a
steady state.

Near the second resonance the machine is very lightly damped (damping ratio ~0.002, time
constant of seconds), so a fixed settling time is a guess. Instead the run advances in blocks and
extrapolates each block-to-block change as a geometric series (Aitken): it is steady when the
change still to come is below the tolerance for the trough amplitude, the eliminator amplitude and
the speed, twice in a row.

A hopping feed near the resonance can be chaotic: its blocks scatter by 0.5-2 % about a steady
mean, and an extrapolation of that scatter never falls below the tolerance, so such a point used
to run to the settling limit and count as not steady. Its steadiness is the absence of drift: on
whole blocks, a quantity also counts as steady when the least-squares line through its blocks of
the last :data:`DRIFT_SPAN_S` rises or falls by less than the tolerance over them, with a scatter
about the line that a steady state's noise explains (:meth:`Settling.drift_free`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from conveyor_twin.physics.window import Window


#: a feed whose block shows a throw number below this rests on the trough with a margin (a
#: vibration still 10 % short of its steady amplitude keeps it below 1)
RESTING_THROW = 0.9

#: the largest block-to-block ratio believed: a slower approach counts as one whose change still to
#: come is 19 times its last
MAX_RATIO = 0.95

#: the stretch the drift test fits a line through, s: well over the machine's slowest free decay
#: (damping ratio ~0.002 at ~160 rad/s: a time constant of about 3 s), so that a transient still
#: decaying shows as a drift
DRIFT_SPAN_S = 8.0

#: the largest scatter about the line, in tolerances, that the drift test takes for the noise of a
#: steady state: a chaotic feed's trough scatters by 0.1-1 % from block to block at the Fig. 3
#: sweep's slowest points, its velocity by 1-10 %. A transient the line does not fit scatters more:
#: a swing through a minimum in the middle of the span scatters by 0.36 of its depth, beyond the
#: limit from 7 % deep (a shallower one passes)
DRIFT_SCATTER = 5.0


def drift_blocks(block_s: float) -> int:
    """How many blocks of ``block_s`` make up :data:`DRIFT_SPAN_S` (16 of 0.5 s), at least four:
    a line through fewer says nothing of its scatter."""
    return max(4, math.ceil(DRIFT_SPAN_S / block_s - 1e-9))


def line_drift(values: Sequence[float]) -> tuple[float, float]:
    """The least-squares line through equally spaced ``values``: how much it rises over their
    span (one spacing per value, so n values span n spacings), and the standard deviation of the
    values about it."""
    y = np.asarray(values, dtype=float)
    n = len(y)
    k = np.arange(n) - 0.5 * (n - 1)  # centred: the slope is independent of the mean
    slope = float(k @ y) / float(k @ k)
    residual = y - y.mean() - slope * k
    return slope * n, math.sqrt(float(residual @ residual) / (n - 2))


class Settling:
    """Aitken extrapolation of a block-to-block sequence: how much change is still to come."""

    def __init__(self):
        self.values: list[float] = []

    def add(self, v: float) -> None:
        self.values.append(v)

    def remaining(self) -> float:
        """The change still to come after the last value, extrapolated from the last two changes
        as a geometric series (infinite before three values). The ratio's sign is dropped: a swing
        about the limit counts as a slow approach to it, which keeps a run going through the
        turning points of a slow beat or the scatter of a hopping feed (keeping the sign stops a
        4 kg feed at 161 rad/s at 7 s instead of 27, where starts 1 nm apart still differ by 5 %
        in transport velocity)."""
        if len(self.values) < 3:
            return math.inf
        d1 = self.values[-1] - self.values[-2]
        d0 = self.values[-2] - self.values[-3]
        if d1 == 0.0:
            return 0.0
        ratio = min(abs(d1 / d0), MAX_RATIO) if d0 != 0.0 else MAX_RATIO
        return abs(d1) * ratio / (1.0 - ratio)

    def drift_free(self, tolerance: float, n: int) -> bool:
        """Whether the line through the last ``n`` values (:func:`drift_blocks`) rises or falls by
        less than ``tolerance`` over them, with a scatter about it below :data:`DRIFT_SCATTER`
        tolerances (False before ``n`` values)."""
        if len(self.values) < n:
            return False
        rise, scatter = line_drift(self.values[-n:])
        return abs(rise) < tolerance and scatter < DRIFT_SCATTER * tolerance


class SteadyDetector:
    """Whether a sequence of block windows is detectably steady: for the trough amplitude, the
    eliminator amplitude and the speed, the change still to come below ``tolerance`` for all three,
    or for all three no drift beyond it over the last ``drift_blocks`` blocks
    (:meth:`Settling.drift_free`; 0: no drift test), twice in a row.

    The drift test is for whole blocks, where a hopping feed can be chaotic. A resting feed's half
    blocks approach their limit smoothly, and the extrapolation alone judges them."""

    #: how many blocks in a row must show the change still to come below the tolerance
    STEADY_BLOCKS = 2

    def __init__(self, tolerance: float = 0.005, drift_blocks: int = 0):
        self.tolerance = tolerance
        self.drift_blocks = drift_blocks
        self.checks = {"trough": Settling(), "tau": Settling(), "speed": Settling()}
        self.velocity = Settling()
        self.steady_blocks = 0

    def add(self, w: Window) -> bool:
        """Take the next block's window; True once steady."""
        values = (
            ("trough", w.trough.amplitude_m, max(w.trough.amplitude_m, 1e-6)),
            ("tau", w.tau_amplitude_m, max(w.tau_amplitude_m, 1e-6)),
            ("speed", w.speed_rad_s, 0.01 * w.speed_rad_s),
        )
        for name, value, _ in values:
            self.checks[name].add(value)
        limits = [(self.checks[name], self.tolerance * scale) for name, _, scale in values]
        # one test for all three: the extrapolation can pass one quantity at the turning point
        # of an overshoot (1 kg/162 rad/s: the trough at 13.6 s, 1.1 % above its limit) while
        # another passes the drift test
        v = w.transport_velocity_m_s
        self.velocity.add(v)
        ok = all(check.remaining() < limit for check, limit in limits) or (
            self.drift_blocks > 0
            and all(check.drift_free(limit, self.drift_blocks) for check, limit in limits)
            and self.velocity.drift_free(self.tolerance * max(abs(v), 1e-3), self.drift_blocks)
        )
        self.steady_blocks = self.steady_blocks + 1 if ok else 0
        return self.steady_blocks >= self.STEADY_BLOCKS


class BlockLengths:
    """How long the settling blocks are: ``block_s``, and half that while the feed rests.

    A resting feed (throw number below :data:`RESTING_THROW` in the first block) approaches its
    steady state as a damped linear system does, smoothly, and half blocks show it steady sooner.
    A hopping feed needs the long ones: half blocks for every point stopped one at a passing lull
    (0.3 kg at 165 rad/s at 2.5 s, velocity 19.7 % off its late mean). A feed that starts to hop
    while on half blocks (the eliminator's end stop can hold a vibration back at first) takes the
    long blocks from then on. Each change of length starts the detector afresh: its extrapolation
    assumes one block length. Going to half blocks, the first block's second half is the new
    sequence's first block (``steady.settle``): the first block is not spent on the criterion.
    """

    def __init__(self, block_s: float):
        self.block_s = block_s
        self.length_s = block_s
        self._first = True

    @property
    def drift_blocks(self) -> int:
        """The drift test's blocks for the current length (:func:`drift_blocks`), none on half
        blocks (:class:`SteadyDetector`)."""
        return drift_blocks(self.length_s) if self.length_s >= self.block_s else 0

    def after(self, throw_number: float) -> bool:
        """Take the throw number of the block just run; True if the length changes (the detector
        starts afresh, from this block's tail when the new length is shorter)."""
        resting = throw_number < RESTING_THROW
        first, self._first = self._first, False
        if first and resting:
            self.length_s = 0.5 * self.block_s
            return True
        if self.length_s < self.block_s and not resting:
            self.length_s = self.block_s
            return True
        return False
