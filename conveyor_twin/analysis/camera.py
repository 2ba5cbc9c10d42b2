"""The lab's high-speed camera: markers sampled at a fixed frame rate (paper §5: 100 Hz).

A camera does not average: each frame shows the marker where it is when the shutter opens. The
twin's markers arrive as a faster stamped stream (the simulation's samples), so a frame at tick
``k / rate_hz`` takes the value of the nearest sample (or of the last one at or before the tick),
plus optional Gaussian measurement noise. Ticks sit on the absolute time grid ``k / rate_hz``, so
two cameras with one rate (trough and feed markers) expose together.

The camera cannot see above its Nyquist frequency: a vibration at ``f > rate/2`` shows up at its
alias. :func:`nyquist_check` says whether a frequency is measurable and where it would appear.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from conveyor_twin.errors import ConfigError
from conveyor_twin.params.analysis import SAMPLING_MODES

#: stamps closer than this count as simultaneous (float stamps of exact multiples of 1 ms / 10 ms)
_TIME_EPS_S = 1e-9


@dataclass(frozen=True)
class NyquistCheck:
    frequency_hz: float
    camera_rate_hz: float

    @property
    def nyquist_hz(self) -> float:
        return 0.5 * self.camera_rate_hz

    @property
    def ok(self) -> bool:
        """True when the camera can resolve ``frequency_hz`` (strictly below Nyquist)."""
        return self.frequency_hz < self.nyquist_hz

    @property
    def alias_hz(self) -> float:
        """Where the camera's spectrum shows a vibration at ``frequency_hz``."""
        return abs(
            self.frequency_hz
            - self.camera_rate_hz * round(self.frequency_hz / self.camera_rate_hz)
        )

    def message(self) -> str:
        if self.ok:
            return (
                f"vibration {self.frequency_hz:.3f} Hz is below the camera's Nyquist limit "
                f"{self.nyquist_hz:g} Hz"
            )
        return (
            f"vibration {self.frequency_hz:.3f} Hz is above the camera's Nyquist limit "
            f"{self.nyquist_hz:g} Hz; the camera sees its alias at {self.alias_hz:.3f} Hz"
        )


def nyquist_check(frequency_hz: float, camera_rate_hz: float) -> NyquistCheck:
    if not camera_rate_hz > 0.0:
        raise ConfigError(f"camera rate {camera_rate_hz!r} Hz must be positive")
    return NyquistCheck(abs(float(frequency_hz)), float(camera_rate_hz))


@dataclass
class Frames:
    """Frames of one continuous record; ``restarted``: the record before these is not continuous
    with them."""

    times: np.ndarray
    values: np.ndarray
    restarted: bool = False


@dataclass
class _Source:
    """The last accepted input sample (the camera needs it to decide the next tick)."""

    t: float
    value: np.ndarray
    next_tick: int = 0


class Camera:
    """Samples a stamped stream of marker coordinates at ``rate_hz``.

    ``feed`` takes one sample or a batch (times ``(m,)``, values ``(m, ...)``) and returns the list
    of :class:`Frames` that became due. A stamp that goes backwards (the simulation was reset) or a
    gap longer than ``max_gap_s`` starts a new record: no frame is invented inside a gap.
    Non-finite samples are dropped and counted in ``rejected``.
    """

    def __init__(
        self,
        rate_hz: float,
        sampling: str = "nearest",
        noise_std_m: float = 0.0,
        seed: int | np.random.SeedSequence | None = None,
        max_gap_s: float = math.inf,
    ):
        if not (rate_hz > 0.0 and math.isfinite(rate_hz)):
            raise ConfigError(f"camera rate {rate_hz!r} Hz must be positive and finite")
        if sampling not in SAMPLING_MODES:
            raise ConfigError(
                f"camera sampling {sampling!r} is not one of {', '.join(SAMPLING_MODES)}"
            )
        if not noise_std_m >= 0.0:
            raise ConfigError(f"camera noise {noise_std_m!r} m must be >= 0")
        if not max_gap_s > 0.0:
            raise ConfigError(f"camera max gap {max_gap_s!r} s must be positive")
        self.rate_hz = float(rate_hz)
        self.sampling = sampling
        self.noise_std_m = float(noise_std_m)
        self.max_gap_s = float(max_gap_s)
        self._rng = np.random.default_rng(seed)
        self._src: _Source | None = None
        self.frames_taken = 0
        self.restarts = 0
        self.rejected = 0
        #: why the record last restarted (for diagnostics)
        self.last_restart = ""

    def feed(self, times, values) -> list[Frames]:
        single = np.ndim(times) == 0
        times = np.atleast_1d(np.asarray(times, dtype=float))
        values = np.asarray(values, dtype=float)
        if single:
            values = values[None]
        if values.ndim == 1:
            values = values[:, None]  # one scalar marker coordinate per stamp
        if values.shape[0] != len(times):
            raise ConfigError(f"camera input: {len(times)} stamps but {values.shape[0]} samples")
        finite = np.isfinite(times) & np.isfinite(values.reshape(len(times), -1)).all(axis=1)
        self.rejected += int((~finite).sum())
        times, values = times[finite], values[finite]
        src = self._src
        if (
            len(times) == 1
            and src is not None
            and not self._discontinuity(float(times[0]), values.shape[1:])
            and times[0] + _TIME_EPS_S < src.next_tick / self.rate_hz
        ):
            # the common case of a fast stream: no tick due yet, only remember the sample
            src.t, src.value = float(times[0]), values[0].copy()
            return []
        out: list[Frames] = []
        start = 0
        while start < len(times):
            t0 = float(times[start])
            reason = self._discontinuity(t0, values.shape[1:])
            restarted = bool(reason)
            if restarted:
                self.last_restart = reason
            if self._src is None or restarted:
                self._src = _Source(
                    t0, values[start].copy(), math.ceil((t0 - _TIME_EPS_S) * self.rate_hz)
                )
            # the continuous run: stamps non-decreasing and no gap above max_gap_s
            seg_t = times[start:]
            steps = np.diff(np.r_[self._src.t, seg_t])
            breaks = np.flatnonzero((steps < -_TIME_EPS_S) | (steps > self.max_gap_s))
            stop = start + (int(breaks[0]) if len(breaks) else len(seg_t))
            if stop == start:  # cannot happen after a restart; guards the loop
                stop = start + 1
            frames = self._sample(times[start:stop], values[start:stop])
            if restarted or len(frames.times):
                frames.restarted = restarted
                if restarted:
                    self.restarts += 1
                out.append(frames)
            start = stop
        return out

    def _discontinuity(self, t: float, shape: tuple) -> str:
        """Why a sample at ``t`` cannot continue the current record ('' if it can, or if there is
        none)."""
        src = self._src
        if src is None:
            return ""
        if src.value.shape != shape:
            return f"the marker count changed from {src.value.size} to {int(np.prod(shape))}"
        if t < src.t - _TIME_EPS_S:
            return f"time went back from {src.t:.6f} s to {t:.6f} s"
        if t - src.t > self.max_gap_s:
            return f"no sample from {src.t:.6f} s to {t:.6f} s"
        return ""

    def _sample(self, t: np.ndarray, v: np.ndarray) -> Frames:
        src = self._src
        all_t = np.r_[src.t, t]
        all_v = np.concatenate([src.value[None], v])
        last_tick = math.floor((all_t[-1] + _TIME_EPS_S) * self.rate_hz)
        ticks = np.arange(src.next_tick, last_tick + 1)
        tick_t = ticks / self.rate_hz
        idx = np.searchsorted(all_t, tick_t + _TIME_EPS_S, side="right") - 1
        idx = np.clip(idx, 0, len(all_t) - 1)
        if self.sampling == "nearest":
            after = np.minimum(idx + 1, len(all_t) - 1)
            later_is_closer = (all_t[after] - tick_t) < (tick_t - all_t[idx])
            idx = np.where(later_is_closer, after, idx)
        frame_v = all_v[idx].copy()
        if self.noise_std_m > 0.0 and len(ticks):
            frame_v += self._rng.normal(0.0, self.noise_std_m, size=frame_v.shape)
        src.t, src.value, src.next_tick = float(all_t[-1]), all_v[-1].copy(), int(last_tick + 1)
        self.frames_taken += len(ticks)
        return Frames(tick_t, frame_v)


def sample_record(
    times,
    values,
    rate_hz: float,
    sampling: str = "nearest",
    noise_std_m: float = 0.0,
    seed: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Camera frames ``(t, values)`` of a whole recorded stream (offline use: CLI, sweeps,
    tests)."""
    frames = Camera(rate_hz, sampling, noise_std_m, seed).feed(times, values)
    if not frames:
        shape = np.asarray(values).shape[1:]
        return np.empty(0), np.empty((0,) + shape)
    return np.concatenate([f.times for f in frames]), np.concatenate([f.values for f in frames])
