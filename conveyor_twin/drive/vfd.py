"""The variable-frequency drive that feeds both vibrator motors (ROS-free).

The drive turns a frequency reference (Hz) into an output frequency that follows it along the
acceleration / deceleration ramps, within [min_frequency_hz, max_frequency_hz] while running, and
never dwells inside a skip band. The motors see it as the synchronous speed
``w_ss = 2*pi*f/pole_pairs`` and, for V/f operation, the break-down speed
``w_ut = (1 - breakdown_slip) * w_ss`` (the two inputs of the Kloss motor model, SPEC section 2).

Everything advances only in :meth:`Vfd.step`, so the drive is deterministic and ramp times can be
checked to the step. This module is the state machine: commands, ramps, supervision and what a
trip does. Its settings are in ``vfd_config.py``, the faults and their memory in ``faults.py``,
the rules for a reference in ``setpoint.py``.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass
from typing import Any

from conveyor_twin.drive.faults import Fault, FaultLog
from conveyor_twin.drive.setpoint import SetpointResult, checked_reference_hz
from conveyor_twin.drive.vfd_config import VfdConfig
from conveyor_twin.errors import ConfigError


class DriveState(str, enum.Enum):
    STOPPED = "stopped"
    ACCELERATING = "accelerating"
    AT_REFERENCE = "at_reference"
    DECELERATING = "decelerating"
    FAULT = "fault"


@dataclass(frozen=True)
class Outcome:
    """Answer to a command (start, stop, reset_fault): whether it was done, and why (not)."""

    success: bool
    message: str


class Vfd:
    """One drive. Commands (start, stop, reset_fault, set_reference, measure_speed) act at once;
    the output changes only in :meth:`step`."""

    def __init__(self, config: VfdConfig | None = None):
        self.config = config if config is not None else VfdConfig()
        self._reference_hz = 0.0
        self._output_hz = 0.0
        self._run = False
        self._faults = FaultLog()
        # sign of the last output change: which side a skip band was entered from
        self._direction = 0
        self._since_setpoint_s = 0.0
        self._speed_rad_s: float | None = None
        self._speed_age_s = 0.0
        self._slip_high_s = 0.0
        self._start_count = 0
        self._run_time_s = 0.0

    # --- commands -------------------------------------------------------------------------------
    def reconfigure(self, **changes: Any) -> None:
        """Change settings while running; the whole new combination is validated first."""
        self.config = dataclasses.replace(self.config, **changes)

    def set_reference(self, value: Any) -> SetpointResult:
        """Take a new frequency reference (Hz). Raises ``SetpointError`` and keeps the last one if
        ``value`` is not a finite number >= 0; a value above the maximum is clamped and says so."""
        requested = checked_reference_hz(value, self._reference_hz)
        # Kept as requested and limited where it is used, so a later rise of max_frequency_hz
        # applies.
        self._reference_hz = requested
        self._since_setpoint_s = 0.0
        reference = min(requested, self.config.max_frequency_hz)
        return SetpointResult(requested, reference, reference < requested)

    def start(self) -> Outcome:
        if self.fault is not None:
            return Outcome(
                False,
                f"cannot start: fault '{self.fault.value}' is active; call reset_fault first",
            )
        if self._run:
            return Outcome(True, "already running")
        self._run = True
        self._start_count += 1
        # the watchdog counts from the start, not from a latched old setpoint
        self._since_setpoint_s = 0.0
        self._slip_high_s = 0.0
        return Outcome(True, f"running, reference {self._reference_hz:g} Hz")

    def start_at(self, frequency_hz: float) -> Outcome:
        """Run at ``frequency_hz`` from now on, as if the output had ramped there (a
        presynchronised start of the twin). Raises ConfigError for a frequency the drive could not
        hold."""
        c = self.config
        if not (
            isinstance(frequency_hz, (int, float))
            and math.isfinite(frequency_hz)
            and c.min_frequency_hz <= frequency_hz <= c.max_frequency_hz
        ):
            raise ConfigError(
                f"start frequency {frequency_hz!r} Hz is not allowed; allowed: "
                f"{c.min_frequency_hz:g} to {c.max_frequency_hz:g} Hz"
            )
        band = c.skip_band_containing(frequency_hz)
        if band is not None:
            raise ConfigError(
                f"start frequency {frequency_hz:g} Hz lies in the skip band "
                f"[{band[0]:g}, {band[1]:g}] Hz; allowed: outside the skip bands"
            )
        outcome = self.start()
        if not outcome.success:
            return outcome
        self.set_reference(float(frequency_hz))
        self._output_hz = float(frequency_hz)
        return Outcome(True, f"running at {self._output_hz:g} Hz")

    def stop(self) -> Outcome:
        if self.fault is not None:
            return Outcome(
                True, f"fault '{self.fault.value}' is active; the output is already off"
            )
        if not self._run:
            return Outcome(
                True, "already stopped" if self._output_hz == 0.0 else "already ramping to stop"
            )
        self._run = False
        return Outcome(True, f"ramping to stop from {self._output_hz:g} Hz")

    def reset_fault(self) -> Outcome:
        if self.fault is None:
            return Outcome(True, "no fault to reset")
        if self.fault is Fault.SETPOINT_TIMEOUT and self._watchdog_expired():
            return Outcome(
                False,
                f"cannot reset '{self.fault.value}': still no setpoint for "
                f"{self._since_setpoint_s:.3g} s (timeout {self.config.setpoint_timeout_s:g} s); "
                "publish a frequency setpoint first",
            )
        # A stall is gone once the output is off, which a fault guarantees.
        cleared = self._faults.clear()
        return Outcome(True, f"fault '{cleared.value}' reset; drive stopped, call start to run")

    def trip(self, fault: Fault, detail: str) -> None:
        """Trip on a fault found outside the drive core (a fieldbus watchdog); a fault already
        active is kept, as the first fault is the one that explains the stop."""
        if self.fault is None:
            self._trip(fault, detail)

    def measure_speed(self, speed_rad_s: float) -> bool:
        """The measured vibrator speed magnitude (rad/s) for stall supervision; non-finite values
        are ignored."""
        if (
            isinstance(speed_rad_s, bool)
            or not isinstance(speed_rad_s, (int, float))
            or not math.isfinite(speed_rad_s)
        ):
            return False
        self._speed_rad_s = abs(float(speed_rad_s))
        self._speed_age_s = 0.0
        return True

    # --- time -----------------------------------------------------------------------------------
    def step(self, dt: float) -> None:
        """Advance the drive by ``dt`` seconds (>= 0)."""
        if not (math.isfinite(dt) and dt >= 0.0):
            raise ValueError(f"step dt = {dt!r} s must be finite and >= 0")
        self._since_setpoint_s += dt
        if self._output_hz > 0.0:
            self._run_time_s += dt
        if self.fault is None:
            self._ramp(dt)
            self._supervise(dt)
        self._speed_age_s += dt

    def _ramp(self, dt: float) -> None:
        target = self.effective_reference_hz
        f = self._output_hz
        if f < target:
            f = min(f + self.config.accel_rate_hz_s * dt, target)
        elif f > target:
            f = max(f - self.config.decel_rate_hz_s * dt, target)
        if f != self._output_hz:
            self._direction = 1 if f > self._output_hz else -1
        self._output_hz = f

    def _supervise(self, dt: float) -> None:
        c = self.config
        if self._run and self._watchdog_expired():
            self._trip(
                Fault.SETPOINT_TIMEOUT,
                f"no valid frequency setpoint for {self._since_setpoint_s:.3g} s "
                f"(setpoint_timeout_s {c.setpoint_timeout_s:g})",
            )
            return
        slip = self.slip
        if (
            c.stall_trip_time_s > 0.0
            and self._output_hz > c.min_frequency_hz
            and slip is not None
            and slip > c.breakdown_slip
        ):
            self._slip_high_s += dt
            if self._slip_high_s >= c.stall_trip_time_s:
                self._trip(
                    Fault.MOTOR_STALLED,
                    f"slip {slip:.3f} above breakdown_slip {c.breakdown_slip:g} for "
                    f"{self._slip_high_s:.3g} s at {self._output_hz:g} Hz (speed "
                    f"{self._speed_rad_s:.4g} rad/s, synchronous "
                    f"{self.synchronous_speed_rad_s:.4g} rad/s)",
                )
        else:
            self._slip_high_s = 0.0

    def _watchdog_expired(self) -> bool:
        timeout = self.config.setpoint_timeout_s
        return timeout > 0.0 and self._since_setpoint_s > timeout

    def _trip(self, fault: Fault, detail: str) -> None:
        # Coast: the output is switched off at once, the motors are no longer driven.
        self._faults.record(fault, detail)
        self._run = False
        self._output_hz = 0.0
        self._direction = 0
        self._slip_high_s = 0.0

    # --- read-outs ------------------------------------------------------------------------------
    @property
    def effective_reference_hz(self) -> float:
        """What the output ramps to now: the reference clamped to the limits and kept out of skip
        bands."""
        if self.fault is not None or not self._run:
            return 0.0
        r = self._limited_reference_hz()
        band = self.config.skip_band_containing(r)
        if band is None:
            return r
        lo, hi = band
        f = self._output_hz
        if f <= lo:
            return lo
        if f >= hi:
            return hi
        # Already crossing: finish the crossing rather than turn back inside the band.
        return hi if self._direction > 0 else lo

    @property
    def held_at_skip_band(self) -> bool:
        """The reference lies inside a skip band, so the output is held at one of its edges."""
        if not self._run or self.fault is not None:
            return False
        return self.config.skip_band_containing(self._limited_reference_hz()) is not None

    def _limited_reference_hz(self) -> float:
        c = self.config
        return min(max(self._reference_hz, c.min_frequency_hz), c.max_frequency_hz)

    @property
    def state(self) -> DriveState:
        if self.fault is not None:
            return DriveState.FAULT
        if not self._run and self._output_hz == 0.0:
            return DriveState.STOPPED
        target = self.effective_reference_hz
        if self._output_hz < target:
            return DriveState.ACCELERATING
        if self._output_hz > target:
            return DriveState.DECELERATING
        return DriveState.AT_REFERENCE

    @property
    def running(self) -> bool:
        """A run command is active (the output may still be ramping up)."""
        return self._run

    @property
    def fault(self) -> Fault | None:
        return self._faults.active

    @property
    def fault_detail(self) -> str:
        return self._faults.detail

    @property
    def fault_history(self) -> tuple[Fault, ...]:
        """The last FAULT_HISTORY_LENGTH faults, newest first (a reset does not clear them)."""
        return self._faults.history

    @property
    def fault_count(self) -> int:
        """Faults since the drive was created."""
        return self._faults.count

    @property
    def start_count(self) -> int:
        """Run commands that started the drive (a start while running is not counted)."""
        return self._start_count

    @property
    def run_time_s(self) -> float:
        """Drive time (the node clock) with the output on."""
        return self._run_time_s

    @property
    def reference_hz(self) -> float:
        """The last accepted reference as requested (before the limits and skip bands)."""
        return self._reference_hz

    @property
    def output_frequency_hz(self) -> float:
        return self._output_hz

    @property
    def synchronous_speed_rad_s(self) -> float:
        return 2.0 * math.pi * self._output_hz / self.config.pole_pairs

    @property
    def breakdown_speed_rad_s(self) -> float:
        return (1.0 - self.config.breakdown_slip) * self.synchronous_speed_rad_s

    @property
    def measured_speed_rad_s(self) -> float | None:
        """The last measured speed, or None if there is none younger than speed_timeout_s."""
        if self._speed_rad_s is None or self._speed_age_s > self.config.speed_timeout_s:
            return None
        return self._speed_rad_s

    @property
    def slip(self) -> float | None:
        """(w_ss - speed) / w_ss, or None without output or a fresh speed measurement."""
        w_ss = self.synchronous_speed_rad_s
        speed = self.measured_speed_rad_s
        if w_ss <= 0.0 or speed is None:
            return None
        return (w_ss - speed) / w_ss
