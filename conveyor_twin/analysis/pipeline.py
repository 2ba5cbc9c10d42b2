"""The whole measurement: camera -> windows -> FFT / transport, and the ramp-down characteristic.

ROS-free; ``analysis_node`` feeds it stamped samples and publishes what it returns, and a CLI or a
test can feed it a recorded stream the same way.

Streams: the trough displacement ``(t, x, z)``, the feed markers ``(t, x of each particle)``, and
the drive's output frequency. The trough and the feed markers are each filmed by a
:class:`~conveyor_twin.analysis.camera.Camera` with one frame rate (their ticks coincide) and cut
into sliding windows; every full trough window gives a
:class:`~conveyor_twin.analysis.spectrum.VibrationEstimate`, every feed window a
:class:`~conveyor_twin.analysis.transport.TransportEstimate`. While the drive ramps down, the
trough estimates are collected into the characteristic. For the Nyquist check the raw trough
stream is also sampled, noise-free, at a reference rate well above the camera's: that is the one
thing the twin knows that the lab's camera could not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Mapping

import numpy as np

from conveyor_twin.analysis.camera import Camera, NyquistCheck, nyquist_check
from conveyor_twin.analysis.characteristic import (
    RAMPING_DOWN,
    Characteristic,
    CharacteristicCurve,
    RampDownDetector,
)
from conveyor_twin.analysis.spectrum import (
    VibrationEstimate,
    analyse_vibration,
    dominant_frequency,
)
from conveyor_twin.analysis.transport import TransportEstimate, transport_velocity
from conveyor_twin.analysis.window import SlidingWindow, window_frames
from conveyor_twin.errors import ConfigError
from conveyor_twin.params.analysis import ANALYSIS_PARAMS
from conveyor_twin.params.spec import field_defaults, validate_value

_SPECS = {s.name: s for s in ANALYSIS_PARAMS}
_default = field_defaults(ANALYSIS_PARAMS)


@dataclass(frozen=True)
class AnalysisConfig:
    """The pipeline's settings; names, meanings and ranges are those of
    ``params.analysis.ANALYSIS_PARAMS``."""

    camera_rate_hz: float = _default("camera_rate_hz")
    camera_sampling: str = _default("camera_sampling")
    noise_std_m: float = _default("noise_std_m")
    noise_seed: int = _default("noise_seed")
    max_gap_s: float = _default("max_gap_s")
    window_s: float = _default("window_s")
    window_overlap: float = _default("window_overlap")
    taper: str = _default("taper")
    min_frequency_hz: float = _default("min_frequency_hz")
    nyquist_reference_rate_hz: float = _default("nyquist_reference_rate_hz")
    characteristic_bin_hz: float = _default("characteristic_bin_hz")
    characteristic_min_snr: float = _default("characteristic_min_snr")
    ramp_end_hold_s: float = _default("ramp_end_hold_s")
    standstill_frequency_hz: float = _default("standstill_frequency_hz")

    @classmethod
    def from_params(cls, values: Mapping[str, Any]) -> "AnalysisConfig":
        """The config from a node's parameter values (names not in the config are ignored)."""
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in values.items() if k in names})

    def __post_init__(self):
        for f in fields(self):
            validate_value(_SPECS[f.name], getattr(self, f.name))
        window_frames(self.window_s, self.camera_rate_hz, self.window_overlap)
        if self.min_frequency_hz >= 0.5 * self.camera_rate_hz:
            raise ConfigError(
                f"min_frequency_hz {self.min_frequency_hz:g} must be below the camera's Nyquist "
                f"limit {0.5 * self.camera_rate_hz:g} Hz"
            )
        if self.nyquist_reference_rate_hz > 0.0:
            if self.nyquist_reference_rate_hz <= self.camera_rate_hz:
                raise ConfigError(
                    f"nyquist_reference_rate_hz {self.nyquist_reference_rate_hz:g} must exceed "
                    f"camera_rate_hz {self.camera_rate_hz:g} (or be 0 to switch the check off)"
                )
            window_frames(self.window_s, self.nyquist_reference_rate_hz, self.window_overlap)


class _Record:
    """One filmed stream: a camera and its sliding window."""

    def __init__(self, camera: Camera, length: int, hop: int):
        self.camera = camera
        self.length, self.hop = length, hop
        self.window: SlidingWindow | None = None

    def windows(self, t: np.ndarray, values: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        """Windows that became due after the samples ``t`` ``(m,)``, ``values`` ``(m, width)``."""
        width = values.shape[1]
        if self.window is None or self.window.width != width:
            self.window = SlidingWindow(self.length, self.hop, width)
        out = []
        for frames in self.camera.feed(t, values):
            if frames.restarted:
                self.window.clear()
            out.extend(self.window.push(frames.times, frames.values))
        return out

    @property
    def state(self) -> str:
        return "filling" if self.window is None else self.window.state

    @property
    def fill_fraction(self) -> float:
        return 0.0 if self.window is None else self.window.fill / self.length


class AnalysisPipeline:
    def __init__(self, config: AnalysisConfig):
        self.characteristic = Characteristic(
            config.characteristic_bin_hz, config.characteristic_min_snr
        )
        self.ramp = RampDownDetector(config.ramp_end_hold_s, config.standstill_frequency_hz)
        #: bumped whenever the characteristic changes, so a publisher knows when to send it again
        self.characteristic_version = 0
        self.last_vibration: VibrationEstimate | None = None
        self.last_transport: TransportEstimate | None = None
        self.reference_frequency_hz = math.nan
        self._ramp_points: list[tuple[float, float]] = []
        self.configure(config)

    def configure(self, config: AnalysisConfig) -> None:
        """Apply a new config: the camera records restart; the characteristic so far is kept (and
        re-binned)."""
        self.config = config
        seeds = np.random.SeedSequence(None if config.noise_seed < 0 else config.noise_seed).spawn(
            2
        )
        length, hop = window_frames(config.window_s, config.camera_rate_hz, config.window_overlap)

        def camera(rate_hz: float, noise_std_m: float, seed) -> Camera:
            return Camera(rate_hz, config.camera_sampling, noise_std_m, seed, config.max_gap_s)

        self.trough = _Record(
            camera(config.camera_rate_hz, config.noise_std_m, seeds[0]), length, hop
        )
        self.feed = _Record(
            camera(config.camera_rate_hz, config.noise_std_m, seeds[1]), length, hop
        )
        self.reference = None
        if config.nyquist_reference_rate_hz > 0.0:
            self.reference = _Record(
                camera(config.nyquist_reference_rate_hz, 0.0, None),
                *window_frames(
                    config.window_s, config.nyquist_reference_rate_hz, config.window_overlap
                ),
            )
        self.characteristic.bin_hz = config.characteristic_bin_hz
        self.characteristic.min_snr = config.characteristic_min_snr
        self.ramp.hold_s = config.ramp_end_hold_s
        self.ramp.standstill_hz = config.standstill_frequency_hz
        self.reference_frequency_hz = math.nan
        self.characteristic_version += 1

    # --- inputs -------------------------------------------------------------------------------
    def add_trough(self, t, x, z) -> list[VibrationEstimate]:
        """Trough displacement samples (one or a batch); returns the estimates of the windows that
        became due."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        xz = np.column_stack([np.atleast_1d(x), np.atleast_1d(z)]).astype(float)
        if self.reference is not None:
            for _, values in self.reference.windows(t, xz):
                self.reference_frequency_hz = dominant_frequency(
                    values, self.config.nyquist_reference_rate_hz, self.config.min_frequency_hz
                )
        out = []
        for times, values in self.trough.windows(t, xz):
            estimate = analyse_vibration(
                values[:, 0],
                values[:, 1],
                self.config.camera_rate_hz,
                self.config.taper,
                self.config.min_frequency_hz,
                float(times[-1]),
            )
            out.append(estimate)
            if self.ramp.state == RAMPING_DOWN:
                self._ramp_points = [
                    *self._ramp_points[-1:],
                    (estimate.time_s, estimate.frequency_hz),
                ]
                if self.characteristic.add(estimate):
                    self.characteristic_version += 1
        if out:
            self.last_vibration = out[-1]
        return out

    def add_particles(self, t, positions_x) -> list[TransportEstimate]:
        """Horizontal positions (unwrapped, m) of the feed markers at one stamp ``t``
        (or ``(m, particles)``)."""
        positions_x = np.asarray(positions_x, dtype=float)
        if np.ndim(t) == 0:
            t, positions_x = np.array([t], dtype=float), positions_x.reshape(1, -1)
        out = [
            transport_velocity(times, values, float(times[-1]))
            for times, values in self.feed.windows(np.asarray(t, dtype=float), positions_x)
        ]
        if out:
            self.last_transport = out[-1]
        return out

    def add_drive_frequency(self, t: float, frequency_hz: float) -> str | None:
        """The drive's output frequency; a new ramp-down starts a new characteristic."""
        event = self.ramp.update(t, frequency_hz)
        if event == "started":
            self.characteristic.clear()
            self._ramp_points = []
        if event is not None:
            self.characteristic_version += 1
        return event

    # --- outputs ------------------------------------------------------------------------------
    def curve(self) -> CharacteristicCurve:
        return self.characteristic.curve()

    @property
    def frequency_resolution_hz(self) -> float:
        """Bin width of the camera's FFT: 1 / window."""
        return 1.0 / self.config.window_s

    def ramp_sweep_hz(self) -> float | None:
        """How far the vibration frequency moves within one window during the running ramp-down.

        Above :attr:`frequency_resolution_hz` a window no longer sees one quasi-stable state and
        the characteristic's points are smeared: the drive ramps too fast for the method.
        """
        if self.ramp.state != RAMPING_DOWN or len(self._ramp_points) < 2:
            return None
        (t0, f0), (t1, f1) = self._ramp_points
        return abs(f1 - f0) / (t1 - t0) * self.config.window_s if t1 > t0 else None

    def nyquist(self) -> NyquistCheck | None:
        """The Nyquist check of the true vibration frequency, once a reference window has been
        analysed."""
        if not math.isfinite(self.reference_frequency_hz):
            return None
        return nyquist_check(self.reference_frequency_hz, self.config.camera_rate_hz)

    def status(self) -> dict[str, str]:
        """Key/value state for diagnostics."""

        def num(v: float, fmt: str = ".6g") -> str:
            return format(v, fmt) if v is not None and math.isfinite(v) else "nan"

        nyq = self.nyquist()
        sweep = self.ramp_sweep_hz()
        vib, tr = self.last_vibration, self.last_transport
        return {
            "window_state": self.trough.state,
            "window_fill": num(self.trough.fill_fraction, ".3f"),
            "feed_window_state": self.feed.state,
            "feed_window_fill": num(self.feed.fill_fraction, ".3f"),
            "camera_rate_hz": num(self.config.camera_rate_hz),
            "nyquist_hz": num(0.5 * self.config.camera_rate_hz),
            "vibration_frequency_true_hz": num(self.reference_frequency_hz),
            "nyquist_ok": "unknown" if nyq is None else str(nyq.ok).lower(),
            "frequency_hz": num(vib.frequency_hz if vib else math.nan),
            "amplitude_m": num(vib.amplitude_m if vib else math.nan),
            "direction_deg": num(vib.direction_deg if vib else math.nan),
            "minor_major_ratio": num(vib.ellipse.ratio if vib else math.nan),
            "transport_velocity_m_s": num(tr.velocity_m_s if tr else math.nan),
            "frames": str(self.trough.camera.frames_taken),
            "record_restarts": str(self.trough.camera.restarts + self.feed.camera.restarts),
            "last_restart": "; ".join(
                f"{name}: {c.last_restart}"
                for name, c in (("trough", self.trough.camera), ("feed", self.feed.camera))
                if c.last_restart
            ),
            "rejected_samples": str(self.trough.camera.rejected + self.feed.camera.rejected),
            "ramp_state": self.ramp.state,
            "ramp_sweep_per_window_hz": num(math.nan if sweep is None else sweep),
            "characteristic_points": str(self.characteristic.points),
            "characteristic_rejected_windows": str(self.characteristic.rejected),
        }
