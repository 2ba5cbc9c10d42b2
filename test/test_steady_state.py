"""Steady states of the full model at the working point and at the Frahm frequency (SPEC §3)."""
import pytest

from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import load_node_params
from conveyor_twin.physics.modes import frahm_frequency
from conveyor_twin.physics.simulation import Simulation
from conveyor_twin.physics.steady import run_steady
from conveyor_twin.physics.synchronisation import phase_drift

pytestmark = pytest.mark.slow


def _values(**overrides):
    return load_node_params(SIM_PARAMS, "sim_node", None, overrides)


@pytest.fixture(scope="module")
def working_point():
    """40 N, 1 kg, on the rising slope just below the twin's second resonance (~162 rad/s)."""
    return run_steady(_values(feed_mass_kg=1.0, excitation_n=40), 160.0, settle_max_s=40.0, measure_s=2.0)


def test_working_point_is_steady_synchronised_and_rectilinear_within_2_deg_of_30(working_point):
    r = working_point
    assert r["settled"]
    assert r["synchronised"]
    assert abs(r["speed_difference_rad_s"]) < 1e-3
    assert r["trough_direction_deg"] == pytest.approx(30.0, abs=2.0)
    assert r["trough_minor_to_major"] < 0.02
    assert r["speed_rad_s"] == pytest.approx(160.0, abs=0.5)  # synchronous less the slip
    assert r["speed_rad_s"] < 160.0
    assert r["transport_velocity_m_s"] > 0.02  # the feed is thrown and moves forward


def test_frahm_frequency_stills_the_trough_and_stops_transport(working_point):
    values = _values(feed_mass_kg=1.0, excitation_n=40)
    w_frahm = frahm_frequency(Simulation(values).p)
    slip = working_point["omega_ss_rad_s"] - working_point["speed_rad_s"]
    r = run_steady(values, w_frahm + slip * w_frahm / 160.0, settle_max_s=20.0, measure_s=2.0)
    assert r["speed_rad_s"] == pytest.approx(w_frahm, abs=0.3)
    assert abs(r["transport_velocity_m_s"]) < 0.01
    assert r["trough_amplitude_m"] < 0.05 * working_point["trough_amplitude_m"]


def test_phase_offset_pulls_back_below_the_second_resonance_and_runs_away_above_it():
    values = _values(feed_mass_kg=1.0, excitation_n=40, contact_substeps=2)
    below = phase_drift(values, 160.0, offset_rad=0.3, duration_s=4.0)
    above = phase_drift(values, 165.0, offset_rad=0.3, duration_s=4.0)
    assert below.stable and 5.0 < below.time_constant_s < 600.0
    assert not above.stable
