"""Transport velocity from tracked feed markers (the camera's view of the feed).

The feed hops: each particle's horizontal position is a forward drift plus a motion at the
vibration frequency and its harmonics. At 100 Hz those harmonics alias to arbitrary low
frequencies, so differencing successive frames would turn the hopping into velocity noise. A
least-squares line through each particle's whole window only sees the drift: a periodic motion of
amplitude ``a`` at (alias) frequency ``f`` biases the slope by at most ~ ``a / (pi f T^2)`` times a
few over a window of ``T`` seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from conveyor_twin.errors import ConfigError


@dataclass(frozen=True)
class TransportEstimate:
    #: mean horizontal velocity of the tracked particles, m/s
    velocity_m_s: float
    #: standard deviation of the particles' individual velocities, m/s
    spread_m_s: float
    particles: int
    #: time of the window's last frame (s), when the estimate came from a stamped window
    time_s: float = math.nan


def particle_velocities(times, positions) -> np.ndarray:
    """Least-squares slope (m/s) of each column of ``positions`` ``(n, particles)`` over ``times``
    ``(n,)``."""
    t = np.asarray(times, dtype=float)
    x = np.asarray(positions, dtype=float)
    if x.ndim == 1:
        x = x[:, None]
    if t.ndim != 1 or x.ndim != 2 or x.shape[0] != t.shape[0]:
        raise ConfigError(
            f"positions {np.shape(positions)} must be (n, particles) for {np.shape(times)} stamps"
        )
    if t.shape[0] < 2 or not np.isfinite(t).all() or not np.isfinite(x).all():
        raise ConfigError("transport velocity needs at least two finite frames")
    tc = t - t.mean()
    span = float(tc @ tc)
    if span <= 0.0:
        raise ConfigError("transport velocity needs frames at more than one instant")
    return (tc @ (x - x.mean(axis=0))) / span


def transport_velocity(times, positions, time_s: float = math.nan) -> TransportEstimate:
    """Mean forward velocity of the feed markers over one window (SPEC §3: mean of all
    particles)."""
    v = particle_velocities(times, positions)
    return TransportEstimate(float(v.mean()), float(v.std()), int(v.size), time_s)
