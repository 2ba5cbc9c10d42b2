"""Linear modes of Table 1 (SPEC §1) and the Frahm frequency (eq. 2)."""

import math

import numpy as np
import pytest

from conveyor_twin.physics.modes import (
    frahm_frequency,
    harmonic_response,
    linear_matrices,
    natural_modes,
)
from conveyor_twin.physics.layout import P_BETA
from conveyor_twin.physics.simulation import Simulation


def test_empty_machine_has_the_first_cluster_between_36_and_51_and_the_second_resonance_at_162_5():
    modes = natural_modes(Simulation().p, "none")
    w = [m.natural_frequency_rad_s for m in modes]
    assert w[0] == pytest.approx(35.8, abs=0.2)  # pitch on the springs
    assert w[1] == pytest.approx(48.6, abs=0.2)  # along beta, eliminator moving with the trough
    assert w[2] == pytest.approx(51.3, abs=0.2)  # across beta
    assert w[3] == pytest.approx(162.5, abs=0.2)  # eliminator against the trough
    # the second resonance of a 2-mass chain along beta (trough on 2 k_y, eliminator on k_tau)
    m_t, m_e, k_s, k_t = 28.083, 26.0, 2 * 71040.0, 320002.0
    a, b, c = m_t * m_e, -(m_t * k_t + m_e * (k_s + k_t)), k_s * k_t
    assert w[3] == pytest.approx(
        math.sqrt((-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)), rel=1e-3
    )
    assert modes[3].damping_ratio == pytest.approx(0.0017, abs=0.0003)  # SPEC: ~0.002


def test_frahm_frequency_is_sqrt_k_tau_over_m_e():
    p = Simulation().p
    assert frahm_frequency(p) == pytest.approx(math.sqrt(320002.0 / 26.0), rel=1e-12)
    assert frahm_frequency(p) == pytest.approx(110.9, abs=0.1)


def test_feed_pulls_the_second_resonance_down_and_rigid_coupling_pulls_harder():
    w = {}
    for mass in (0.3, 4.0):
        p = Simulation({"feed_mass_kg": mass}).p
        w[mass] = {
            c: natural_modes(p, c)[3].natural_frequency_rad_s for c in ("vertical", "rigid")
        }
    assert w[4.0]["vertical"] < w[0.3]["vertical"] < 162.5
    assert w[4.0]["rigid"] < w[4.0]["vertical"]


def test_harmonic_response_vanishes_for_the_trough_at_the_frahm_frequency():
    sim = Simulation()
    p = sim.p
    z = harmonic_response(p, frahm_frequency(p), 0.0, -2 * p[P_BETA])
    z_work = harmonic_response(p, 160.0, 0.0, -2 * p[P_BETA])
    assert abs(z[0]) < 0.02 * abs(z_work[0]) and abs(z[1]) < 0.02 * abs(z_work[1])
    M, C, K = linear_matrices(p, 160.0)
    assert np.allclose(M, M.T) and np.allclose(K, K.T)
