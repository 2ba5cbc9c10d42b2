"""One RK4 step of the machine's 12 states (multirate scheme, integrator.py), with the feed's
reaction held over the step.

The stages are tuples, which LLVM keeps in registers. Through arrays (each stage's state, rates
and accelerations stored and loaded again) the step alone took 250 instead of 205 ns
(benchmarks/physics_breakdown.py's ``machine``) and the whole multirate integrator 5-8 % longer
(benchmarks/physics_pairs.py). The two forms round differently in the last bit (fastmath contracts
them differently).
"""

from conveyor_twin.physics.kernel import kernel
from conveyor_twin.physics.layout import ALPHA, N_MACHINE, N_Q, PHI1, PHI2, TAU, X, Y
from conveyor_twin.physics.machine_solve import machine_acceleration, machine_rates
from conveyor_twin.physics.rk4 import RK4_NODES, RK4_WEIGHT_SUM, rk4_combination
from conveyor_twin.physics.trig import angle_cos_sin, shifted_cos_sin


@kernel
def _half(y, base):
    """The entries base + (X, Y, ALPHA, PHI1, PHI2, TAU) of ``y`` as a tuple (base 0: the
    coordinates, N_Q: their rates)."""
    return (
        y[base + X],
        y[base + Y],
        y[base + ALPHA],
        y[base + PHI1],
        y[base + PHI2],
        y[base + TAU],
    )


@kernel
def _stepped_half(y, h, k, base):
    """:func:`_half` of the stage state y + h k."""
    return (
        y[base + X] + h * k[base + X],
        y[base + Y] + h * k[base + Y],
        y[base + ALPHA] + h * k[base + ALPHA],
        y[base + PHI1] + h * k[base + PHI1],
        y[base + PHI2] + h * k[base + PHI2],
        y[base + TAU] + h * k[base + TAU],
    )


@kernel
def _machine_state(s):
    """The 12 machine states of ``s`` as a tuple."""
    return _half(s, 0) + _half(s, N_Q)


@kernel
def _machine_stage(y, h, k):
    """The RK4 stage state y + h k of the machine (12-tuples)."""
    return _stepped_half(y, h, k, 0) + _stepped_half(y, h, k, N_Q)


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
