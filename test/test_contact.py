"""Feed contact (eqs. 7-8) on a still trough: static deflection and restitution."""

import math

import numpy as np
import pytest

from conveyor_twin.physics import layout as L
from conveyor_twin.physics.simulation import Simulation
from conveyor_twin.physics.surface import bodies_below, surface_under_columns

G, K, R = 9.81, 1.0e8, 0.13
STILL = {"breakdown_torque_n_m": 0.0}  # motors unpowered: the trough only moves under the feed


def _compressions(sim, record):
    """Contact compression of every particle on the body below it, (n, 20)."""
    surface, _ = surface_under_columns(record, sim.p)
    return bodies_below(surface, record.eta) - record.eta


def _load_over_k(feed_mass):
    layer = np.arange(L.N_PARTICLES) // L.N_COLUMNS
    return feed_mass / L.N_PARTICLES * G * (L.N_LAYERS - layer) / K


@pytest.mark.parametrize("feed_mass", [0.3, 1.0, 4.0])
def test_seated_feed_is_in_static_equilibrium_with_each_contact_compressed_by_its_load_over_k(
    feed_mass,
):
    from conveyor_twin.physics import feed, workspace

    sim = Simulation({**STILL, "feed_mass_kg": feed_mass})
    s, p = sim.state, sim.p
    samples = np.zeros((1, workspace.N_SURF, L.N_COLUMNS))
    feed.surface_kinematics(
        s[L.X], s[L.Y], s[L.ALPHA], s[L.V_X], s[L.V_Y], s[L.V_ALPHA], p, samples[0]
    )
    W = feed.feed_workspace()
    feed.load_stage(W, workspace.W_S, s, L.XI)
    feed.set_surface(W, workspace.W_S, samples, 0)
    feed.feed_acceleration(W, workspace.W_S, workspace.W_A, feed.feed_constants(p))
    padded_eta = W[
        workspace.W_S + workspace.B_ETA : workspace.W_S + workspace.B_ETA + workspace.N_PADDED
    ]
    compression = (
        padded_eta[: L.N_PARTICLES] - padded_eta[L.N_COLUMNS : L.N_COLUMNS + L.N_PARTICLES]
    )  # body below minus particle
    np.testing.assert_allclose(compression, _load_over_k(feed_mass), rtol=1e-6)
    acc_eta = W[workspace.W_A + workspace.A_ETA : workspace.W_A + workspace.A_ETA + L.N_PARTICLES]
    assert np.abs(acc_eta).max() < 1e-9 * G  # vertical accelerations: round-off only


@pytest.mark.parametrize("feed_mass", [0.3, 1.0, 4.0])
def test_seated_feed_stays_at_rest_on_a_still_trough(feed_mass):
    """Eq. 7 unloads along k R^2: round-off alone lets a resting contact creep deeper, but only
    within its rest set [load/k, load/(k R^2)] (nanometres), and the stack stays at rest.

    With the default numerics (a resting feed takes the sub-steps its contact period needs) the
    chatter of a contact's compression is 0.64 of its static compression at 0.3 kg (4 sub-steps),
    0.46 at 1 kg (3) and 0.35 at 4 kg (2); 4 sub-steps everywhere gave 0.64, 0.33, 0.18."""
    sim = Simulation({**STILL, "feed_mass_kg": feed_mass})
    record = sim.advance(0.2, 1e-4)
    load_over_k = _load_over_k(feed_mass)
    compressions = _compressions(sim, record)
    c = compressions[-1]
    assert np.all(c > 0.99 * load_over_k) and np.all(c < load_over_k / R**2)
    # at rest: what remains is chatter at the contact frequency, smaller than each contact's
    # static compression (nanometres)
    assert np.all(np.ptp(compressions[-500:], axis=0) < load_over_k)


def _drop(feed_mass, height, values):
    """Drop column 0's bottom particle from ``height`` onto the still trough; return v_out /
    v_in."""
    sim = Simulation({**STILL, "feed_mass_kg": feed_mass, **values})
    s = sim.state
    for j in range(1, L.N_LAYERS):  # upper layers far above: they fall freely, out of the way
        for c in range(L.N_COLUMNS):
            s[L.ETA + L.particle_index(c, j)] = 10.0 * j
    s[L.ETA + L.particle_index(0, 0)] += height
    sim.q_feed[1] = -(L.N_COLUMNS - 1) * feed_mass / L.N_PARTICLES * G
    record = sim.advance(0.06, 1e-6 if values.get("time_step_s", 1e-5) < 1e-5 else 1e-5)
    surface, surface_d = surface_under_columns(record, sim.p)
    rel_v = np.gradient(record.eta[:, 0], record.t) - surface_d[:, 0]
    hit = int(np.argmax(surface[:, 0] - record.eta[:, 0] > 0.0))
    return rel_v[hit:].max() / -rel_v[hit - 2]


def _bilinear_rebound_ratio(m, v_in):
    """Exact rebound of eq. 7 with gravity: compress with k, restitute with k R^2."""
    d_max = (m * G + math.sqrt((m * G) ** 2 + K * m * v_in**2)) / K
    return math.sqrt(max(K * R * R * d_max**2 - 2 * m * G * d_max, 0.0) / m) / v_in


@pytest.mark.parametrize("feed_mass", [0.3, 1.0])
def test_dropped_particle_rebounds_with_the_restitution_of_eq_7_at_default_settings(feed_mass):
    height = 0.005
    expected = _bilinear_rebound_ratio(feed_mass / L.N_PARTICLES, math.sqrt(2 * G * height))
    assert expected == pytest.approx(
        R, rel=0.06
    )  # gravity during the ~0.3 ms contact lowers it a little
    ratio = _drop(feed_mass, height, {})
    assert ratio == pytest.approx(expected, rel=0.08)


def test_plain_paper_step_overestimates_the_rebound_of_light_particles():
    """dt = 1e-5 s under-resolves a contact period of ~1e-4 s: the effective restitution is far
    off."""
    m = 0.3 / L.N_PARTICLES
    expected = _bilinear_rebound_ratio(m, math.sqrt(2 * G * 0.005))
    plain = _drop(0.3, 0.005, {"integrator": "monolithic", "contact_substeps": 1})
    default = _drop(0.3, 0.005, {})
    assert abs(plain / expected - 1) > 0.5
    assert abs(default / expected - 1) < abs(plain / expected - 1) / 5


@pytest.mark.parametrize("contact_exponent", [1.0, 1.5])
def test_each_particle_feels_its_own_contact_and_the_reaction_of_the_one_above(contact_exponent):
    """Eq. 10 from the forces left in W: the linear law evaluates the contact above a particle a
    second time (feed.feed_acceleration), which must be the same force to rounding; the top layer
    has nothing above it, even flying high (the work array's phantom layer)."""
    from conveyor_twin.physics import feed, workspace as WS

    sim = Simulation({"feed_mass_kg": 2.0, "contact_exponent": contact_exponent})
    p = sim.p
    rng = np.random.default_rng(7)
    W = feed.feed_workspace()
    blk = WS.W_S
    top = L.N_PARTICLES - L.N_COLUMNS
    # a stack compressed by up to twice its load, sliding, with the top layer 2 mm up in flight
    eta = -np.repeat(np.arange(1, L.N_LAYERS + 1), L.N_COLUMNS) * 2e-5 * rng.uniform(0, 2, 20)
    eta[top:] = 2e-3
    for i in range(L.N_PARTICLES):
        W[blk + WS.B_ETA + L.N_COLUMNS + i] = eta[i]
        W[blk + WS.B_ETA_D + L.N_COLUMNS + i] = 0.01 * rng.standard_normal()
        W[blk + WS.B_XI_D + L.N_COLUMNS + i] = 0.01 * rng.standard_normal()
    for k in range(L.N_COLUMNS):  # the surface, slightly above the bottom layer's base
        W[blk + WS.B_ETA + k] = 1e-6 * rng.standard_normal()
        W[blk + WS.B_ETA_D + k] = 0.01 * rng.standard_normal()
        W[blk + WS.B_XI_D + k] = 0.01 * rng.standard_normal()
    feed.feed_acceleration(W, blk, WS.W_A, feed.feed_constants(p))
    normal = W[WS.W_F : WS.W_F + L.N_PARTICLES]
    tangential = W[WS.W_T : WS.W_T + L.N_PARTICLES]
    assert (normal[:top] > 0.0).sum() >= 10  # most contacts below the top layer are closed
    above_n = np.append(normal[L.N_COLUMNS :], np.zeros(L.N_COLUMNS))
    above_t = np.append(tangential[L.N_COLUMNS :], np.zeros(L.N_COLUMNS))
    m_n, g = p[L.P_M_N], p[L.P_G]
    acc_xi = W[WS.W_A + WS.A_XI : WS.W_A + WS.A_XI + L.N_PARTICLES]
    acc_eta = W[WS.W_A + WS.A_ETA : WS.W_A + WS.A_ETA + L.N_PARTICLES]
    scale = np.abs(normal).max() / m_n
    np.testing.assert_allclose(acc_eta, (normal - above_n) / m_n - g, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(acc_xi, (tangential - above_t) / m_n, rtol=0, atol=1e-12 * scale)
    # the flying top layer: gravity only
    np.testing.assert_array_equal(normal[top:], 0.0)
    np.testing.assert_allclose(acc_eta[top:], -g, rtol=1e-15)
