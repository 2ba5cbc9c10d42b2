"""The ROS-free measurement pipeline fed like analysis_node feeds it (1 kHz trough, 200 Hz feed,
drive)."""

import dataclasses
import math

import numpy as np
import pytest

from conveyor_twin.analysis.pipeline import AnalysisConfig, AnalysisPipeline
from conveyor_twin.errors import ConfigError

BETA = math.radians(30.0)
POLE_PAIRS = 2


def trough(t, frequency_hz, amplitude_m=1.5e-3):
    s = amplitude_m * np.sin(2 * np.pi * frequency_hz * t)
    return s * math.cos(BETA), s * math.sin(BETA)


def run_steady(p, start_s, duration_s, frequency_hz, batch=20):
    t = start_s + np.arange(0.0, duration_s, 1e-3)
    x, z = trough(t, frequency_hz)
    out = []
    for i in range(0, len(t), batch):
        out += p.add_trough(t[i : i + batch], x[i : i + batch], z[i : i + batch])
    return out


def test_steady_vibration_and_feed_give_one_estimate_per_hop():
    p = AnalysisPipeline(AnalysisConfig())
    assert p.status()["window_state"] == "filling"
    out = run_steady(p, 0.0, 6.0, 26.0)
    assert len(out) == 5  # 2 s windows every 1 s over 6 s
    np.testing.assert_allclose([e.time_s for e in out], [1.99, 2.99, 3.99, 4.99, 5.99], atol=1e-9)
    for e in out:
        assert e.frequency_hz == pytest.approx(26.0, rel=0.005)
        assert e.amplitude_m == pytest.approx(1.5e-3, rel=0.05)
        assert e.direction_deg == pytest.approx(30.0, abs=2.0)
    assert p.nyquist().ok and p.reference_frequency_hz == pytest.approx(26.0, rel=1e-4)
    velocities = np.linspace(0.3, 0.4, 20)
    transport = []
    for ti in np.arange(0.0, 4.0, 0.005):  # feed/particles at 200 Hz, one message at a time
        transport += p.add_particles(ti, velocities * ti + 1e-3 * np.sin(2 * np.pi * 26.0 * ti))
    assert len(transport) == 3
    assert all(e.velocity_m_s == pytest.approx(0.35, rel=0.05) for e in transport)
    status = p.status()
    assert status["window_state"] == "ready" and status["feed_window_state"] == "ready"
    assert status["nyquist_ok"] == "true"


def test_a_vibration_above_the_camera_nyquist_limit_is_flagged():
    p = AnalysisPipeline(AnalysisConfig())
    out = run_steady(p, 0.0, 3.0, 60.0)
    check = p.nyquist()
    assert not check.ok and check.frequency_hz == pytest.approx(60.0, rel=1e-4)
    assert out[-1].frequency_hz == pytest.approx(
        40.0, rel=0.005
    )  # what the camera itself sees: the alias
    assert p.status()["nyquist_ok"] == "false"


def test_without_a_reference_the_nyquist_check_is_unknown():
    p = AnalysisPipeline(AnalysisConfig(nyquist_reference_rate_hz=0.0))
    run_steady(p, 0.0, 3.0, 60.0)
    assert p.nyquist() is None and p.status()["nyquist_ok"] == "unknown"


def drive_ramp(
    p, t_start, f_start_hz, f_end_hz, rate_hz_s, hold_s=0.0, amplitude=lambda f: 1.5e-3
):
    """Drive output ramps f_start -> f_end (electrical Hz, 20 Hz updates), vibrators follow at
    f/pole_pairs; the trough is streamed at 1 kHz in chunks of 50 ms."""
    dt = 1e-3
    duration = (f_start_hz - f_end_hz) / rate_hz_s + hold_s
    t = t_start + np.arange(0.0, duration, dt)
    f_el = np.maximum(f_start_hz - rate_hz_s * (t - t_start), f_end_hz)
    f_mech = f_el / POLE_PAIRS
    s = amplitude(f_mech) * np.sin(2 * np.pi * np.cumsum(f_mech) * dt)
    events = []
    for i in range(0, len(t), 50):
        e = p.add_drive_frequency(t[i], f_el[i])
        if e:
            events.append(e)
        p.add_trough(t[i : i + 50], s[i : i + 50] * math.cos(BETA), s[i : i + 50] * math.sin(BETA))
    return events, t[-1]


def test_a_ramp_down_to_standstill_is_collected_into_the_characteristic():
    p = AnalysisPipeline(AnalysisConfig(characteristic_bin_hz=0.5))
    run_steady(p, 0.0, 3.0, 26.0)
    p.add_drive_frequency(2.999, 52.0)
    assert p.characteristic.points == 0  # steady running adds nothing
    # 0.4 Hz/s electrical = 0.2 Hz/s of vibration: 0.4 Hz per 2 s window (resolution 0.5 Hz)
    events, _ = drive_ramp(
        p, 3.0, 52.0, 0.0, 0.4, hold_s=1.0, amplitude=lambda f: 1.5e-3 * (0.5 + f / 52.0)
    )
    assert events == ["started", "finished"] and p.ramp.state == "finished"
    curve = p.curve()
    f = curve.speed_rad_s / (2 * np.pi)
    assert f.max() == pytest.approx(26.0, abs=0.5) and f.min() < 3.0
    inside = (f > 2.0) & (f < 25.5)
    errors = curve.amplitude_m[inside] / (1.5e-3 * (0.5 + f[inside] / 52.0)) - 1.0
    assert inside.sum() >= 40 and np.abs(errors).max() < 0.05
    # a new ramp-down starts a new characteristic
    p.add_drive_frequency(1000.0, 30.0)
    p.add_drive_frequency(1000.01, 29.9)
    assert p.ramp.state == "ramping_down" and p.characteristic.points == 0


def test_a_ramp_too_fast_for_the_window_is_reported():
    p = AnalysisPipeline(AnalysisConfig())
    run_steady(p, 0.0, 3.0, 26.0)
    p.add_drive_frequency(2.999, 52.0)
    drive_ramp(p, 3.0, 52.0, 30.0, 4.0)  # 2 Hz/s of vibration: 4 Hz per 2 s window
    assert p.ramp_sweep_hz() == pytest.approx(4.0, rel=0.1)
    assert p.ramp_sweep_hz() > p.frequency_resolution_hz == 0.5


def test_a_time_jump_back_restarts_the_windows_and_reconfiguring_keeps_the_characteristic():
    p = AnalysisPipeline(AnalysisConfig(characteristic_bin_hz=0.5))
    run_steady(p, 0.0, 3.0, 26.0)
    p.add_drive_frequency(2.999, 52.0)
    drive_ramp(p, 3.0, 52.0, 40.0, 1.0)
    points = p.characteristic.points
    assert points > 5
    run_steady(p, 0.0, 1.0, 26.0)  # simulation reset
    assert p.status()["window_state"] == "filling" and p.status()["record_restarts"] == "1"
    p.configure(dataclasses.replace(p.config, characteristic_bin_hz=1.0, window_s=1.0))
    assert p.characteristic.points == points and p.characteristic.bin_hz == 1.0
    assert p.status()["window_state"] == "filling"
    assert len(run_steady(p, 10.0, 1.5, 26.0)) == 2  # 1 s windows every 0.5 s


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(nyquist_reference_rate_hz=50.0), "must exceed camera_rate_hz"),
        (dict(window_s=0.1), "at least 16"),
        (dict(min_frequency_hz=60.0), "Nyquist"),
        (dict(window_s=2), "must be a double"),
        (dict(taper="blackman"), "taper"),
        (dict(window_overlap=0.99), "window_overlap"),
    ],
)
def test_bad_combinations_are_config_errors(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        AnalysisConfig(**kwargs)


def test_bad_samples_are_dropped_and_the_last_estimate_kept():
    p = AnalysisPipeline(AnalysisConfig())
    run_steady(p, 0.0, 2.5, 26.0)
    good = p.last_vibration
    assert p.add_trough([2.5, 2.501], [math.nan, math.inf], [0.0, 0.0]) == []
    assert p.last_vibration is good and p.status()["rejected_samples"] == "2"
