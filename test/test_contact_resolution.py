"""Fewer feed sub-steps where every contact rests, more where a light feed's contacts need them
(``contact_steps_per_period``)."""

import math

import numpy as np
import pytest

from conveyor_twin.errors import ConfigError
from conveyor_twin.physics import contact_resolution as cr
from conveyor_twin.physics import layout as L
from conveyor_twin.physics.simulation import Simulation, presynchronised
from conveyor_twin.physics.steady import run_steady
from conveyor_twin.physics.surface import surface_at
from conveyor_twin.physics.window import Window
from conveyor_twin.physics.workspace import REST_DELTA, REST_RATE, SURF_ETA, SURF_ETA_D


def test_contact_period_is_that_of_one_particle_on_the_contact_spring():
    sim = Simulation({"feed_mass_kg": 0.3})
    # 15 g on k_s = 1e8 N/m
    assert cr.contact_period_s(sim.p) == pytest.approx(2 * math.pi * math.sqrt(0.015 / 1e8), 1e-12)


@pytest.mark.parametrize("period_s", [1e-6, 3.3e-6, 7.695e-5, 1.405e-4, 2.81e-4, 1.0])
@pytest.mark.parametrize("per_period", [1.0, 30.0, 77.7])
def test_substeps_are_the_fewest_that_hold_the_resolution(period_s, per_period):
    dt = 1e-5
    n = cr.substeps_for(dt, period_s, per_period)
    assert n >= 1
    assert dt / n <= period_s / per_period * (1 + 1e-9)
    assert n == 1 or dt / (n - 1) > period_s / per_period


def test_a_whole_ratio_takes_no_extra_substep():
    # dt holds exactly 2 sub-steps of period / 30: rounding must not make it 3
    assert cr.substeps_for(1e-5, 30 * 0.5e-5, 30.0) == 2


@pytest.mark.parametrize("feed_kg, expected", [(0.3, 4), (1.0, 3), (2.0, 2), (4.0, 2), (5.0, 1)])
def test_a_resting_feed_keeps_the_proven_four_when_light_and_takes_fewer_when_heavier(
    feed_kg, expected
):
    sim = Simulation({"feed_mass_kg": feed_kg})
    assert (sim.n_sub, sim.n_rest) == (4, expected)


def test_resting_substeps_never_exceed_the_impacts_and_zero_switches_both_off():
    light = Simulation({"feed_mass_kg": 0.01, "contact_substeps": 4})
    assert light.n_rest == light.n_impact == 22
    heavy = Simulation({"feed_mass_kg": 4.0, "contact_steps_per_period": 0.0})
    assert heavy.n_rest == heavy.n_impact == 4
    assert Simulation({"feed_mass_kg": 0.002, "contact_steps_per_period": 0.0}).n_impact == 4


@pytest.mark.parametrize(
    "feed_kg, expected", [(4.0, 4), (0.3, 4), (0.1, 7), (0.01, 22), (0.002, 48), (1e-4, 214)]
)
def test_a_feed_lighter_than_the_proven_one_takes_as_many_substeps_per_contact_period(
    feed_kg, expected
):
    sim = Simulation({"feed_mass_kg": feed_kg})
    assert sim.n_impact == expected
    # the resolution 4 sub-steps give at 0.3 kg (30.8 a contact period), kept
    assert cr.contact_period_s(sim.p) / (sim.dt / sim.n_impact) >= 30.0


def test_the_added_substeps_stop_at_their_cap():
    # 1e-4 kg at a 1e-3 s step would need 21353 a step: the run would all but stop
    sim = Simulation({"feed_mass_kg": 1e-4, "time_step_s": 1e-3})
    assert sim.n_impact == cr.MAX_IMPACT_SUBSTEPS == 256


def test_a_light_hopping_feed_moves_forward_as_with_finer_substeps():
    # with 4 sub-steps (2.8 a contact period) this feed ran backwards: -0.17 m/s against
    # +0.14 m/s with 16 (chaotic: starts 1 nm apart differ by up to 17 %)
    values = Simulation({"feed_mass_kg": 0.002}).values
    point = run_steady(values, 162.0, settle_max_s=5.0, measure_s=1.0)
    assert point["contact_substeps"] == 48
    assert 0.1 < point["transport_velocity_m_s"] < 0.2


def test_a_new_feed_mass_chooses_the_resting_substeps_again():
    sim = Simulation({"feed_mass_kg": 0.3})
    sim.set_feed_mass(4.0)
    assert sim.n_rest == 2


def test_rest_limits_are_ten_times_each_layers_static_compression_and_its_rate():
    sim = Simulation({"feed_mass_kg": 4.0})
    limits = cr.rest_limits(sim.p)
    m_n, g, k = 0.2, 9.81, 1e8
    static = np.array([4, 3, 2, 1]) * m_n * g / k
    np.testing.assert_allclose(limits[REST_DELTA], 10 * static, rtol=1e-12)
    np.testing.assert_allclose(limits[REST_RATE], 10 * static * math.sqrt(k / m_n), rtol=1e-12)


def test_a_seated_feed_rests_and_a_lifted_or_struck_particle_does_not():
    sim = Simulation({"feed_mass_kg": 1.0})
    assert sim.feed_rests()
    top = L.particle_index(2, L.N_LAYERS - 1)
    sim.state[L.ETA + top] += 1e-6  # off the particle below: an open contact
    assert not sim.feed_rests()
    sim.reset()
    sim.state[L.ETA_DOT + L.particle_index(0, 0)] -= 0.05  # striking the trough at 5 cm/s
    assert not sim.feed_rests()


def _compression_and_rate(sim, i):
    """Contact i's compression and its rate, as feed_rests takes them."""
    s = sim.state
    surf = surface_at(s, sim.p)
    if i < L.N_COLUMNS:
        eta_below, rate_below = surf[SURF_ETA, i], surf[SURF_ETA_D, i]
    else:
        eta_below, rate_below = s[L.ETA + i - L.N_COLUMNS], s[L.ETA_DOT + i - L.N_COLUMNS]
    return eta_below - s[L.ETA + i], rate_below - s[L.ETA_DOT + i]


@pytest.mark.parametrize("layer", range(L.N_LAYERS))
@pytest.mark.parametrize("row", [REST_DELTA, REST_RATE])
def test_each_contact_is_judged_against_its_own_layers_limit(layer, row):
    # Pressing the column down from this layer on (or moving it at a rate) changes this contact
    # only: 1 % inside its limit it rests, 1 % beyond it not, whatever the other layers' limits.
    column = 3
    i = L.particle_index(column, layer)
    above = [L.particle_index(column, j) for j in range(layer, L.N_LAYERS)]
    for factor, rests in ((0.99, True), (1.01, False)):
        sim = Simulation({"feed_mass_kg": 2.0})
        limit = cr.rest_limits(sim.p)[row, layer]
        delta, rate = _compression_and_rate(sim, i)
        assert rate == 0.0 and 0.0 < delta < limit
        for j in above:
            if row == REST_DELTA:
                sim.state[L.ETA + j] -= factor * limit - delta
            else:
                sim.state[L.ETA_DOT + j] -= factor * limit
        assert sim.feed_rests() == rests, (factor, _compression_and_rate(sim, i), limit)


def test_heavy_feed_below_throw_one_rests_in_every_step_of_a_period():
    # 4 kg at 150 rad/s, settled: the whole stack rides the trough (throw number < 1)
    sim = presynchronised({"feed_mass_kg": 4.0}, 150.0, 0.1)
    sim.advance(1.0)
    period_steps = int(2 * math.pi / 150.0 / sim.dt)
    resting = 0
    for _ in range(0, period_steps, 8):
        resting += sim.feed_rests()
        sim.advance(8 * sim.dt)
    assert resting == len(range(0, period_steps, 8))


def test_the_substep_setting_reads_as_what_it_does():
    assert cr.describe(4, 0.0) == "4 sub-steps"
    assert cr.describe(4, 30.0) == (
        "4 sub-steps, fewer where the feed rests (30 per contact period)"
    )


def test_the_parameter_description_states_the_rest_factor_the_kernels_use():
    # params/ does not import physics/: this keeps the text and the constant together
    from conveyor_twin.params.sim import SIM_PARAMS

    spec = next(s for s in SIM_PARAMS if s.name == "contact_steps_per_period")
    assert f"within {cr.REST_FACTOR:g} times those of its static load" in spec.description


@pytest.mark.parametrize(
    "name, value", [("contact_substeps", 0), ("contact_steps_per_period", -1.0)]
)
def test_a_setting_out_of_range_is_refused_naming_what_is_allowed(name, value):
    with pytest.raises(ConfigError, match=rf"'{name}'.*allowed"):
        Simulation({name: value})


def _steady_window(values):
    sim = presynchronised({"feed_mass_kg": 4.0, **values}, 150.0, 0.1)
    sim.advance(3.0)
    return Window.of(sim.advance(1.0, 1e-4))


def test_a_resting_feed_on_fewer_substeps_keeps_its_steady_state():
    # docs/convergence.md, "heavy, resting feed": 2 sub-steps are +0.6 % in transport velocity and
    # +0.06 % in amplitude from 8; here against 4
    fewer = _steady_window({})
    four = _steady_window({"contact_steps_per_period": 0.0})
    assert fewer.trough.amplitude_m == pytest.approx(four.trough.amplitude_m, rel=1e-3)
    assert fewer.transport_velocity_m_s == pytest.approx(four.transport_velocity_m_s, rel=0.01)
