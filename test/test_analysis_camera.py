"""The camera model: frames on the tick grid, shutter semantics, noise, gaps, Nyquist check."""

import math

import numpy as np
import pytest

from conveyor_twin.analysis.camera import Camera, nyquist_check, sample_record
from conveyor_twin.errors import ConfigError


def ramp_stream(rate_hz=1000.0, duration_s=1.0, offset_s=0.0003):
    """A stream whose value is its own stamp: a frame's value tells which sample the camera
    took."""
    t = offset_s + np.arange(0.0, duration_s, 1.0 / rate_hz)
    return t, t.copy()


def test_frames_sit_on_the_absolute_tick_grid_and_show_the_nearest_sample():
    t, v = ramp_stream()
    ft, fv = sample_record(t, v, 100.0)
    assert ft[0] == pytest.approx(0.01, abs=1e-12)  # the first tick at or after the first sample
    np.testing.assert_allclose(np.diff(ft), 0.01, atol=1e-12)
    np.testing.assert_allclose(ft * 100.0, np.round(ft * 100.0), atol=1e-9)
    # of the samples 0.7 ms before and 0.3 ms after each tick, the one after is nearer
    np.testing.assert_allclose(fv[:, 0], ft + 0.0003, atol=1e-12)


def test_last_mode_takes_the_sample_at_or_before_the_shutter():
    t, v = ramp_stream(offset_s=0.0008)  # samples 0.2 ms before and 0.8 ms after each tick
    ft, fv = sample_record(t, v, 100.0, sampling="last")
    np.testing.assert_allclose(fv[:, 0], ft - 0.0002, atol=1e-12)
    ft, fv = sample_record(t, v, 100.0, sampling="nearest")
    np.testing.assert_allclose(fv[:, 0], ft - 0.0002, atol=1e-12)
    t, v = ramp_stream(offset_s=0.0002)  # 0.8 ms before, 0.2 ms after
    _, last = sample_record(t, v, 100.0, sampling="last")
    ft, nearest = sample_record(t, v, 100.0, sampling="nearest")
    np.testing.assert_allclose(last[:, 0], ft[: len(last)] - 0.0008, atol=1e-12)
    np.testing.assert_allclose(nearest[:, 0], ft + 0.0002, atol=1e-12)


def test_a_sample_exactly_on_the_tick_is_taken_despite_float_stamps():
    t = (
        np.arange(0, 2000) * 1e-3
    )  # float stamps of exact ms multiples (not exact binary fractions)
    for mode in ("nearest", "last"):
        ft, fv = sample_record(t, t, 100.0, sampling=mode)
        np.testing.assert_allclose(fv[:, 0], ft, atol=1e-12)


def test_streaming_one_sample_at_a_time_equals_the_batch_with_the_same_noise():
    t = np.arange(0.0, 1.0, 1e-3)
    v = np.column_stack([np.sin(2 * np.pi * 26 * t), np.cos(2 * np.pi * 26 * t)])
    bt, bv = sample_record(t, v, 100.0, noise_std_m=1e-4, seed=7)
    cam = Camera(100.0, noise_std_m=1e-4, seed=7)
    frames = [f for ti, vi in zip(t, v) for f in cam.feed(float(ti), vi)]
    assert not any(f.restarted for f in frames)
    np.testing.assert_array_equal(np.concatenate([f.times for f in frames]), bt)
    np.testing.assert_array_equal(np.concatenate([f.values for f in frames]), bv)


def test_noise_is_gaussian_with_the_set_std_and_seedable():
    t = np.arange(0.0, 200.0, 1e-3)
    zero = np.zeros((len(t), 2))
    _, a = sample_record(t, zero, 100.0, noise_std_m=5e-5, seed=1)
    _, b = sample_record(t, zero, 100.0, noise_std_m=5e-5, seed=1)
    _, c = sample_record(t, zero, 100.0, noise_std_m=5e-5, seed=2)
    assert a.shape == (20000, 2)
    assert a.std() == pytest.approx(5e-5, rel=0.02)  # 40000 draws: std of the std ~0.4 %
    assert abs(a.mean()) < 5e-5 * 0.02
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_a_gap_or_a_reset_restarts_the_record_without_inventing_frames():
    cam = Camera(100.0, max_gap_s=0.025)
    t1 = np.arange(0.0, 1.0, 1e-3)
    first = cam.feed(t1, t1)
    assert len(first) == 1 and not first[0].restarted
    t2 = np.arange(1.1, 1.5, 1e-3)  # 0.1 s of silence
    after_gap = cam.feed(t2, t2)
    assert after_gap[0].restarted and after_gap[0].times[0] == pytest.approx(1.1, abs=1e-9)
    t3 = np.arange(0.0, 0.2, 1e-3)  # the simulation was reset
    after_reset = cam.feed(t3, t3)
    assert after_reset[0].restarted and after_reset[0].times[0] == pytest.approx(0.0, abs=1e-12)
    assert cam.restarts == 2


def test_non_finite_samples_are_dropped_and_counted():
    cam = Camera(100.0)
    t = np.arange(0.0, 0.1, 1e-3)
    v = t.copy()
    v[[5, 17]] = np.nan
    frames = cam.feed(t, v)
    assert cam.rejected == 2
    assert np.isfinite(np.concatenate([f.values for f in frames])).all()


def test_nyquist_check_flags_a_vibration_above_half_the_frame_rate():
    assert nyquist_check(26.0, 100.0).ok
    high = nyquist_check(60.0, 100.0)
    assert not high.ok and high.nyquist_hz == 50.0
    assert high.alias_hz == pytest.approx(40.0, abs=1e-12)
    assert "above" in high.message() and "40.000" in high.message()
    assert not nyquist_check(50.0, 100.0).ok  # at Nyquist the line is ambiguous
    assert nyquist_check(126.0, 100.0).alias_hz == pytest.approx(26.0, abs=1e-12)


def test_a_sampled_tone_above_nyquist_shows_at_its_alias():
    t = np.arange(0.0, 4.0, 1e-3)
    ft, fv = sample_record(t, np.sin(2 * np.pi * 60.0 * t), 100.0)
    spectrum = np.abs(np.fft.rfft(fv[:, 0] * np.hanning(len(fv))))
    peak_hz = np.fft.rfftfreq(len(fv), 0.01)[np.argmax(spectrum)]
    assert peak_hz == pytest.approx(40.0, abs=0.25)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(rate_hz=0.0),
        dict(rate_hz=math.inf),
        dict(sampling="average"),
        dict(noise_std_m=-1.0),
        dict(max_gap_s=0.0),
    ],
)
def test_bad_camera_settings_are_config_errors(kwargs):
    with pytest.raises(ConfigError):
        Camera(**{"rate_hz": 100.0, **kwargs})
