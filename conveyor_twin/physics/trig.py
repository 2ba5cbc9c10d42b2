"""cos and sin of the machine's three angles (alpha, phi1, phi2), as the machine kernels take
them (workspace.py's TRIG_* layout): exactly, or for angles moved by a small increment, by angle
addition from known values; and read back as scalars.

Within a machine step the stages take them by angle addition from the step's start. From step to
step the multirate integrator carries them the same way (:func:`next_trig`) and evaluates them
exactly every :data:`RESYNC_STEPS` steps only: six sin/cos calls per step cost 60-85 ns, the angle
addition 12. Carried, they drift from the exact values by rounding, 2e-11 over 1e6 steps at the
working point's speed, about 3e-16 over :data:`RESYNC_STEPS`. Between chunks they are integrator
state (:func:`carried_trig`), so that a run split into chunks repeats the unsplit run bit for
bit.
"""

import math

from conveyor_twin.physics.kernel import kernel
from conveyor_twin.physics.layout import ALPHA, PHI1, PHI2
from conveyor_twin.physics.workspace import (
    N_TRIG,
    TRIG_AGE,
    TRIG_C_ALPHA,
    TRIG_C_PHI1,
    TRIG_C_PHI2,
    TRIG_S_ALPHA,
    TRIG_S_PHI1,
    TRIG_S_PHI2,
)

#: the largest angle increment for which :func:`shifted_cos_sin`'s series is exact to round-off,
#: rad
SHIFT_LIMIT_RAD = 1e-2
#: machine steps between exact evaluations of the carried cos/sin (:func:`next_trig`): every 16th
#: keeps the multirate scheme within 1e-10 of exact evaluation in every step over
#: test_physics_reference.py's runs (every 4096th let the hopping feed's chaos grow the drift to
#: 2.5e-6 m/s within 0.05 s)
RESYNC_STEPS = 16
#: the largest difference between carried and exact cos/sin at which the carried ones still
#: belong to the state's angles (far above their drift, far below any change of the state)
CARRY_LIMIT = 1e-11


@kernel
def exact_trig(s, trig):
    trig[TRIG_C_ALPHA] = math.cos(s[ALPHA])
    trig[TRIG_S_ALPHA] = math.sin(s[ALPHA])
    trig[TRIG_C_PHI1] = math.cos(s[PHI1])
    trig[TRIG_S_PHI1] = math.sin(s[PHI1])
    trig[TRIG_C_PHI2] = math.cos(s[PHI2])
    trig[TRIG_S_PHI2] = math.sin(s[PHI2])


@kernel
def _shifted(c0, s0, d):
    """cos and sin of an angle moved by the small increment ``d``, from its cos ``c0`` and sin
    ``s0``: angle addition with the series of cos d and sin d."""
    d2 = d * d
    cd = 1.0 - d2 * (0.5 - d2 * (1.0 / 24.0 - d2 / 720.0))
    sd = d * (1.0 - d2 * (1.0 / 6.0 - d2 * (1.0 / 120.0 - d2 / 5040.0)))
    return c0 * cd - s0 * sd, s0 * cd + c0 * sd


@kernel
def shifted_cos_sin(trig0, d_alpha, d_phi1, d_phi2):
    """cos/sin of the angles of ``trig0`` (array or tuple) moved by small increments
    (|d| < ~1e-2 rad), by angle addition, as :func:`angle_cos_sin`'s tuple.

    Within one RK4 step the angles move by < 2e-3 rad; the series is then exact to round-off, and
    the step needs 3 sin/cos pairs instead of 12.
    """
    return (
        _shifted(trig0[TRIG_C_ALPHA], trig0[TRIG_S_ALPHA], d_alpha)
        + _shifted(trig0[TRIG_C_PHI1], trig0[TRIG_S_PHI1], d_phi1)
        + _shifted(trig0[TRIG_C_PHI2], trig0[TRIG_S_PHI2], d_phi2)
    )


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


@kernel
def carried_trig(s, carry, trig0):
    """cos/sin of the angles of ``s`` at the start of a chunk into ``trig0``: those of the trig
    carry (workspace.TRIG_AGE layout) if they belong to these angles, so that the run goes on as
    if unsplit, otherwise (a new or changed state; NaN: no carry yet) exact. Returns the steps
    since they were last evaluated exactly."""
    exact_trig(s, trig0)
    for i in range(N_TRIG):
        if not abs(carry[i] - trig0[i]) <= CARRY_LIMIT:
            return 0
    for i in range(N_TRIG):
        trig0[i] = carry[i]
    return int(carry[TRIG_AGE])


@kernel
def next_trig(s, alpha0, phi10, phi20, age, trig0):
    """cos/sin of the angles of ``s`` after a machine step from the angles (alpha0, phi10, phi20),
    whose cos/sin ``trig0`` holds, into ``trig0``: by angle addition, or exactly every
    :data:`RESYNC_STEPS` steps and after an increment beyond :data:`SHIFT_LIMIT_RAD`. ``age``:
    the steps since the last exact evaluation; returns it for the new values."""
    d_alpha = s[ALPHA] - alpha0
    d_phi1 = s[PHI1] - phi10
    d_phi2 = s[PHI2] - phi20
    largest = max(abs(d_alpha), max(abs(d_phi1), abs(d_phi2)))
    if age + 1 >= RESYNC_STEPS or not largest <= SHIFT_LIMIT_RAD:
        exact_trig(s, trig0)
        return 0
    shifted = shifted_cos_sin(trig0, d_alpha, d_phi1, d_phi2)
    for i in range(N_TRIG):
        trig0[i] = shifted[i]
    return age + 1


@kernel
def store_trig(trig0, age, carry):
    """The trig carry of cos/sin ``trig0``, ``age`` steps after their last exact evaluation."""
    for i in range(N_TRIG):
        carry[i] = trig0[i]
    carry[TRIG_AGE] = age
