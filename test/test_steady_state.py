"""Steady states of the full model at the working point and at the Frahm frequency (SPEC §3)."""

import pytest

from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import load_node_params
from conveyor_twin.physics.modes import frahm_frequency
from conveyor_twin.physics.simulation import Simulation
from conveyor_twin.physics.steady import ENGINEERING_FIELDS, run_steady
from conveyor_twin.physics.synchronisation import phase_drift

pytestmark = pytest.mark.slow


def _values(**overrides):
    return load_node_params(SIM_PARAMS, "sim_node", None, overrides)


@pytest.fixture(scope="module")
def working_point():
    """40 N, 1 kg, on the rising slope just below the twin's second resonance (~162 rad/s)."""
    return run_steady(
        _values(feed_mass_kg=1.0, excitation_n=40), 160.0, settle_max_s=40.0, measure_s=2.0
    )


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


def test_the_steady_state_reports_the_engineering_outputs_of_a_phase():
    """Motor loads, foundation force, stroke and throw number at the working point (a short run:
    what is checked are the figures' definitions, which hold settled or not)."""
    values = _values(feed_mass_kg=1.0, excitation_n=40)
    r = run_steady(values, 160.0, settle_max_s=3.0, measure_s=1.0, record_every_s=1e-3)
    assert set(ENGINEERING_FIELDS) <= set(r) and r["synchronised"]
    w_ss, speed, diff = r["omega_ss_rad_s"], r["speed_rad_s"], r["speed_difference_rad_s"]
    # each vibrator's mean speed over the window: speed +- half the speed difference
    for n, w_n in ((1, speed + 0.5 * diff), (2, speed - 0.5 * diff)):
        torque, power = r[f"motor_{n}_torque_n_m"], r[f"motor_{n}_power_w"]
        assert torque > 0.0 and power > 0.0  # the motors drive
        # mean of torque x speed over mean speed: the speed's ripple is small (measured 6e-6)
        assert torque == pytest.approx(power / w_n, rel=1e-4)
        # the slip's mean is linear in the speed: exact up to rounding
        assert r[f"motor_{n}_slip"] == pytest.approx((w_ss - w_n) / w_ss, abs=1e-9)
    slip = 0.5 * (r["motor_1_slip"] + r["motor_2_slip"])
    assert slip == pytest.approx((w_ss - speed) / w_ss, abs=1e-9)
    g = values["gravity_m_s2"]
    assert r["throw_number"] == pytest.approx(r["trough_z_amplitude_m"] * speed**2 / g, rel=1e-6)
    assert r["throw_number"] > 1.0  # the feed is thrown (measured 1.38)
    for axis in ("x", "z"):
        assert 0.0 < r[f"foundation_force_{axis}_rms_n"] <= r[f"foundation_force_{axis}_peak_n"]
    # the foundation carries the feed's weight (measured -9.85 N for -9.81 N)
    assert r["foundation_force_z_mean_n"] == pytest.approx(-1.0 * g, rel=0.02)
    assert values["eliminator_stroke_m"] == 0.012
    assert r["tau_stop_margin_m"] == pytest.approx(0.012 - r["tau_peak_m"], abs=1e-12)
    assert r["tau_peak_m"] >= 0.99 * r["tau_amplitude_m"] and r["tau_stop_margin_m"] > 0.0
