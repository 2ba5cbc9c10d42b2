"""Transport velocity from the tracked feed markers, filmed at 100 Hz."""

import math

import numpy as np
import pytest

from conveyor_twin.analysis.camera import sample_record
from conveyor_twin.analysis.pipeline import AnalysisConfig
from conveyor_twin.analysis.transport import particle_velocities, transport_velocity
from conveyor_twin.errors import ConfigError

DEFAULTS = AnalysisConfig()
VIBRATION_HZ = 26.0
COLUMNS = np.repeat(
    [-0.7, -0.35, 0.0, 0.35, 0.7], 4
)  # x of the 20 particles' columns (d = 0.35 m)


def hopping_feed(velocities, duration_s, rate_hz=200.0, seed=0):
    """Particle x: forward hops once a vibration period (a smooth step while in flight, still while
    stuck), each particle at its own phase, plus the trough's 26 Hz horizontal motion under
    them."""
    rng = np.random.default_rng(seed)
    phases = rng.uniform(0.0, 1.0, len(velocities))
    period = 1.0 / VIBRATION_HZ
    t = np.arange(0.0, duration_s, 1.0 / rate_hz)
    u = t[:, None] / period + phases[None, :]
    frac = np.clip((u % 1.0) / 0.4, 0.0, 1.0)  # flight over 40 % of the period
    step = np.floor(u) + frac * frac * (3.0 - 2.0 * frac)
    x = COLUMNS[None, :] + velocities[None, :] * period * (step - phases[None, :])
    x += 1.3e-3 * np.sin(2 * np.pi * VIBRATION_HZ * t)[:, None]
    return t, x


@pytest.mark.parametrize("mean_velocity", [0.1, 0.25, 0.35, 0.4])
def test_transport_velocity_of_hopping_feed_meets_the_target(mean_velocity):
    """Target: within 5 % at the default camera (100 Hz, default noise) and window."""
    velocities = mean_velocity * np.linspace(0.8, 1.2, 20)  # lower layers slower, say
    n = int(round(DEFAULTS.window_s * DEFAULTS.camera_rate_hz))
    worst = 0.0
    for seed in range(5):
        t, x = hopping_feed(velocities, DEFAULTS.window_s + 0.1, seed=seed)
        ft, fx = sample_record(
            t, x, DEFAULTS.camera_rate_hz, noise_std_m=DEFAULTS.noise_std_m, seed=seed
        )
        est = transport_velocity(ft[:n], fx[:n])
        worst = max(worst, abs(est.velocity_m_s / velocities.mean() - 1.0))
        assert est.particles == 20
        assert est.spread_m_s == pytest.approx(velocities.std(), rel=0.2)
    assert worst < 0.05


def test_differencing_frames_would_alias_the_hopping_into_the_velocity():
    """Why a least-squares line: the velocity between two frames is dominated by the hops."""
    velocities = np.full(20, 0.35)
    t, x = hopping_feed(velocities, 2.1)
    ft, fx = sample_record(t, x, 100.0)
    frame_to_frame = np.diff(fx[:200], axis=0).mean(axis=1) / 0.01
    assert frame_to_frame.std() > 0.1 * 0.35
    assert transport_velocity(ft[:200], fx[:200]).velocity_m_s == pytest.approx(0.35, rel=0.02)


def test_slope_is_exact_for_uniform_motion_of_each_particle():
    t = np.linspace(0.0, 2.0, 201)
    v = np.array([0.1, 0.2, 0.4])
    x = 1.0 + t[:, None] * v[None, :]
    np.testing.assert_allclose(particle_velocities(t, x), v, rtol=1e-12)
    est = transport_velocity(t, x, time_s=2.0)
    assert est.velocity_m_s == pytest.approx(v.mean(), rel=1e-12) and est.time_s == 2.0
    assert particle_velocities(t, 0.3 * t)[0] == pytest.approx(
        0.3
    )  # a single marker as a plain array


@pytest.mark.parametrize(
    "t, x",
    [
        (np.array([0.0]), np.array([[0.0]])),
        (np.zeros(5), np.zeros((5, 2))),
        (np.arange(5.0), np.zeros((4, 2))),
        (np.arange(5.0), np.array([[0.0], [1.0], [math.nan], [3.0], [4.0]])),
    ],
)
def test_bad_marker_tracks_are_config_errors(t, x):
    with pytest.raises(ConfigError):
        transport_velocity(t, x)
