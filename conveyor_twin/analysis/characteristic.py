"""The amplitude–frequency characteristic the way the lab measured it (paper §5, Fig. 8).

The drive is lowered slowly and uniformly from the working point to standstill while the camera
records; every window of the record gives one (frequency, amplitude) point, and the points,
binned by frequency, trace the quasi-stable characteristic. The frequency is the measured
vibration frequency (the actual vibrator speed / 2 pi), not the drive's output frequency: that is
the x-axis of the paper's figures.

:class:`RampDownDetector` tells from the drive's output frequency when such a ramp-down runs;
:class:`Characteristic` collects and bins the points; :func:`characteristic_of` bins those of a
whole record at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable

import numpy as np

from conveyor_twin.analysis.spectrum import VibrationEstimate
from conveyor_twin.errors import ConfigError

#: a change of the output frequency smaller than this (Hz) is no change (float round-off)
_FREQUENCY_EPS_HZ = 1e-9

IDLE, RAMPING_DOWN, FINISHED = "idle", "ramping_down", "finished"


class RampDownDetector:
    """State of the drive: ``idle`` -> ``ramping_down`` -> ``finished`` (-> ``ramping_down`` ...).

    A ramp-down starts with the first fall of the output frequency and finishes at standstill
    (``<= standstill_hz``), when the frequency rises again, or when it has not fallen for
    ``hold_s`` (a ramp down to a lower, non-zero setpoint).
    """

    def __init__(self, hold_s: float, standstill_hz: float):
        if not (hold_s >= 0.0 and standstill_hz >= 0.0):
            raise ConfigError(
                f"ramp hold {hold_s!r} s and standstill {standstill_hz!r} Hz must be >= 0"
            )
        self.hold_s = float(hold_s)
        self.standstill_hz = float(standstill_hz)
        self.state = IDLE
        self._last_hz: float | None = None
        self._last_fall_s = -math.inf

    def update(self, time_s: float, frequency_hz: float) -> str | None:
        """Feed one output-frequency sample; returns ``'started'``, ``'finished'`` or None."""
        if not (math.isfinite(time_s) and math.isfinite(frequency_hz)):
            return None
        last, self._last_hz = self._last_hz, float(frequency_hz)
        if last is None:
            return None
        if frequency_hz < last - _FREQUENCY_EPS_HZ:
            self._last_fall_s = time_s
            if self.state != RAMPING_DOWN and frequency_hz > self.standstill_hz:
                self.state = RAMPING_DOWN
                return "started"
        elif self.state == RAMPING_DOWN and (
            frequency_hz > last + _FREQUENCY_EPS_HZ or time_s - self._last_fall_s >= self.hold_s
        ):
            self.state = FINISHED
            return "finished"
        if self.state == RAMPING_DOWN and frequency_hz <= self.standstill_hz:
            self.state = FINISHED
            return "finished"
        return None


@dataclass(frozen=True)
class CharacteristicCurve:
    """Binned characteristic, ascending in frequency."""

    #: mean measured frequency of each bin's points, rad/s (the paper's axis)
    speed_rad_s: np.ndarray
    #: mean amplitude along the vibration direction of each bin's points, m
    amplitude_m: np.ndarray
    #: points in each bin
    counts: np.ndarray

    def __len__(self) -> int:
        return len(self.speed_rad_s)


class Characteristic:
    """(frequency, amplitude) points of one ramp-down; binned on request (so the bin may
    change)."""

    def __init__(self, bin_hz: float, min_snr: float = 0.0):
        self.bin_hz = bin_hz
        self.min_snr = min_snr
        self.rejected = 0
        self._f: list[float] = []
        self._a: list[float] = []

    @property
    def bin_hz(self) -> float:
        return self._bin_hz

    @bin_hz.setter
    def bin_hz(self, value: float) -> None:
        if not (value > 0.0 and math.isfinite(value)):
            raise ConfigError(f"characteristic bin {value!r} Hz must be positive and finite")
        self._bin_hz = float(value)

    def clear(self) -> None:
        self._f.clear()
        self._a.clear()
        self.rejected = 0

    @property
    def points(self) -> int:
        return len(self._f)

    def add(self, estimate: VibrationEstimate) -> bool:
        """Take one window's estimate; windows whose line does not clear the noise (``min_snr``)
        are refused."""
        if not (
            estimate.snr >= self.min_snr
            and math.isfinite(estimate.frequency_hz)
            and math.isfinite(estimate.amplitude_m)
        ):
            self.rejected += 1
            return False
        self._f.append(float(estimate.frequency_hz))
        self._a.append(float(estimate.amplitude_m))
        return True

    def curve(self) -> CharacteristicCurve:
        f = np.asarray(self._f)
        a = np.asarray(self._a)
        if f.size == 0:
            return CharacteristicCurve(np.empty(0), np.empty(0), np.empty(0, dtype=int))
        _, inverse, counts = np.unique(
            np.floor(f / self._bin_hz).astype(np.int64), return_inverse=True, return_counts=True
        )
        mean_f = np.bincount(inverse, weights=f) / counts
        mean_a = np.bincount(inverse, weights=a) / counts
        return CharacteristicCurve(2.0 * math.pi * mean_f, mean_a, counts)


def characteristic_of(
    estimates: Iterable[VibrationEstimate], bin_hz: float = 0.1, min_snr: float = 0.0
) -> CharacteristicCurve:
    """The characteristic of a whole record of a ramp-down, from its windows' estimates (every
    window is a point; :func:`~conveyor_twin.analysis.spectrum.sliding_analysis` gives them)."""
    characteristic = Characteristic(bin_hz, min_snr)
    for estimate in estimates:
        characteristic.add(estimate)
    return characteristic.curve()
