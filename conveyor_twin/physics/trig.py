"""cos and sin of the machine's three angles (alpha, phi1, phi2), as the machine kernels take
them (workspace.py's TRIG_* layout): exactly, or for angles moved by a small increment within a
step, by angle addition from the exact values at the step's start; and read back as scalars."""

import math

from conveyor_twin.physics.kernel import kernel
from conveyor_twin.physics.layout import ALPHA, PHI1, PHI2
from conveyor_twin.physics.workspace import (
    TRIG_C_ALPHA,
    TRIG_C_PHI1,
    TRIG_C_PHI2,
    TRIG_S_ALPHA,
    TRIG_S_PHI1,
    TRIG_S_PHI2,
)


@kernel
def exact_trig(s, trig):
    trig[TRIG_C_ALPHA] = math.cos(s[ALPHA])
    trig[TRIG_S_ALPHA] = math.sin(s[ALPHA])
    trig[TRIG_C_PHI1] = math.cos(s[PHI1])
    trig[TRIG_S_PHI1] = math.sin(s[PHI1])
    trig[TRIG_C_PHI2] = math.cos(s[PHI2])
    trig[TRIG_S_PHI2] = math.sin(s[PHI2])


@kernel
def shifted_trig(trig0, d_alpha, d_phi1, d_phi2, trig):
    """cos/sin of the angles moved by small increments (|d| < ~1e-2 rad), by angle addition.

    Within one RK4 step the angles move by < 2e-3 rad; the series below is then exact to
    round-off, and the step needs 3 sin/cos pairs instead of 12.
    """
    for base, d in ((TRIG_C_ALPHA, d_alpha), (TRIG_C_PHI1, d_phi1), (TRIG_C_PHI2, d_phi2)):
        d2 = d * d
        cd = 1.0 - d2 * (0.5 - d2 * (1.0 / 24.0 - d2 / 720.0))
        sd = d * (1.0 - d2 * (1.0 / 6.0 - d2 * (1.0 / 120.0 - d2 / 5040.0)))
        c0 = trig0[base]
        s0 = trig0[base + 1]
        trig[base] = c0 * cd - s0 * sd
        trig[base + 1] = s0 * cd + c0 * sd


@kernel
def angle_cos_sin(trig):
    """``(cos alpha, sin alpha, cos phi1, sin phi1, cos phi2, sin phi2)`` from ``trig``."""
    return (
        trig[TRIG_C_ALPHA],
        trig[TRIG_S_ALPHA],
        trig[TRIG_C_PHI1],
        trig[TRIG_S_PHI1],
        trig[TRIG_C_PHI2],
        trig[TRIG_S_PHI2],
    )
