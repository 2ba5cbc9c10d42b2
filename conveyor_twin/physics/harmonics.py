"""The fundamental harmonic of sampled signals: over whole periods, its complex amplitude, and the
ellipse that two of them (horizontal, vertical) trace. What the steady-state windows and the tests
against the camera measure with."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from conveyor_twin.errors import ConfigError


@dataclass
class Vibration:
    """Fundamental harmonic of the trough's planar motion (x horizontal, z vertical)."""

    amplitude_m: float  # major semi-axis of the motion ellipse
    direction_deg: float  # angle of the major axis from the horizontal, in (-90, 90]
    minor_to_major: float  # 0 = rectilinear
    x_amplitude_m: float
    z_amplitude_m: float


def whole_periods(t: np.ndarray, omega: float) -> slice:
    """The longest tail of ``t`` that spans a whole number of periods of ``omega``."""
    period = 2.0 * math.pi / omega
    n = int((t[-1] - t[0]) / period)
    if n < 1:
        raise ConfigError(
            f"the measurement window ({t[-1] - t[0]:.3g} s) is shorter than one vibration period"
            f" ({period:.4g} s at {omega:.4g} rad/s); allowed: a window of at least one period"
        )
    start = np.searchsorted(t, t[-1] - n * period)
    return slice(int(start), len(t))


def harmonics(t: np.ndarray, signals: np.ndarray, omega: float) -> np.ndarray:
    """Complex amplitudes c_j of the fundamental of each column of ``signals`` (samples x
    signals), column j ~ Re(c_j e^{i omega t}) + const (least squares). One solve for all of
    them: the design matrix and its factorisation are the same for every column."""
    A = np.column_stack([np.cos(omega * t), np.sin(omega * t), np.ones_like(t)])
    a, b, _ = np.linalg.lstsq(A, signals, rcond=None)[0]
    return a - 1j * b


def harmonic(t: np.ndarray, signal: np.ndarray, omega: float) -> complex:
    """Complex amplitude c of the fundamental of one signal (:func:`harmonics`)."""
    return complex(harmonics(t, signal[:, np.newaxis], omega)[0])


def motion_ellipse(cx: complex, cz: complex) -> Vibration:
    """Ellipse traced by (Re(cx e^{iwt}), Re(cz e^{iwt})): semi-axes and the major axis' angle."""
    u = np.array([cx.real, cz.real])
    w = np.array([-cx.imag, -cz.imag])
    G = np.outer(u, u) + np.outer(w, w)
    lam, vec = np.linalg.eigh(G)
    major = math.sqrt(max(lam[1], 0.0))
    minor = math.sqrt(max(lam[0], 0.0))
    angle = math.degrees(math.atan2(vec[1, 1], vec[0, 1]))
    if angle <= -90.0:
        angle += 180.0
    elif angle > 90.0:
        angle -= 180.0
    return Vibration(major, angle, minor / major if major > 0 else 0.0, abs(cx), abs(cz))
