"""The exact free-flight step of the multirate integrator: it changes the cost, not the result."""

import numpy as np
import pytest

from conveyor_twin.physics import layout as L
from conveyor_twin.physics import contact_resolution, feed, workspace
from conveyor_twin.physics.feed_step import (
    clear_of_trough_at_samples,
    clear_of_trough_throughout,
    feed_rests,
    free_flight,
    particles_stay_apart,
)
from conveyor_twin.physics.simulation import Simulation
from conveyor_twin.physics.surface import surface_under_columns
from conveyor_twin.physics.window import Window
from conveyor_twin.physics.surface_interpolation import hermite_table, interpolate_heights

DT, N_SUB, G = 1e-5, 4, 9.81


def feed_stays_free(f, samples, dt, n_sub, g):
    """The integrator's free-flight rule as the surface samples decide it: no particle touches
    another, nor the trough, during the step."""
    return particles_stay_apart(f, dt) and clear_of_trough_at_samples(f, samples, dt, n_sub, g)


def _running(feed_mass, omega_ss, seconds):
    # every step with the same sub-steps: where the feed rests a step takes fewer
    # (contact_steps_per_period), and a contact at the rest limit could then switch a step between
    # the two on a round-off difference, a jump of the discretisation's size (1 kg/160 rad/s: up
    # to 5e-7 in the trough's velocities), not of the free-flight step's
    sim = Simulation(
        {"feed_mass_kg": feed_mass, "exact_free_flight": False, "contact_steps_per_period": 0.0}
    )
    sim.presynchronise(omega_ss, 0.9 * omega_ss)
    sim.advance(seconds, 1e-3)
    return sim


def _both_ways(sim, duration_s, record_every_s):
    """Advance copies of ``sim``'s state with the sub-steps only and with the free-flight step
    (the whole integrator state: with the carried cos/sin of the angles too, so that the two runs
    differ in nothing else)."""
    state, q_feed, trig, t = sim.state.copy(), sim.q_feed.copy(), sim.trig_carry.copy(), sim.time_s
    out = {}
    for exact in (False, True):
        sim.state[:], sim.q_feed[:], sim.trig_carry[:], sim.time_s = state, q_feed, trig, t
        sim.exact_flight = exact
        out[exact] = (sim.advance(duration_s, record_every_s), sim.state.copy())
    return out


def test_free_flight_step_reproduces_the_substepped_feed_to_round_off_over_a_vibration_period():
    sim = _running(1.0, 160.0, 0.3)
    out = _both_ways(sim, 0.04, DT)  # one period at 160 rad/s: a flight and a landing per column
    (rec, s_sub), (_, s_free) = out[False], out[True]
    # the feed really flies in this window: every contact open in a good part of the steps
    surface, _ = surface_under_columns(rec, sim.p)
    gaps = rec.eta - np.concatenate([surface, rec.eta[:, : L.N_PARTICLES - L.N_COLUMNS]], axis=1)
    assert (gaps > 0.0).all(axis=1).mean() > 0.3
    # round-off, grown by the impacts; one missed contact would move the trough's velocity by ~1e-5
    # m/s
    np.testing.assert_allclose(s_free[: L.N_MACHINE], s_sub[: L.N_MACHINE], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(
        s_free[L.ETA : L.ETA + L.N_PARTICLES],
        s_sub[L.ETA : L.ETA + L.N_PARTICLES],
        rtol=0,
        atol=1e-10,
    )  # m


def test_free_flight_step_leaves_the_measured_operating_point_unchanged():
    sim = _running(0.3, 161.0, 2.0)
    windows = {exact: Window.of(rec) for exact, (rec, _) in _both_ways(sim, 2.0, 1e-4).items()}
    sub, free = windows[False], windows[True]
    # light feed at high throw is chaotic: round-off differences decorrelate the particles, so the
    # mean velocity agrees statistically (the convergence study's spread there is several %)
    assert free.transport_velocity_m_s == pytest.approx(sub.transport_velocity_m_s, rel=0.02)
    assert free.trough.amplitude_m == pytest.approx(sub.trough.amplitude_m, rel=1e-3)
    assert free.tau_amplitude_m == pytest.approx(sub.tau_amplitude_m, rel=1e-3)


def _still_surface(height=0.0, velocity=0.0):
    samples = np.zeros((2 * N_SUB + 1, workspace.N_SURF, L.N_COLUMNS))
    for j in range(2 * N_SUB + 1):
        samples[j, workspace.SURF_ETA] = height + velocity * j * DT / (2 * N_SUB)
        samples[j, workspace.SURF_ETA_D] = velocity
    return samples


def _airborne_feed():
    """Every particle 1 mm above what it rests on, all moving up together at 0.1 m/s."""
    f = np.zeros(workspace.N_FEED)
    for i in range(L.N_PARTICLES):
        f[workspace.FEED_ETA + i] = 1e-3 * (i // L.N_COLUMNS + 1)
        f[workspace.FEED_ETA_D + i] = 0.1
    return f


def test_free_flight_check_accepts_a_feed_clear_of_every_contact():
    assert feed_stays_free(_airborne_feed(), _still_surface(), DT, N_SUB, G)


def test_free_flight_check_refuses_a_step_in_which_a_particle_reaches_the_trough():
    f = _airborne_feed()
    f[workspace.FEED_ETA + 2] = 1e-6  # 1 um above the trough ...
    f[
        workspace.FEED_ETA_D + 2
    ] = -0.2  # ... closing at 0.2 m/s: contact after 5 us, inside the step
    assert not feed_stays_free(f, _still_surface(), DT, N_SUB, G)
    f[workspace.FEED_ETA_D + 2] = 0.1
    # the trough rising into the particle instead (0.3 m/s for 10 us = 3 um > 1 um)
    assert not feed_stays_free(f, _still_surface(velocity=0.3), DT, N_SUB, G)


def test_free_flight_check_refuses_a_step_in_which_two_particles_meet():
    f = _airborne_feed()
    upper = L.particle_index(3, 2)
    lower = L.particle_index(3, 1)
    f[workspace.FEED_ETA + upper] = f[workspace.FEED_ETA + lower] + 1e-7  # 0.1 um apart ...
    f[workspace.FEED_ETA_D + upper] = (
        f[workspace.FEED_ETA_D + lower] - 0.02
    )  # ... closing at 2 cm/s: 5 us
    assert not feed_stays_free(f, _still_surface(), DT, N_SUB, G)
    f[workspace.FEED_ETA_D + upper] = (
        f[workspace.FEED_ETA_D + lower] - 0.005
    )  # 20 us: after the step
    assert feed_stays_free(f, _still_surface(), DT, N_SUB, G)


def test_free_flight_check_refuses_a_resting_stack():
    sim = Simulation({"breakdown_torque_n_m": 0.0})
    samples = np.zeros((2 * N_SUB + 1, workspace.N_SURF, L.N_COLUMNS))
    for j in range(2 * N_SUB + 1):
        s = sim.state
        feed.surface_kinematics(
            s[L.X], s[L.Y], s[L.ALPHA], s[L.V_X], s[L.V_Y], s[L.V_ALPHA], sim.p, samples[j]
        )
    assert not feed_stays_free(sim.state[L.XI :].copy(), samples, DT, N_SUB, G)


def _random_steps(n, seed):
    """``n`` random machine steps near a contact: a trough surface (random heights and rates at
    the step's ends, so accelerations up to ~100 g) under a feed whose bottom layer is from 1 nm
    to 1 mm above it, the other layers 1 mm apart."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        surf0 = np.zeros((workspace.N_SURF, L.N_COLUMNS))
        surf1 = np.zeros((workspace.N_SURF, L.N_COLUMNS))
        surf0[workspace.SURF_ETA] = rng.uniform(-1e-3, 1e-3, L.N_COLUMNS)
        surf0[workspace.SURF_ETA_D] = rng.uniform(-0.3, 0.3, L.N_COLUMNS)
        surf1[workspace.SURF_ETA_D] = surf0[workspace.SURF_ETA_D] + rng.uniform(-1e-2, 1e-2)
        surf1[workspace.SURF_ETA] = (
            surf0[workspace.SURF_ETA]
            + DT * 0.5 * (surf0[workspace.SURF_ETA_D] + surf1[workspace.SURF_ETA_D])
            + rng.uniform(-1e-11, 1e-11, L.N_COLUMNS)
        )
        f = np.zeros(workspace.N_FEED)
        for i in range(L.N_PARTICLES):
            layer, k = divmod(i, L.N_COLUMNS)
            lift = 10.0 ** rng.uniform(-9, -3) if layer == 0 else 1e-3 * layer
            f[workspace.FEED_ETA + i] = surf0[workspace.SURF_ETA, k] + lift
            f[workspace.FEED_ETA_D + i] = surf0[workspace.SURF_ETA_D, k] + rng.uniform(-0.3, 0.3)
        yield f, surf0, surf1


def _samples(surf0, surf1):
    samples = np.zeros((2 * N_SUB + 1, workspace.N_SURF, L.N_COLUMNS))
    interpolate_heights(surf0, surf1, hermite_table(DT, N_SUB), N_SUB, samples)
    return samples


def test_clearance_judged_at_the_step_ends_never_passes_a_step_the_samples_refuse():
    quick = slow = 0
    for f, surf0, surf1 in _random_steps(4000, seed=12):
        at_samples = clear_of_trough_at_samples(f, _samples(surf0, surf1), DT, N_SUB, G)
        throughout = clear_of_trough_throughout(f, surf0, surf1, DT, N_SUB, G)
        assert at_samples or not throughout, (f[: L.N_COLUMNS], surf0, surf1)
        quick += throughout
        slow += at_samples
    # not vacuous: of these steps near a contact the samples pass ~900, the end test ~420 of them
    assert 0.3 * slow < quick < slow


def test_a_feed_that_flew_through_a_step_does_not_rest_at_its_end():
    """What lets the integrator skip the rest test after a free-flight step."""
    sim = Simulation({"feed_mass_kg": 1.0})
    rest = contact_resolution.rest_limits(sim.p)
    flights = 0
    for f, surf0, surf1 in _random_steps(4000, seed=13):
        if not feed_stays_free(f, _samples(surf0, surf1), DT, N_SUB, G):
            continue
        flights += 1
        free_flight(f, DT, G)
        assert not feed_rests(f, surf1, rest)
    assert flights > 500  # ~900 of the 4000
