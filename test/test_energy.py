"""Invariants of the integrator on the machine alone (motors off, feed off)."""

import numpy as np
import pytest

from conveyor_twin.physics import layout as L
from conveyor_twin.physics.energy import machine_energy
from conveyor_twin.physics.simulation import Simulation

UNDRIVEN = {
    "breakdown_torque_n_m": 0.0,
    "bearing_damping_1_n_m_s": 0.0,
    "bearing_damping_2_n_m_s": 0.0,
}
UNDAMPED = {
    **UNDRIVEN,
    "suspension_damping_x_speed_product_n_per_m": 0.0,
    "suspension_damping_y_speed_product_n_per_m": 0.0,
    "eliminator_damping_speed_product_n_per_m": 0.0,
}


def _spinning(values, scheme):
    sim = Simulation({**values, "integrator": scheme, "time_step_s": 1.0e-5}, feed=False)
    s = sim.state
    s[L.V_PHI1], s[L.V_PHI2] = 160.0, 155.0
    s[L.X], s[L.Y], s[L.ALPHA], s[L.TAU] = 1e-3, -5e-4, 2e-3, 2e-3
    s[L.V_TAU] = 0.3
    return sim


def _energies(sim, record):
    s = np.zeros(L.N_STATE)
    out = []
    for q, qd in zip(record.q, record.qd):
        s[: L.N_Q], s[L.N_Q : L.N_MACHINE] = q, qd
        out.append(machine_energy(s, sim.p))
    return np.array(out)


@pytest.mark.parametrize("scheme", ["multirate", "monolithic"])
def test_energy_is_conserved_to_1e_6_over_one_second_without_motors_damping_and_feed(scheme):
    sim = _spinning(UNDAMPED, scheme)
    e0 = machine_energy(sim.state, sim.p)
    energies = _energies(sim, sim.advance(1.0, 1e-3))
    drift = np.abs(energies - e0).max() / e0
    assert drift < 1e-6, f"relative energy drift {drift:.2e}"
    # the vibration really exchanges energy with the rotors (the test is not trivially static)
    assert np.ptp(sim.advance(0.1, 1e-4).qd[:, L.PHI1]) > 1e-3


def test_energy_never_increases_with_damping_and_no_motors():
    sim = _spinning(UNDRIVEN, "multirate")
    e0 = machine_energy(sim.state, sim.p)
    energies = np.concatenate([[e0], _energies(sim, sim.advance(1.0, 1e-3))])
    assert np.diff(energies).max() <= 1e-10 * e0
    assert energies[-1] < energies[0]
