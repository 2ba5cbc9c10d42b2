"""When a run is detectably steady: the criterion of ``steady`` and of a scenario's wait for a
steady state.

Near the second resonance the machine is very lightly damped (damping ratio ~0.002, time
constant of seconds), so a fixed settling time is a guess. Instead the run advances in blocks and
extrapolates each block-to-block change as a geometric series (Aitken): it is steady when the
change still to come is below the tolerance for the trough amplitude, the eliminator amplitude and
the speed, twice in a row.
"""

from __future__ import annotations

import math

from conveyor_twin.physics.window import Window


#: a feed whose block shows a throw number below this rests on the trough with a margin (a
#: vibration still 10 % short of its steady amplitude keeps it below 1)
RESTING_THROW = 0.9

#: the largest block-to-block ratio believed: a slower approach counts as one whose change still to
#: come is 19 times its last
MAX_RATIO = 0.95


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


class SteadyDetector:
    """Whether a sequence of block windows is detectably steady: the change still to come in the
    trough amplitude, the eliminator amplitude and the speed below ``tolerance``, twice in a
    row."""

    #: how many blocks in a row must show the change still to come below the tolerance
    STEADY_BLOCKS = 2

    def __init__(self, tolerance: float = 0.005):
        self.tolerance = tolerance
        self.checks = {"trough": Settling(), "tau": Settling(), "speed": Settling()}
        self.steady_blocks = 0

    def add(self, w: Window) -> bool:
        """Take the next block's window; True once steady."""
        checks, tolerance = self.checks, self.tolerance
        checks["trough"].add(w.trough.amplitude_m)
        checks["tau"].add(w.tau_amplitude_m)
        checks["speed"].add(w.speed_rad_s)
        ok = (
            checks["trough"].remaining() < tolerance * max(w.trough.amplitude_m, 1e-6)
            and checks["tau"].remaining() < tolerance * max(w.tau_amplitude_m, 1e-6)
            and checks["speed"].remaining() < tolerance * 0.01 * w.speed_rad_s
        )
        self.steady_blocks = self.steady_blocks + 1 if ok else 0
        return self.steady_blocks >= self.STEADY_BLOCKS


class BlockLengths:
    """How long the settling blocks are: ``block_s``, and half that while the feed rests.

    A resting feed (throw number below :data:`RESTING_THROW`) approaches its steady state as a
    damped linear system does, smoothly, and half blocks show it steady sooner.
    A hopping feed needs the long ones: half blocks for every point stopped one at a passing lull
    (0.3 kg at 165 rad/s at 2.5 s, velocity 19.7 % off its late mean). A feed that starts to hop
    while on half blocks (the eliminator's end stop can hold a vibration back at first) takes the
    long blocks from then on. Each change of length starts the detector afresh: its extrapolation
    assumes one block length. Going to half blocks, the first block's second half is the new
    sequence's first block (``steady.settle``): the first block is not spent on the criterion.
    Where the throw number is known before the first block (``start_throw_number``: a periodic
    start measures it over its last interval) and below :data:`RESTING_THROW`, the blocks are half
    length from the first on, and its first half is judged too (in the Fig. 3 sweep 114 of the 188
    resting points then settle 0.25-0.75 s sooner); a start not known to rest takes a whole first
    block, as before, so a hopping feed's blocks are the same.
    """

    def __init__(self, block_s: float, start_throw_number: float = math.nan):
        self.block_s = block_s
        resting = start_throw_number < RESTING_THROW  # False for nan: not known to rest
        self.length_s = 0.5 * block_s if resting else block_s
        self._first = not resting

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
