"""FFT analysis of camera windows: accuracy targets, tapers, the motion ellipse, plain-array
use."""

import math

import numpy as np
import pytest

from conveyor_twin.analysis.camera import sample_record
from conveyor_twin.analysis.pipeline import AnalysisConfig
from conveyor_twin.analysis.spectrum import (
    TAPERS,
    amplitude_spectrum,
    analyse_vibration,
    complex_amplitude,
    dominant_frequency,
    sliding_analysis,
    vibration_ellipse,
)
from conveyor_twin.errors import ConfigError

DEFAULTS = AnalysisConfig()
RAW_RATE_HZ = 1000.0  # what sim_node publishes


def filmed_vibration(
    frequency_hz,
    amplitude_m,
    direction_deg,
    seed,
    duration_s=None,
    phase=0.3,
    noise_std_m=DEFAULTS.noise_std_m,
):
    """A rectilinear harmonic trough motion, streamed at 1 kHz and filmed with the default
    camera."""
    duration_s = DEFAULTS.window_s if duration_s is None else duration_s
    t = np.arange(0.0, duration_s + 0.05, 1.0 / RAW_RATE_HZ)
    s = amplitude_m * np.sin(2 * np.pi * frequency_hz * t + phase)
    b = math.radians(direction_deg)
    ft, fv = sample_record(
        t,
        np.column_stack([s * math.cos(b), s * math.sin(b)]),
        DEFAULTS.camera_rate_hz,
        noise_std_m=noise_std_m,
        seed=seed,
    )
    n = int(round(duration_s * DEFAULTS.camera_rate_hz))
    return ft[:n], fv[:n, 0], fv[:n, 1]


@pytest.mark.parametrize("frequency_hz", [25.5, 26.0, 26.37, 26.6])
@pytest.mark.parametrize("amplitude_m", [0.5e-3, 1.5e-3, 3.0e-3])
def test_one_default_window_meets_the_accuracy_targets(frequency_hz, amplitude_m):
    """Targets: frequency within 0.5 %, amplitude within 5 %, at the default noise and window."""
    worst_f = worst_a = worst_dir = worst_ratio = 0.0
    for seed in range(10):
        _, x, z = filmed_vibration(frequency_hz, amplitude_m, 30.0, seed, phase=0.7 * seed)
        e = analyse_vibration(
            x, z, DEFAULTS.camera_rate_hz, DEFAULTS.taper, DEFAULTS.min_frequency_hz
        )
        worst_f = max(worst_f, abs(e.frequency_hz / frequency_hz - 1.0))
        worst_a = max(worst_a, abs(e.amplitude_m / amplitude_m - 1.0))
        worst_dir = max(worst_dir, abs(e.direction_deg - 30.0))
        worst_ratio = max(worst_ratio, e.ellipse.ratio)
    assert worst_f < 0.005
    assert worst_a < 0.05
    assert worst_dir < 3.0  # (not a stated target; ~2 deg at 0.5 mm is the noise)
    assert worst_ratio < 0.05  # rectilinear


@pytest.mark.parametrize("taper_name", TAPERS)
def test_every_taper_gives_the_amplitude_between_bins(taper_name):
    # 26.25 Hz is half a bin off the 0.5 Hz grid of a 2 s window: the worst case for scalloping.
    for f in (26.0, 26.25):
        _, x, z = filmed_vibration(f, 1.5e-3, 30.0, seed=4)
        e = analyse_vibration(x, z, 100.0, taper_name, 1.0)
        assert e.frequency_hz == pytest.approx(f, rel=0.005)
        assert e.amplitude_m == pytest.approx(1.5e-3, rel=0.05)


def test_the_spectrum_is_single_sided_and_gain_corrected():
    fs, n = 100.0, 200
    t = np.arange(n) / fs
    on_bin = 2e-3 * np.cos(2 * np.pi * 26.0 * t)
    half_bin = 2e-3 * np.cos(2 * np.pi * 26.25 * t)
    for name in TAPERS:
        f, c = amplitude_spectrum(on_bin, fs, name)
        assert f[np.argmax(np.abs(c))] == pytest.approx(26.0)
        assert np.abs(c).max() == pytest.approx(
            2e-3, rel=1e-3
        )  # (the linear detrend touches it a little)
    # between bins the flat-top's spectrum keeps the amplitude, the Hann's loses ~15 % (scalloping)
    # - which is why the scalar amplitude is read off the refined frequency, not off the bins
    assert np.abs(amplitude_spectrum(half_bin, fs, "flattop")[1]).max() == pytest.approx(
        2e-3, rel=0.01
    )
    assert np.abs(amplitude_spectrum(half_bin, fs, "hann")[1]).max() == pytest.approx(
        2e-3 * 0.85, rel=0.02
    )


def test_dominant_frequency_and_complex_amplitude_of_a_plain_array():
    fs = 1000.0  # any rate, e.g. the simulation's own samples
    t = np.arange(4000) / fs
    slow = 5e-3 * np.sin(2 * np.pi * 0.3 * t)  # stronger, but below min_frequency_hz
    x = 1e-3 * np.cos(2 * np.pi * 26.3 * t + 0.8) + slow
    f = dominant_frequency(x, fs, min_frequency_hz=1.0)
    assert f == pytest.approx(26.3, rel=1e-4)
    a = complex_amplitude(x, fs, f)
    assert abs(a) == pytest.approx(1e-3, rel=0.01)
    assert np.angle(a) == pytest.approx(0.8, abs=0.02)
    both = complex_amplitude(np.column_stack([x, -x]), fs, f)
    assert both.shape == (2,) and both[1] == pytest.approx(-both[0])


def test_ellipse_of_known_complex_amplitudes():
    # rectilinear at 30 deg
    e = vibration_ellipse(1.5e-3 * math.cos(math.radians(30)), 1.5e-3 * math.sin(math.radians(30)))
    assert e.major_m == pytest.approx(1.5e-3, rel=1e-12) and e.minor_m == pytest.approx(
        0.0, abs=1e-18
    )
    assert e.direction_deg == pytest.approx(30.0, abs=1e-9) and e.ratio == pytest.approx(
        0.0, abs=1e-12
    )
    # the same line travelled the other way round (-150 deg) is the same direction
    e = vibration_ellipse(
        -1.5e-3 * math.cos(math.radians(30)), -1.5e-3 * math.sin(math.radians(30))
    )
    assert e.direction_deg == pytest.approx(30.0, abs=1e-9)
    # circle
    e = vibration_ellipse(1e-3, -1e-3j)
    assert e.major_m == pytest.approx(1e-3) and e.ratio == pytest.approx(1.0)
    # ellipse 2 mm x 0.5 mm, major axis at 20 deg: r(t) = a u cos(wt) + b v sin(wt)
    th = math.radians(20.0)
    u, v = np.array([math.cos(th), math.sin(th)]), np.array([-math.sin(th), math.cos(th)])
    vec = 2e-3 * u - 1j * 0.5e-3 * v  # Re(vec e^{iwt}) = 2e-3 u cos + 0.5e-3 v sin
    e = vibration_ellipse(vec[0], vec[1])
    assert e.major_m == pytest.approx(2e-3, rel=1e-12)
    assert e.minor_m == pytest.approx(0.5e-3, rel=1e-12)
    assert e.direction_deg == pytest.approx(20.0, abs=1e-9)
    # elementwise on arrays
    arr = vibration_ellipse(np.array([vec[0], 1e-3]), np.array([vec[1], -1e-3j]))
    np.testing.assert_allclose(arr.major_m, [2e-3, 1e-3], rtol=1e-12)
    np.testing.assert_allclose(arr.minor_m, [0.5e-3, 1e-3], rtol=1e-12)


def test_an_elliptical_motion_is_measured_as_one():
    fs, n = 100.0, 200
    t = np.arange(n) / fs
    w = 2 * np.pi * 26.0
    th = math.radians(20.0)
    # major 2 mm along 20 deg, minor 0.5 mm across
    x = 2e-3 * math.cos(th) * np.cos(w * t) - 0.5e-3 * math.sin(th) * np.sin(w * t)
    z = 2e-3 * math.sin(th) * np.cos(w * t) + 0.5e-3 * math.cos(th) * np.sin(w * t)
    e = analyse_vibration(x, z, fs)
    assert e.amplitude_m == pytest.approx(2e-3, rel=1e-3)
    assert e.ellipse.ratio == pytest.approx(0.25, rel=1e-3)
    assert e.direction_deg == pytest.approx(20.0, abs=0.05)


def test_sliding_analysis_cuts_the_record_into_overlapping_windows():
    t, x, z = filmed_vibration(26.0, 1.5e-3, 30.0, seed=0, duration_s=10.0)
    out = sliding_analysis(t, x, z, 100.0, window_s=2.0, overlap=0.5)
    assert len(out) == 9  # 1000 frames, windows of 200 every 100
    np.testing.assert_allclose([e.time_s for e in out], t[199::100][:9])
    assert all(abs(e.frequency_hz / 26.0 - 1) < 0.005 for e in out)


def test_snr_separates_a_line_from_noise():
    _, x, z = filmed_vibration(26.0, 1.5e-3, 30.0, seed=1)
    line = analyse_vibration(x, z, 100.0)
    _, nx, nz = filmed_vibration(26.0, 0.0, 30.0, seed=1)
    noise = analyse_vibration(nx, nz, 100.0)
    assert line.snr > 50.0
    assert noise.snr < 5.0
    still = analyse_vibration(np.zeros(200), np.zeros(200), 100.0)
    assert still.amplitude_m == 0.0 and still.snr == 0.0


@pytest.mark.parametrize(
    "signal, message",
    [
        (np.zeros(10), "at least"),
        (np.r_[np.zeros(99), np.nan], "non-finite"),
        (np.zeros((5, 5, 5)), "shape"),
    ],
)
def test_bad_signals_are_config_errors(signal, message):
    with pytest.raises(ConfigError, match=message):
        dominant_frequency(signal, 100.0)


def test_unknown_taper_and_bad_rate_are_config_errors():
    with pytest.raises(ConfigError, match="taper"):
        amplitude_spectrum(np.zeros(100), 100.0, "blackman")
    with pytest.raises(ConfigError, match="rate"):
        amplitude_spectrum(np.zeros(100), 0.0)
    with pytest.raises(ConfigError, match="Nyquist"):
        dominant_frequency(np.zeros(100), 100.0, min_frequency_hz=60.0)
