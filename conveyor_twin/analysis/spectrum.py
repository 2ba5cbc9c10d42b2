"""FFT of a window of uniformly sampled displacement: dominant frequency, amplitude, direction.

What the lab did with the camera record (paper §5, Fig. 7): taper a window, FFT it, read the peak.
Here the peak bin is refined in two steps so that the result does not depend on where the tone
falls between bins: a parabola through the log-power of the three top bins (sub-bin
interpolation), then a short golden-section search that maximises the windowed DTFT power around
it. The peak is always located on a Hann-tapered transform: the flat-top's flat main lobe, which
makes its amplitudes exact, makes it a poor frequency locator (~0.5 % off in noise). The amplitude
is the DTFT at that frequency with the chosen taper, divided by the taper's coherent gain, so it
carries no scalloping loss whatever the taper.

For a 2-D signal (x horizontal, z vertical) the complex amplitudes of x and z at the dominant
frequency define the motion ellipse (:func:`vibration_ellipse`): its major semi-axis is the
amplitude along the vibration direction, the minor/major ratio says how rectilinear it is.

Every function takes plain arrays (``(n,)`` or ``(n, channels)``) and a sample rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from conveyor_twin.analysis.window import MIN_WINDOW_FRAMES, window_frames, window_starts
from conveyor_twin.errors import ConfigError
from conveyor_twin.params.analysis import TAPERS

#: flat-top coefficients (Stanford Research Systems / MATLAB 'flattopwin'): < 0.01 dB scalloping
_FLATTOP = (0.21557895, 0.41663158, 0.277263158, 0.083578947, 0.006947368)
_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0
#: golden-section steps: the bracket shrinks to 0.618**40 ~ 4e-9 of a bin
_REFINE_STEPS = 40


def taper(name: str, n: int) -> np.ndarray:
    """The periodic (DFT-even) taper ``name`` of ``n`` samples."""
    phase = 2.0 * np.pi * np.arange(n) / n
    if name == "hann":
        return 0.5 - 0.5 * np.cos(phase)
    if name == "flattop":
        return sum((-1) ** j * a * np.cos(j * phase) for j, a in enumerate(_FLATTOP))
    if name == "rect":
        return np.ones(n)
    raise ConfigError(f"taper {name!r} is not one of {', '.join(TAPERS)}")


def _detrend(signal) -> tuple[np.ndarray, bool]:
    """Detrended ``(n, channels)`` copy and whether the input was 1-D."""
    a = np.asarray(signal, dtype=float)
    one_d = a.ndim == 1
    if one_d:
        a = a[:, None]
    if a.ndim != 2:
        raise ConfigError(f"signal must be (n,) or (n, channels), got shape {np.shape(signal)}")
    n = a.shape[0]
    if n < MIN_WINDOW_FRAMES:
        raise ConfigError(f"signal has {n} samples; at least {MIN_WINDOW_FRAMES} are needed")
    if not np.isfinite(a).all():
        raise ConfigError("signal contains non-finite samples")
    # A linear trend (static offset, slow drift of the equilibrium) would leak into the low bins.
    k = np.arange(n) - 0.5 * (n - 1)
    a = a - a.mean(axis=0)
    return a - np.outer(k, (k @ a) / (k @ k)), one_d


def _tapered(a: np.ndarray, taper_name: str) -> tuple[np.ndarray, float]:
    """``a`` times the taper, and the taper's sum (its coherent gain times n)."""
    w = taper(taper_name, a.shape[0])
    return a * w[:, None], float(w.sum())


def _check_rate(rate_hz: float) -> None:
    if not (rate_hz > 0.0 and math.isfinite(rate_hz)):
        raise ConfigError(f"sample rate {rate_hz!r} Hz must be positive and finite")


def amplitude_spectrum(
    signal, rate_hz: float, taper_name: str = "hann"
) -> tuple[np.ndarray, np.ndarray]:
    """``(frequencies_hz, complex single-sided amplitudes)`` of each channel.

    ``|C[k]|`` is the amplitude of a cosine exactly at bin ``k`` (coherent gain of the taper
    removed); ``C`` has the shape of the input with ``n // 2 + 1`` rows.
    """
    _check_rate(rate_hz)
    a, one_d = _detrend(signal)
    aw, w_sum = _tapered(a, taper_name)
    c = _single_sided(aw, w_sum)
    return np.fft.rfftfreq(aw.shape[0], 1.0 / rate_hz), (c[:, 0] if one_d else c)


def _single_sided(aw: np.ndarray, w_sum: float) -> np.ndarray:
    c = np.fft.rfft(aw, axis=0) * (2.0 / w_sum)
    c[0] *= 0.5  # DC and the Nyquist bin have no mirror image to fold in
    if aw.shape[0] % 2 == 0:
        c[-1] *= 0.5
    return c


def _dtft(aw: np.ndarray, w_sum: float, rate_hz: float, frequency_hz: float) -> np.ndarray:
    """Single-sided complex amplitudes of the tapered ``aw`` at one frequency (phase at the first
    sample)."""
    e = np.exp(-2j * np.pi * frequency_hz / rate_hz * np.arange(aw.shape[0]))
    return (e @ aw) * (2.0 / w_sum)


def complex_amplitude(signal, rate_hz: float, frequency_hz: float, taper_name: str = "hann"):
    """Complex amplitude ``A`` of each channel at ``frequency_hz``:
    ``x(t) ~ Re(A exp(i 2 pi f (t - t0)))``.

    ``t0`` is the first sample's time. A scalar for a 1-D signal, else one value per channel.
    """
    _check_rate(rate_hz)
    a, one_d = _detrend(signal)
    aw, w_sum = _tapered(a, taper_name)
    c = _dtft(aw, w_sum, rate_hz, frequency_hz)
    return c[0] if one_d else c


def _search_band(n: int, rate_hz: float, min_frequency_hz: float) -> tuple[int, int]:
    """Bins ``[lo, hi]`` searched for the peak: clear of DC, and with a neighbour on each side."""
    df = rate_hz / n
    lo = max(1, math.ceil(min_frequency_hz / df - 1e-9))
    hi = n // 2 - 1
    if lo > hi:
        raise ConfigError(
            f"no frequency bin between {min_frequency_hz:g} Hz and the Nyquist limit "
            f"{rate_hz / 2:g} Hz in a {n}-sample window"
        )
    return lo, hi


def _peak(a: np.ndarray, rate_hz: float, min_frequency_hz: float) -> float:
    """Refined frequency of the strongest line of the detrended ``a`` (all channels together)."""
    n = a.shape[0]
    aw, w_sum = _tapered(a, "hann")
    power = (np.abs(np.fft.rfft(aw, axis=0)) ** 2).sum(axis=1)
    lo, hi = _search_band(n, rate_hz, min_frequency_hz)
    k = lo + int(np.argmax(power[lo : hi + 1]))
    tiny = np.finfo(float).tiny
    y0, y1, y2 = np.log(np.maximum(power[k - 1 : k + 2], tiny))
    curvature = y0 - 2.0 * y1 + y2
    delta = 0.5 * (y0 - y2) / curvature if curvature < 0.0 else 0.0
    df = rate_hz / n
    centre = (k + float(np.clip(delta, -0.5, 0.5))) * df

    def p(f: float) -> float:
        return float(np.sum(np.abs(_dtft(aw, w_sum, rate_hz, f)) ** 2))

    # golden-section search for the maximum of p on [left, right]; inner points f1 < f2
    left, right = centre - 0.5 * df, centre + 0.5 * df
    f1, f2 = right - _GOLDEN * (right - left), left + _GOLDEN * (right - left)
    p1, p2 = p(f1), p(f2)
    for _ in range(_REFINE_STEPS):
        if p1 > p2:
            right, f2, p2 = f2, f1, p1
            f1 = right - _GOLDEN * (right - left)
            p1 = p(f1)
        else:
            left, f1, p1 = f1, f2, p2
            f2 = left + _GOLDEN * (right - left)
            p2 = p(f2)
    # A line the search pulled below the band edge lies in what the caller asked to ignore.
    return float(np.clip(0.5 * (left + right), lo * df, hi * df))


def dominant_frequency(signal, rate_hz: float, min_frequency_hz: float = 0.0) -> float:
    """Frequency (Hz) of the strongest spectral line at or above ``min_frequency_hz``, all channels
    together."""
    _check_rate(rate_hz)
    return _peak(_detrend(signal)[0], rate_hz, min_frequency_hz)


@dataclass(frozen=True)
class Ellipse:
    """The path of a harmonic 2-D motion (x horizontal, z vertical)."""

    major_m: float
    minor_m: float
    #: direction of the major axis from the horizontal, in (-pi/2, pi/2]
    direction_rad: float

    @property
    def direction_deg(self) -> float:
        return math.degrees(self.direction_rad)

    @property
    def ratio(self) -> float:
        """minor/major: 0 for rectilinear motion, 1 for a circle."""
        return self.minor_m / self.major_m if self.major_m > 0.0 else 0.0


def vibration_ellipse(x_amplitude, z_amplitude):
    """Motion ellipse of ``x = Re(X e^{iwt})``, ``z = Re(Z e^{iwt})`` from the complex amplitudes.

    Works elementwise on arrays (then the fields of the returned :class:`Ellipse` are arrays).
    """
    x = np.asarray(x_amplitude, dtype=complex)
    z = np.asarray(z_amplitude, dtype=complex)
    xx, zz = np.abs(x) ** 2, np.abs(z) ** 2
    xz = (x * np.conj(z)).real
    # |cos(th) X + sin(th) Z|^2 = (xx + zz)/2 + (xx - zz)/2 cos(2 th) + xz sin(2 th)
    half_diff = 0.5 * (xx - zz)
    swing = np.hypot(half_diff, xz)
    major = np.sqrt(0.5 * (xx + zz) + swing)
    # |det| of [Re V, Im V] is major * minor; dividing keeps a rectilinear motion's minor at ~0
    det = np.abs(x.real * z.imag - x.imag * z.real)
    with np.errstate(invalid="ignore", divide="ignore"):
        minor = np.where(major > 0.0, det / np.where(major > 0.0, major, 1.0), 0.0)
    direction = 0.5 * np.arctan2(xz, half_diff)
    direction = np.where(direction <= -0.5 * np.pi, direction + np.pi, direction)
    if np.ndim(major) == 0:
        return Ellipse(float(major), float(minor), float(direction))
    return Ellipse(major, minor, direction)


@dataclass(frozen=True)
class VibrationEstimate:
    """The result of one window of the 2-D trough record."""

    frequency_hz: float
    ellipse: Ellipse
    #: complex amplitudes of x and z at ``frequency_hz`` (phase at the window's first frame)
    x_amplitude: complex
    z_amplitude: complex
    #: the window's single-sided amplitude spectrum along the vibration direction
    spectrum_frequencies_hz: np.ndarray
    spectrum_amplitude_m: np.ndarray
    #: peak amplitude over the median of the searched spectrum (how far the line stands out)
    snr: float
    #: time of the window's last frame (s), when the estimate came from a stamped window
    time_s: float = math.nan

    @property
    def amplitude_m(self) -> float:
        """Single-sided amplitude along the vibration direction (the ellipse's major semi-axis)."""
        return self.ellipse.major_m

    @property
    def direction_deg(self) -> float:
        return self.ellipse.direction_deg


def analyse_vibration(
    x,
    z,
    rate_hz: float,
    taper_name: str = "hann",
    min_frequency_hz: float = 0.0,
    time_s: float = math.nan,
) -> VibrationEstimate:
    """Frequency, amplitude and direction of the trough motion in one window of ``x``, ``z``
    (m)."""
    _check_rate(rate_hz)
    a, _ = _detrend(np.column_stack([x, z]))
    f = _peak(a, rate_hz, min_frequency_hz)
    aw, w_sum = _tapered(a, taper_name)
    c = _single_sided(aw, w_sum)
    cx, cz = _dtft(aw, w_sum, rate_hz, f)
    ell = vibration_ellipse(cx, cz)
    n = aw.shape[0]
    along = np.abs(c[:, 0] * math.cos(ell.direction_rad) + c[:, 1] * math.sin(ell.direction_rad))
    lo, hi = _search_band(n, rate_hz, min_frequency_hz)
    floor = float(np.median(along[lo : hi + 1]))
    if floor > 0.0:
        snr = ell.major_m / floor
    else:  # a noise-free record: a line is infinitely clear of the (zero) floor, no motion is not
        snr = math.inf if ell.major_m > 0.0 else 0.0
    return VibrationEstimate(
        f, ell, complex(cx), complex(cz), np.fft.rfftfreq(n, 1.0 / rate_hz), along, snr, time_s
    )


def sliding_analysis(
    times,
    x,
    z,
    rate_hz: float,
    window_s: float,
    overlap: float = 0.5,
    taper_name: str = "hann",
    min_frequency_hz: float = 0.0,
) -> list[VibrationEstimate]:
    """:func:`analyse_vibration` of every window of a uniformly sampled record (e.g. camera
    frames)."""
    times = np.asarray(times, dtype=float)
    x = np.asarray(x, dtype=float)
    z = np.asarray(z, dtype=float)
    length, hop = window_frames(window_s, rate_hz, overlap)
    return [
        analyse_vibration(
            x[s : s + length],
            z[s : s + length],
            rate_hz,
            taper_name,
            min_frequency_hz,
            float(times[s + length - 1]),
        )
        for s in window_starts(len(times), length, hop)
    ]
