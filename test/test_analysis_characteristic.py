"""The Fig. 8 method: ramp-down detection, binning, and a whole synthetic ramp-down record."""

import math

import numpy as np
import pytest

from conveyor_twin.analysis.camera import sample_record
from conveyor_twin.analysis.characteristic import (
    FINISHED,
    IDLE,
    Characteristic,
    RampDownDetector,
    characteristic_of,
)
from conveyor_twin.analysis.pipeline import AnalysisConfig
from conveyor_twin.analysis.spectrum import Ellipse, VibrationEstimate, sliding_analysis
from conveyor_twin.errors import ConfigError

DEFAULTS = AnalysisConfig()


def estimate(frequency_hz, amplitude_m, snr=100.0):
    return VibrationEstimate(
        frequency_hz, Ellipse(amplitude_m, 0.0, 0.5), 0j, 0j, np.empty(0), np.empty(0), snr
    )


def feed(detector, samples):
    return [detector.update(t, f) for t, f in samples]


def test_a_ramp_down_starts_at_the_first_fall_and_finishes_at_standstill():
    d = RampDownDetector(hold_s=2.0, standstill_hz=0.1)
    assert feed(d, [(0.0, 50.0), (0.1, 50.0), (0.2, 50.0)]) == [None] * 3 and d.state == IDLE
    events = feed(d, [(0.3 + 0.01 * k, 50.0 - 0.5 * k) for k in range(1, 101)])
    assert events[0] == "started" and events[-1] == "finished" and events[1:-1] == [None] * 98
    assert d.state == FINISHED
    assert (
        feed(d, [(2.0, 0.05), (2.5, 0.0), (3.0, 0.0)]) == [None] * 3
    )  # the last steps to zero start nothing
    assert feed(d, [(4.0, 20.0), (5.0, 19.0)]) == [
        None,
        "started",
    ]  # run up again, then a new ramp


def test_a_ramp_down_finishes_when_the_output_rises_or_holds():
    d = RampDownDetector(hold_s=2.0, standstill_hz=0.1)
    assert feed(d, [(0.0, 50.0), (0.1, 49.0), (0.2, 49.5)]) == [None, "started", "finished"]
    d = RampDownDetector(hold_s=2.0, standstill_hz=0.1)
    events = feed(d, [(0.0, 50.0), (0.1, 49.0)] + [(0.1 + 0.1 * k, 40.0) for k in range(1, 30)])
    assert events[1] == "started" and d.state == FINISHED
    assert events.index("finished") == 2 + 20  # 2.0 s after the last fall at t = 0.2 s
    assert d.update(10.0, math.nan) is None  # bad samples are ignored


def test_points_are_binned_by_frequency_into_rad_s():
    c = Characteristic(bin_hz=0.5)
    for f, a in [(26.1, 1.0e-3), (26.3, 1.2e-3), (25.2, 2.0e-3), (26.45, 1.1e-3), (10.0, 0.1e-3)]:
        assert c.add(estimate(f, a))
    curve = c.curve()
    assert list(curve.counts) == [1, 1, 3]
    np.testing.assert_allclose(
        curve.speed_rad_s, 2 * np.pi * np.array([10.0, 25.2, (26.1 + 26.3 + 26.45) / 3])
    )
    np.testing.assert_allclose(curve.amplitude_m, [0.1e-3, 2.0e-3, 1.1e-3])
    c.bin_hz = 0.1  # the raw points are kept, so a new bin re-bins them
    assert len(c.curve()) == 5
    with pytest.raises(ConfigError):
        c.bin_hz = 0.0


def test_windows_lost_in_noise_add_no_point():
    c = Characteristic(bin_hz=0.1, min_snr=10.0)
    assert not c.add(estimate(17.6, 1e-6, snr=3.0))
    assert c.add(estimate(26.0, 1e-3, snr=200.0))
    assert c.points == 1 and c.rejected == 1
    c.clear()
    assert c.points == 0 and len(c.curve()) == 0


def amplitude_curve(f_hz):
    """A made-up characteristic with a resonance-like hump (what the test checks against)."""
    return 1.5e-3 * (0.3 + 0.7 * np.exp(-(((f_hz - 20.0) / 5.0) ** 2)))


def test_a_slow_ramp_down_record_traces_the_characteristic():
    """The lab's method on a synthetic 0.1 Hz/s ramp 26.6 Hz -> 0, filmed at the defaults: 5 %
    target."""
    rate_hz_s, f0 = 0.1, 26.6
    dt = 1e-3
    t = np.arange(0.0, f0 / rate_hz_s + 5.0, dt)
    f = np.maximum(f0 - rate_hz_s * t, 0.0)
    s = amplitude_curve(f) * np.sin(2 * np.pi * np.cumsum(f) * dt)
    b = math.radians(30.0)
    ft, fv = sample_record(
        t,
        np.column_stack([s * math.cos(b), s * math.sin(b)]),
        DEFAULTS.camera_rate_hz,
        noise_std_m=DEFAULTS.noise_std_m,
        seed=3,
    )
    estimates = sliding_analysis(
        ft,
        fv[:, 0],
        fv[:, 1],
        DEFAULTS.camera_rate_hz,
        DEFAULTS.window_s,
        DEFAULTS.window_overlap,
        DEFAULTS.taper,
        DEFAULTS.min_frequency_hz,
    )
    curve = characteristic_of(estimates, bin_hz=0.5, min_snr=DEFAULTS.characteristic_min_snr)
    f_bins = curve.speed_rad_s / (2 * np.pi)
    inside = (f_bins > 1.5) & (f_bins < f0 - 0.5)  # away from standstill and the ramp's start
    assert inside.sum() >= 45
    errors = curve.amplitude_m[inside] / amplitude_curve(f_bins[inside]) - 1.0
    assert np.abs(errors).max() < 0.05
    assert np.all(np.diff(curve.speed_rad_s) > 0)
