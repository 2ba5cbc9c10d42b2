"""Fig. 8: the amplitude-frequency characteristic from a slow ramp-down, measured the camera's way.

The lab lowered the frequency slowly and uniformly from the working point towards standstill,
filmed the trough at 100 Hz and took FFTs of windows of the record (paper §5). Here the drive's
synchronous speed is lowered linearly, chunk by chunk, from a settled start at the top speed; the
trough record goes through the analysis package's camera (frame rate, noise, sampling of the
``analysis_node`` parameters) and sliding FFT windows, and every window whose line clears the
noise is one (frequency, amplitude) point of the characteristic, binned by frequency.

A ramp crossing a lightly damped resonance faster than its time constant lags behind the
steady-state curve (lower, later peak); ``sweep_per_window_hz`` against the FFT resolution
says how quasi-stable the ramp was.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from conveyor_twin.analysis.camera import sample_record
from conveyor_twin.analysis.characteristic import Characteristic
from conveyor_twin.analysis.spectrum import sliding_analysis
from conveyor_twin.errors import ConfigError
from conveyor_twin.analysis.pipeline import AnalysisConfig
from conveyor_twin.physics import layout as L
from conveyor_twin.physics.simulation import Record, Simulation
from conveyor_twin.physics.steady import settle
from conveyor_twin.sweep.continuation import files_digest, package_code_files, physics_fingerprint


@dataclass(frozen=True)
class RampSettings:
    excitation_n: int = 80
    feed_mass_kg: float = 0.3
    start_rad_s: float = 172.0
    stop_rad_s: float = 100.0
    rate_rad_s2: float = 0.5
    breakdown_slip: float = 0.1
    settle_max_s: float = 30.0
    chunk_s: float = 0.05
    record_every_s: float = 1e-3

    def __post_init__(self):
        if not (self.start_rad_s > self.stop_rad_s >= 0.0):
            raise ConfigError(
                f"ramp from {self.start_rad_s!r} to {self.stop_rad_s!r} rad/s must go down, to >= "
                "0"
            )
        if not (self.rate_rad_s2 > 0.0 and math.isfinite(self.rate_rad_s2)):
            raise ConfigError(f"ramp rate {self.rate_rad_s2!r} rad/s^2 must be positive")

    @property
    def label(self) -> str:
        return (
            f"ramp-down {self.excitation_n} N, {self.feed_mass_kg:g} kg, {self.start_rad_s:g} -> "
            f"{self.stop_rad_s:g} rad/s at {self.rate_rad_s2:g} rad/s^2"
        )


def ramp_code_files() -> list[Path]:
    """The code that decides a ramp's characteristic beyond a point's (whose code
    ``physics_fingerprint`` covers): the camera and the FFT windows of analysis/, and this
    module."""
    return package_code_files("analysis", __file__)


@functools.cache
def ramp_code_digest() -> str:
    return files_digest(ramp_code_files())


def ramp_fingerprint(
    values: Mapping[str, Any], settings: RampSettings, analysis_values: Mapping[str, Any]
) -> str:
    """What decides a stored ramp: the physics (``physics_fingerprint``), the ramp's settings, the
    analysis parameters and :func:`ramp_code_digest`, so that a ramp measured by other camera or
    FFT code is measured again rather than reused."""
    return physics_fingerprint(
        values, ramp=asdict(settings), analysis=dict(analysis_values), ramp_code=ramp_code_digest()
    )


def parse_ramp(text: str) -> tuple[float, float, float | None]:
    """``FROM:TO`` or ``FROM:TO:RATE`` (rad/s, rad/s, rad/s^2)."""
    parts = text.split(":")
    try:
        nums = [float(p) for p in parts]
    except ValueError:
        raise ConfigError(f"ramp {text!r} must be FROM:TO or FROM:TO:RATE (numbers)") from None
    if len(nums) not in (2, 3) or not all(math.isfinite(n) for n in nums):
        raise ConfigError(f"ramp {text!r} must be FROM:TO or FROM:TO:RATE (finite numbers)")
    return nums[0], nums[1], (nums[2] if len(nums) == 3 else None)


def run_ramp(job: tuple[dict, dict, RampSettings]) -> dict:
    """Settle at the top speed, ramp down, film, analyse: the record of one Fig. 8 run."""
    values, analysis_values, rs = job
    cfg = AnalysisConfig.from_params(analysis_values)
    wall0 = time.perf_counter()
    sim = Simulation(
        dict(values, feed_mass_kg=float(rs.feed_mass_kg), excitation_n=int(rs.excitation_n))
    )
    sim.presynchronise(rs.start_rad_s, (1.0 - rs.breakdown_slip) * rs.start_rad_s)
    settled = settle(sim, rs.settle_max_s).steady
    t0 = settle_time = sim.time_s
    duration = (rs.start_rad_s - rs.stop_rad_s) / rs.rate_rad_s2
    n_chunks = int(math.ceil(duration / rs.chunk_s))
    records, supply = [], []
    for k in range(n_chunks):
        # the supply of a chunk is the ramp's value at the chunk's middle: a staircase centred on
        # the line
        w = max(rs.stop_rad_s, rs.start_rad_s - rs.rate_rad_s2 * (k + 0.5) * rs.chunk_s)
        sim.set_supply(w, (1.0 - rs.breakdown_slip) * w)
        records.append(sim.advance(rs.chunk_s, rs.record_every_s))
        supply.append(w)
    rec = Record.concatenate(records)
    supply_per_sample = np.concatenate([np.full(len(r.t), w) for r, w in zip(records, supply)])
    t = rec.t - t0
    frames_t, frames = sample_record(
        t,
        np.column_stack([rec.q[:, L.X], rec.q[:, L.Y]]),
        cfg.camera_rate_hz,
        cfg.camera_sampling,
        cfg.noise_std_m,
        None if cfg.noise_seed < 0 else cfg.noise_seed,
    )
    characteristic = Characteristic(cfg.characteristic_bin_hz, cfg.characteristic_min_snr)
    windows = []
    for e in sliding_analysis(
        frames_t,
        frames[:, 0],
        frames[:, 1],
        cfg.camera_rate_hz,
        cfg.window_s,
        cfg.window_overlap,
        cfg.taper,
        cfg.min_frequency_hz,
    ):
        accepted = characteristic.add(e)
        windows.append(
            {
                "time_s": e.time_s,
                "speed_rad_s": 2.0 * math.pi * e.frequency_hz,
                "amplitude_m": e.amplitude_m,
                "direction_deg": e.direction_deg,
                "snr": e.snr,
                "accepted": accepted,
            }
        )
    curve = characteristic.curve()
    step = max(1, int(round(0.1 / rs.record_every_s)))
    return {
        "settings": asdict(rs),
        "analysis": {
            k: getattr(cfg, k)
            for k in (
                "camera_rate_hz",
                "camera_sampling",
                "noise_std_m",
                "window_s",
                "window_overlap",
                "taper",
                "min_frequency_hz",
                "characteristic_bin_hz",
                "characteristic_min_snr",
            )
        },
        "settled_before_ramp": settled,
        "settle_time_s": settle_time,
        "duration_s": float(t[-1]) if len(t) else 0.0,
        "sweep_per_window_hz": rs.rate_rad_s2 * cfg.window_s / (2.0 * math.pi),
        "fft_resolution_hz": 1.0 / cfg.window_s,
        "trace": {
            "time_s": t[::step].tolist(),
            "speed_rad_s": (0.5 * (rec.qd[::step, L.PHI1] + rec.qd[::step, L.PHI2])).tolist(),
            "omega_ss_rad_s": supply_per_sample[::step].tolist(),
        },
        "windows": windows,
        "characteristic": {
            "speed_rad_s": curve.speed_rad_s.tolist(),
            "amplitude_m": curve.amplitude_m.tolist(),
            "counts": curve.counts.tolist(),
        },
        "wall_time_s": time.perf_counter() - wall0,
    }
