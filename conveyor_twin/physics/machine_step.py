"""One RK4 step of the machine's 12 states (multirate scheme, integrator.py), with the feed's
reaction held over the step.

The stages are tuples, which LLVM keeps in registers. Through arrays (each stage's state, rates
and accelerations stored and loaded again) the step alone took 250 instead of 205 ns
(benchmarks/physics_breakdown.py's ``machine``) and the whole multirate integrator 5-8 % longer
(benchmarks/physics_pairs.py). The two forms round differently in the last bit (fastmath contracts
them differently).
"""

from conveyor_twin.physics.kernel import kernel
from conveyor_twin.physics.layout import (
    ALPHA,
    N_MACHINE,
    PHI1,
    PHI2,
    TAU,
    V_ALPHA,
    V_PHI1,
    V_PHI2,
    V_TAU,
    V_X,
    V_Y,
    X,
    Y,
)
from conveyor_twin.physics.machine_solve import machine_acceleration, machine_rates
from conveyor_twin.physics.rk4 import RK4_NODES, RK4_WEIGHT_SUM, rk4_combination
from conveyor_twin.physics.trig import angle_cos_sin, shifted_cos_sin


@kernel
def _machine_state(s):
    """The 12 machine states of ``s`` as a tuple."""
    return (
        s[X],
        s[Y],
        s[ALPHA],
        s[PHI1],
        s[PHI2],
        s[TAU],
        s[V_X],
        s[V_Y],
        s[V_ALPHA],
        s[V_PHI1],
        s[V_PHI2],
        s[V_TAU],
    )


@kernel
def _machine_stage(y, h, k):
    """The RK4 stage state y + h k of the machine (12-tuples)."""
    return (
        y[X] + h * k[X],
        y[Y] + h * k[Y],
        y[ALPHA] + h * k[ALPHA],
        y[PHI1] + h * k[PHI1],
        y[PHI2] + h * k[PHI2],
        y[TAU] + h * k[TAU],
        y[V_X] + h * k[V_X],
        y[V_Y] + h * k[V_Y],
        y[V_ALPHA] + h * k[V_ALPHA],
        y[V_PHI1] + h * k[V_PHI1],
        y[V_PHI2] + h * k[V_PHI2],
        y[V_TAU] + h * k[V_TAU],
    )


@kernel
def _stage_rates(y0, trig0, y, mp, mc, q_feed):
    """The machine's rates at the stage state ``y`` of a step from ``y0``, whose cos/sin ``trig0``
    holds (the stage's by angle addition)."""
    trig = shifted_cos_sin(trig0, y[ALPHA] - y0[ALPHA], y[PHI1] - y0[PHI1], y[PHI2] - y0[PHI2])
    return machine_rates(y, machine_acceleration(y, mp, mc, q_feed, trig))


@kernel
def machine_rk4(s, mp, mc, q_feed, dt, trig0):
    """One RK4 step of the 12 machine states with the feed reaction ``q_feed`` held constant;
    ``trig0`` holds cos/sin of the angles at the step's start."""
    y = _machine_state(s)
    t0 = angle_cos_sin(trig0)
    k0 = machine_rates(y, machine_acceleration(y, mp, mc, q_feed, t0))
    k1 = _stage_rates(y, t0, _machine_stage(y, RK4_NODES[1] * dt, k0), mp, mc, q_feed)
    k2 = _stage_rates(y, t0, _machine_stage(y, RK4_NODES[2] * dt, k1), mp, mc, q_feed)
    k3 = _stage_rates(y, t0, _machine_stage(y, RK4_NODES[3] * dt, k2), mp, mc, q_feed)
    w = dt / RK4_WEIGHT_SUM
    for i in range(N_MACHINE):
        s[i] += w * rk4_combination(k0[i], k1[i], k2[i], k3[i])
