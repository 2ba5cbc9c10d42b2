"""The compiled equations of motion equal an independent symbolic Lagrange derivation."""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from conveyor_twin.physics import layout as L
from conveyor_twin.physics.machine import machine_constants, machine_parameters, motor_torque
from conveyor_twin.physics.machine_solve import machine_acceleration, mass_matrix_and_forces
from conveyor_twin.physics.simulation import Simulation
from conveyor_twin.physics.trig import exact_trig, shifted_cos_sin
from conveyor_twin.physics.workspace import N_TRIG

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
# needs sympy, a test dependency: without it this fails (never skips)
import derive_eom  # noqa: E402


@pytest.fixture(scope="module")
def symbolic():
    return derive_eom.lambdified()


def _trig(s):
    trig = np.zeros(N_TRIG)
    exact_trig(s, trig)
    return trig


def test_shifted_cos_sin_equals_exact_cos_sin_for_small_increments():
    rng = np.random.default_rng(1)
    s = np.zeros(L.N_STATE)
    for _ in range(100):
        s[L.ALPHA], s[L.PHI1], s[L.PHI2] = rng.uniform(-50, 50, 3)
        d = rng.uniform(-1e-2, 1e-2, 3)
        shifted = np.array(shifted_cos_sin(_trig(s), d[0], d[1], d[2]))
        s[L.ALPHA] += d[0]
        s[L.PHI1] += d[1]
        s[L.PHI2] += d[2]
        # the reference itself carries the round-off of the shifted angle (ulp(50 rad) = 7e-15)
        np.testing.assert_allclose(shifted, _trig(s), rtol=0, atol=1e-14)


def _random_state(rng, p):
    s = np.zeros(L.N_STATE)
    s[L.X], s[L.Y] = rng.normal(0, 3e-3, 2)
    s[L.ALPHA] = rng.normal(0, 0.05)  # far beyond small angles: no linearisation anywhere
    s[L.PHI1], s[L.PHI2] = rng.uniform(-10, 10, 2)
    s[L.TAU] = rng.normal(0, 0.01)
    s[L.V_X : L.V_TAU + 1] = rng.normal(0, 0.5, 6)
    s[L.V_PHI1], s[L.V_PHI2] = rng.uniform(50, 200, 2)
    s[L.V_ALPHA] = rng.normal(0, 2.0)
    return s


def _symbolic_params(p, s):
    speed = max(abs(s[L.V_PHI1]), p[L.P_SPEED_FLOOR])
    torque = [
        motor_torque(p[L.P_M_UT], p[L.P_OMEGA_SS], p[L.P_OMEGA_UT], s[v])
        for v in (L.V_PHI1, L.V_PHI2)
    ]
    values = dict(
        m_r=p[L.P_M_R],
        m_e=p[L.P_M_E],
        m_1=p[L.P_M1],
        m_2=p[L.P_M2],
        J_r=p[L.P_J_R],
        J_e=p[L.P_J_E],
        J_1=p[L.P_J1],
        J_2=p[L.P_J2],
        e_1=p[L.P_E1],
        e_2=p[L.P_E2],
        a_1=p[L.P_A1],
        h_1=p[L.P_H1],
        a_2=p[L.P_A2],
        h_2=p[L.P_H2],
        l_1=p[L.P_L1],
        l_2=p[L.P_L2],
        h=p[L.P_H],
        beta=p[L.P_BETA],
        k_x=p[L.P_K_X],
        k_y=p[L.P_K_Y],
        k_tau=p[L.P_K_TAU],
        b_x=p[L.P_B_X_NUM] / speed,
        b_y=p[L.P_B_Y_NUM] / speed,
        b_tau=p[L.P_B_TAU_NUM] / speed,
        b_s1=p[L.P_BS1],
        b_s2=p[L.P_BS2],
        g=p[L.P_G],
        M_1=torque[0],
        M_2=torque[1],
    )
    return [values[n] for n in derive_eom.PARAM_NAMES]


@pytest.mark.parametrize("excitation", [40, 80])
def test_mass_matrix_and_forces_equal_the_symbolic_derivation_at_random_states(
    symbolic, excitation
):
    M_sym, rhs_sym = symbolic
    sim = Simulation(
        {"excitation_n": excitation, "spring_depth_h_m": 0.03}
    )  # h != 0 exercises every term
    p = sim.p
    p[L.P_OMEGA_SS], p[L.P_OMEGA_UT] = 160.0, 144.0
    rng = np.random.default_rng(7)
    for _ in range(25):
        s = _random_state(rng, p)
        M = np.zeros((L.N_Q, L.N_Q))
        rhs = np.zeros(L.N_Q)
        mass_matrix_and_forces(s, p, np.zeros(L.N_FEED_FORCE), M, rhs, _trig(s))
        args = _symbolic_params(p, s)
        q, qd = s[: L.N_Q], s[L.N_Q : L.N_MACHINE]
        M_ref = np.array(M_sym(q, args), dtype=float)
        rhs_ref = np.array(rhs_sym(q, qd, args), dtype=float).ravel()
        np.testing.assert_allclose(M, M_ref, rtol=1e-12, atol=1e-14)
        # rhs terms reach ~1e4 N (springs); compare relative to the largest
        np.testing.assert_allclose(rhs, rhs_ref, rtol=1e-10, atol=1e-10 * np.abs(rhs_ref).max())


def test_mass_matrix_is_symmetric_positive_definite_and_the_reduced_solve_matches_a_full_solve():
    sim = Simulation()
    rng = np.random.default_rng(3)
    for _ in range(50):
        s = _random_state(rng, sim.p)
        M = np.zeros((L.N_Q, L.N_Q))
        rhs = np.zeros(L.N_Q)
        mass_matrix_and_forces(s, sim.p, np.zeros(L.N_FEED_FORCE), M, rhs, _trig(s))
        assert np.array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0.0
        qdd = np.array(
            machine_acceleration(
                s,
                machine_parameters(sim.p),
                machine_constants(sim.p),
                np.zeros(L.N_FEED_FORCE),
                _trig(s),
            )
        )
        np.testing.assert_allclose(
            qdd, np.linalg.solve(M, rhs), rtol=1e-9, atol=1e-9 * np.abs(qdd).max()
        )


def test_kloss_torque_peaks_at_the_breakdown_speed_and_vanishes_at_synchronism():
    M_ut, w_ss, w_ut = 5.0, 160.0, 144.0
    assert motor_torque(M_ut, w_ss, w_ut, w_ss) == 0.0
    assert motor_torque(M_ut, w_ss, w_ut, w_ut) == pytest.approx(M_ut, rel=1e-12)
    speeds = np.linspace(0.0, w_ss, 20001)
    torques = np.array([motor_torque(M_ut, w_ss, w_ut, w) for w in speeds])
    assert speeds[np.argmax(torques)] == pytest.approx(w_ut, abs=0.01)
    # above synchronism it brakes (generator region), symmetric in slip
    assert motor_torque(M_ut, w_ss, w_ut, w_ss + 16.0) == pytest.approx(-M_ut, rel=1e-12)
    # unpowered drive: no torque, also standing still, where both slips and the denominator are 0
    assert motor_torque(M_ut, 0.0, 0.0, 100.0) == 0.0
    assert motor_torque(M_ut, 0.0, 0.0, 0.0) == 0.0


def test_eliminator_stop_pushes_back_only_beyond_the_stroke():
    sim = Simulation(
        {
            "eliminator_stop_enabled": True,
            "eliminator_stroke_m": 0.012,
            "eliminator_stop_stiffness_n_m": 1.0e7,
        }
    )
    p = sim.p
    M = np.zeros((L.N_Q, L.N_Q))
    rhs = np.zeros(L.N_Q)
    s = np.zeros(L.N_STATE)
    for tau, extra in ((0.011, 0.0), (0.013, -1.0e7 * 0.001), (-0.014, 1.0e7 * 0.002)):
        s[L.TAU] = tau
        mass_matrix_and_forces(s, p, np.zeros(L.N_FEED_FORCE), M, rhs, _trig(s))
        assert rhs[L.TAU] == pytest.approx(-p[L.P_K_TAU] * tau + extra, rel=1e-12)
    assert math.isclose(sim.values["eliminator_stroke_m"], 0.012)
