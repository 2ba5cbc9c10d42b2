"""The cos/sin of the machine's angles that the multirate scheme carries from step to step
(trig.next_trig) and from chunk to chunk (trig.carried_trig, Simulation.trig_carry)."""

import numpy as np

from conveyor_twin.physics import layout as L
from conveyor_twin.physics.simulation import Simulation
from conveyor_twin.physics.trig import CARRY_LIMIT, RESYNC_STEPS


def _exact(state):
    return np.array(
        [f(state[i]) for i in (L.ALPHA, L.PHI1, L.PHI2) for f in (np.cos, np.sin)], dtype=float
    )


def _running(seconds):
    sim = Simulation({"feed_mass_kg": 1.0})
    sim.presynchronise(160.0, 144.0)
    sim.advance(seconds, 1e-3)
    return sim


def test_carried_cos_sin_stay_within_round_off_of_the_angles_over_a_long_run():
    sim = _running(2.0)  # 200 000 steps, the vibrators 320 rad on
    carry = sim.trig_carry
    assert 0 <= carry[-1] < RESYNC_STEPS
    np.testing.assert_allclose(carry[:-1], _exact(sim.state), rtol=0, atol=1e-14)


def test_a_changed_angle_between_chunks_is_taken_exactly_as_a_new_simulation_would():
    sim = _running(0.05)
    sim.state[L.PHI2] -= 0.3  # as synchronisation.phase_drift sets a vibrator back
    fresh = Simulation({"feed_mass_kg": 1.0})
    fresh.set_supply(sim.omega_ss, 144.0)
    fresh.state[:], fresh.q_feed[:], fresh.time_s = sim.state, sim.q_feed, sim.time_s
    assert np.isnan(fresh.trig_carry).all()
    a, b = sim.advance(0.01, 1e-4), fresh.advance(0.01, 1e-4)
    assert np.array_equal(a.data, b.data)


def test_a_restored_state_is_not_given_the_cos_sin_of_the_state_it_replaced():
    sim = _running(0.05)
    saved = sim.state.copy(), sim.q_feed.copy(), sim.time_s
    sim.advance(0.003, 1e-4)  # 300 steps on: the carried values belong to other angles
    assert np.abs(sim.trig_carry[:-1] - _exact(saved[0])).max() > 1e3 * CARRY_LIMIT
    sim.state[:], sim.q_feed[:], sim.time_s = saved
    again = sim.advance(0.01, 1e-4)
    fresh = Simulation({"feed_mass_kg": 1.0})
    fresh.set_supply(sim.omega_ss, 144.0)
    fresh.state[:], fresh.q_feed[:], fresh.time_s = saved
    assert np.array_equal(again.data, fresh.advance(0.01, 1e-4).data)
