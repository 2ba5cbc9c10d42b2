"""The periodic start: the linear machine's transition matrix, the shooting interval, the feed
carried with the trough, and a start whose free transient is gone (physics/periodic_start.py)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import load_node_params
from conveyor_twin.physics import engineering
from conveyor_twin.physics import layout as L
from conveyor_twin.physics.modes import linear_matrices, transition_matrix
from conveyor_twin.physics.periodic_start import (
    MACHINE_STATE,
    MIN_SEPARATION,
    MIN_SHRINK,
    move_machine_with_feed,
    shoot_periodic,
    shooting_interval,
)
from conveyor_twin.physics.settling import RESTING_THROW
from conveyor_twin.physics.simulation import presynchronised
from conveyor_twin.physics.surface import bodies_below, surface_at
from conveyor_twin.physics.steady import run_steady
from conveyor_twin.physics.window import Window
from conveyor_twin.physics.workspace import SURF_ETA


def _values(**overrides):
    return load_node_params(SIM_PARAMS, "sim_node", None, {"excitation_n": 40, **overrides})


def test_the_transition_matrix_is_the_linear_machines_free_motion_within_1e_9():
    p = presynchronised(_values(feed_mass_kg=2.0), 150.0, 0.1).p
    M, C, K = linear_matrices(p, 150.0)
    Mi, n = np.linalg.inv(M), len(M)

    def free(_t, s):
        return np.concatenate([s[n:], -Mi @ (K @ s[:n] + C @ s[n:])])

    s0 = np.array([1e-4, -2e-4, 3e-4, 5e-4, 0.01, -0.02, 0.005, 0.03])
    end = solve_ivp(free, (0.0, 0.3), s0, method="DOP853", rtol=1e-12, atol=1e-15).y[:, -1]
    assert transition_matrix(p, 150.0, 0.3) @ s0 == pytest.approx(end, rel=1e-9, abs=1e-12)


def test_the_shooting_interval_keeps_every_free_mode_half_a_unit_from_a_whole_turn():
    """At 2 kg and 150 rad/s the second mode (~162 rad/s) beats with the forcing every ~0.5 s:
    over 12 periods it has turned nearly 13 times and is hard to tell from the forced response
    (the first try of this start took 12 periods, and its correction doubled the transient); the
    interval chosen is a few periods, whole steps long."""
    p = presynchronised(_values(feed_mass_kg=2.0), 150.0, 0.1).p
    dt = 1e-5
    n, interval, phi = shooting_interval(p, 150.0, dt)
    assert 1 <= n <= 4
    assert interval == pytest.approx(n * 2 * math.pi / 150.0, abs=dt / 2)
    assert round(interval / dt) * dt == interval
    assert np.min(np.abs(np.linalg.eigvals(phi) - 1.0)) >= MIN_SEPARATION
    twelve = transition_matrix(p, 150.0, 12 * 2 * math.pi / 150.0)
    assert np.min(np.abs(np.linalg.eigvals(twelve) - 1.0)) < MIN_SEPARATION


def test_moving_the_machine_carries_the_feed_with_the_surface_so_no_contact_changes():
    sim = presynchronised(_values(feed_mass_kg=2.0), 150.0, 0.1)
    sim.advance(0.05)

    def compressions():
        eta = sim.state[L.ETA : L.ETA + L.N_PARTICLES]
        return bodies_below(surface_at(sim.state, sim.p)[SURF_ETA], eta) - eta

    before = compressions()
    machine = sim.state[MACHINE_STATE]
    moved = machine + np.array([2e-5, -3e-5, 4e-5, 1e-4, 1e-3, -2e-3, 3e-3, 5e-3])
    move_machine_with_feed(sim, moved)
    after = compressions()
    assert sim.state[MACHINE_STATE] == pytest.approx(moved, abs=0)
    assert after == pytest.approx(before, abs=1e-15)


def _block_amplitudes(sim, blocks):
    return np.array([Window.of(sim.advance(0.25, 1e-4)).trough.amplitude_m for _ in range(blocks)])


@pytest.mark.slow
def test_a_periodic_start_beats_by_under_0_2_percent_where_the_harmonic_one_beats_by_5():
    """2 kg at 150 rad/s: the harmonic start's trough amplitude swings by about +-6 % from one
    quarter second to the next (the second mode ringing down, 3 s time constant); shot, by less
    than 0.2 % over the same time from the start."""
    values = _values(feed_mass_kg=2.0)
    harmonic = presynchronised(values, 150.0, 0.1)
    harmonic.advance(0.4)
    shot = presynchronised(values, 150.0, 0.1)
    result = shoot_periodic(shot, 60.0)
    assert result.corrections >= 1 and result.defects[-1] < 1e-3
    assert shot.time_s < 1.0
    swing = _block_amplitudes(harmonic, 4)
    shot_swing = _block_amplitudes(shot, 4)
    assert np.ptp(swing) / np.mean(swing) > 0.05
    assert np.ptp(shot_swing) / np.mean(shot_swing) < 0.002


def test_a_correction_that_does_not_halve_the_change_is_undone_and_its_time_stays_spent():
    """4 kg at 160.5 rad/s, a hopping feed: the linear machine's correction makes the change over
    the next interval larger (0.54 -> 0.78), so the state goes back to the uncorrected one: that
    of a start left alone for one interval, bit for bit."""
    values = _values(feed_mass_kg=4.0)
    shot = presynchronised(values, 160.5, 0.1)
    result = shoot_periodic(shot, 60.0)
    assert result.corrections == 0 and len(result.defects) == 2
    assert result.defects[1] > MIN_SHRINK * result.defects[0]
    alone = presynchronised(values, 160.5, 0.1)
    alone.advance(shot.time_s / 2)
    assert shot.time_s == pytest.approx(2 * alone.time_s, abs=1e-12)
    np.testing.assert_array_equal(shot.state, alone.state)


def _told_and_shown_throw(feed_mass_kg, omega_ss):
    """The throw number a periodic start tells the settling, and the one its next block shows."""
    sim = presynchronised(_values(feed_mass_kg=feed_mass_kg), omega_ss, 0.1)
    told = shoot_periodic(sim, 60.0).throw_number
    w = Window.of(sim.advance(0.5, 1e-4))
    return told, engineering.throw_number(
        w.trough.z_amplitude_m, w.speed_rad_s, float(sim.p[L.P_G])
    )


def test_the_periodic_start_tells_a_resting_feeds_throw_number_within_1_percent():
    told, shown = _told_and_shown_throw(4.0, 150.0)
    assert told == pytest.approx(shown, rel=0.01) and shown < RESTING_THROW  # 0.29


def test_a_hopping_feed_is_told_hopping_by_the_periodic_start():
    """1 kg/163 rad/s: its transient is still large after the start (6.8 told, 5.1 shown), but
    both are far above the resting feed's."""
    told, shown = _told_and_shown_throw(1.0, 163.0)
    assert told > 4.0 and shown > 4.0


def test_shooting_advances_no_further_than_its_budget():
    sim = presynchronised(_values(feed_mass_kg=2.0), 150.0, 0.1)
    nothing = shoot_periodic(sim, 0.0)
    assert nothing.defects == () and math.isnan(nothing.throw_number)  # nothing run, nothing told
    assert sim.time_s == 0.0
    shoot_periodic(sim, 0.2)
    assert 0.0 < sim.time_s <= 0.2


@pytest.mark.slow
def test_a_periodic_start_settles_sooner_on_the_same_operating_point_within_0_05_percent():
    values = _values(feed_mass_kg=2.0)
    shot = run_steady(values, 150.0)
    harmonic = run_steady(values, 150.0, periodic_start=False)
    assert shot["periodic_start"] and not harmonic["periodic_start"]
    assert shot["settled"] and harmonic["settled"]
    assert shot["settle_time_s"] < 0.6 * harmonic["settle_time_s"]
    for field in ("trough_amplitude_m", "tau_amplitude_m", "speed_rad_s"):
        assert shot[field] == pytest.approx(harmonic[field], rel=5e-4), field
    assert shot["transport_velocity_m_s"] == pytest.approx(
        harmonic["transport_velocity_m_s"], rel=0.01
    )


def test_an_undone_correction_leaves_the_kept_intervals_state_and_throw_number():
    # 0.3 kg at 163 rad/s hops: the first correction does not halve the change and is undone.
    # The settling then starts from the first interval's end, and its blocks follow that
    # interval's throw number, not that of the interval run after the correction.
    undone = presynchronised(_values(feed_mass_kg=0.3), 163.0, 0.1)
    start = shoot_periodic(undone, 5.0)
    assert start.corrections == 0 and len(start.defects) == 2
    kept = presynchronised(_values(feed_mass_kg=0.3), 163.0, 0.1)
    first = shoot_periodic(kept, 5.0, max_corrections=0)  # the first interval only
    assert len(first.defects) == 1
    np.testing.assert_array_equal(undone.state, kept.state)
    assert start.throw_number == first.throw_number
