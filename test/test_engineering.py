"""The engineering figures' per-sample loops (physics/engineering.py) evaluate the model's own
force laws: sample for sample what the scalar kernels of machine.py give."""

import math

import numpy as np
import pytest

from conveyor_twin.physics import engineering
from conveyor_twin.physics import layout as L
from conveyor_twin.physics.machine import motor_torque, suspension_spring
from conveyor_twin.physics.simulation import presynchronised


@pytest.fixture(scope="module")
def run():
    values = {"feed_mass_kg": 1.0, "excitation_n": 40}
    from conveyor_twin.params.sim import SIM_PARAMS
    from conveyor_twin.params.spec import load_node_params

    sim = presynchronised(load_node_params(SIM_PARAMS, "sim_node", None, values), 160.0, 0.1)
    return sim, sim.advance(0.05, 1e-3)


def test_the_foundation_force_is_the_reaction_of_both_suspension_springs_per_sample(run):
    sim, record = run
    p = sim.p
    fx, fz = engineering.foundation_force(record, p)
    s = np.zeros(L.N_STATE)
    for i, (q, qd) in enumerate(zip(record.q, record.qd)):
        s[: L.N_Q], s[L.N_Q : 2 * L.N_Q] = q, qd
        speed = max(abs(qd[L.PHI1]), p[L.P_SPEED_FLOOR])
        springs = [
            suspension_spring(
                s,
                px,
                -p[L.P_H],
                p[L.P_K_X],
                p[L.P_K_Y],
                math.cos(q[L.ALPHA]),
                math.sin(q[L.ALPHA]),
                qd[L.ALPHA],
                p[L.P_B_X_NUM] / speed,
                p[L.P_B_Y_NUM] / speed,
            )
            for px in (p[L.P_L1], -p[L.P_L2])
        ]
        # the forces are ~100 N; the compiled loop may contract the sums differently
        assert fx[i] == pytest.approx(-sum(f[0] for f in springs), rel=1e-12, abs=1e-9)
        assert fz[i] == pytest.approx(-sum(f[1] for f in springs), rel=1e-12, abs=1e-9)
    assert np.abs(fx).max() > 10.0  # the trough vibrates: a dynamic force, not a zero


def test_the_motor_torques_are_eq_11_per_sample_at_the_supply_of_each_sample(run):
    sim, record = run
    n = len(record.t)
    omega_ss = np.linspace(150.0, 160.0, n)
    omega_ut = 0.9 * omega_ss
    signals = engineering.motor_signals(record, sim.p, omega_ss, omega_ut)
    for i in range(n):
        for k, column in ((1, L.PHI1), (2, L.PHI2)):
            w = record.qd[i, column]
            expected = motor_torque(sim.p[L.P_M_UT], omega_ss[i], omega_ut[i], w)
            assert signals[f"motor_{k}_torque_n_m"][i] == pytest.approx(expected, rel=1e-14)
            assert signals[f"motor_{k}_power_w"][i] == pytest.approx(expected * w, rel=1e-14)
