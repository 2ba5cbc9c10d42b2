"""The variable-frequency drive that feeds both vibrator motors (ROS-free).

The drive turns a frequency reference (Hz) into an output frequency that follows it along the
acceleration / deceleration ramps, within [min_frequency_hz, max_frequency_hz] while running, and
never dwells inside a skip band. The motors see it as the synchronous speed
``w_ss = 2*pi*f/pole_pairs`` and, for V/f operation, the break-down speed
``w_ut = (1 - breakdown_slip) * w_ss`` (the two inputs of the Kloss motor model, SPEC section 2).

Everything advances only in :meth:`Vfd.step`, so the drive is deterministic and ramp times can be
checked to the step. One module for one state machine: the ramps, the supervision, the faults and
their history and counters all change the same few fields.
"""

from __future__ import annotations

import collections
import dataclasses
import enum
import math
from dataclasses import dataclass
from typing import Any, Mapping

from conveyor_twin.errors import ConfigError, ConveyorTwinError
from conveyor_twin.params.drive import VFD_PARAMS
from conveyor_twin.params.spec import validate, validate_value

_SPECS = {s.name: s for s in VFD_PARAMS}
#: how many faults the drive remembers (newest first)
FAULT_HISTORY_LENGTH = 4


class SetpointError(ConveyorTwinError, ValueError):
    """A frequency reference was refused (not a finite number >= 0); ``value`` is what was sent."""

    def __init__(self, message: str, value: Any):
        super().__init__(message)
        self.value = value


class DriveState(str, enum.Enum):
    STOPPED = "stopped"
    ACCELERATING = "accelerating"
    AT_REFERENCE = "at_reference"
    DECELERATING = "decelerating"
    FAULT = "fault"


class Fault(str, enum.Enum):
    MOTOR_STALLED = "motor stalled"
    SETPOINT_TIMEOUT = "setpoint timeout"
    COMMUNICATION_TIMEOUT = "communication timeout"


@dataclass(frozen=True)
class Outcome:
    """Answer to a command (start, stop, reset_fault): whether it was done, and why (not)."""

    success: bool
    message: str


@dataclass(frozen=True)
class SetpointResult:
    """An accepted reference; ``clamped`` says it is above the maximum, so the drive runs at
    ``reference_hz`` = max_frequency_hz instead."""

    requested_hz: float
    reference_hz: float
    clamped: bool


def _spec_default(name: str):
    default = _SPECS[name].default
    return (
        dataclasses.field(default=tuple(default))
        if isinstance(default, list)
        else dataclasses.field(default=default)
    )


@dataclass(frozen=True)
class VfdConfig:
    """The drive's settings; the names, meanings and ranges are those of
    ``params.drive.VFD_PARAMS``."""

    max_frequency_hz: float = _spec_default("max_frequency_hz")
    min_frequency_hz: float = _spec_default("min_frequency_hz")
    accel_time_s: float = _spec_default("accel_time_s")
    decel_time_s: float = _spec_default("decel_time_s")
    skip_bands_hz: tuple[float, ...] = _spec_default("skip_bands_hz")
    pole_pairs: int = _spec_default("pole_pairs")
    breakdown_slip: float = _spec_default("breakdown_slip")
    stall_trip_time_s: float = _spec_default("stall_trip_time_s")
    setpoint_timeout_s: float = _spec_default("setpoint_timeout_s")
    speed_timeout_s: float = _spec_default("speed_timeout_s")

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = validate_value(_SPECS[f.name], getattr(self, f.name))
            if isinstance(value, list):
                object.__setattr__(self, f.name, tuple(value))
        if self.min_frequency_hz >= self.max_frequency_hz:
            raise ConfigError(
                f"min_frequency_hz = {self.min_frequency_hz!r} must be below "
                f"max_frequency_hz = {self.max_frequency_hz!r}"
            )
        flat = self.skip_bands_hz
        if len(flat) % 2:
            raise ConfigError(
                f"parameter 'skip_bands_hz' = {list(flat)!r} must hold pairs [lo1, hi1, lo2, hi2, "
                "...]"
            )
        bands = sorted(zip(flat[0::2], flat[1::2]))
        for lo, hi in bands:
            if not lo < hi:
                raise ConfigError(
                    f"skip band [{lo!r}, {hi!r}] Hz: the lower edge must be below the upper edge"
                )
            for name in ("min_frequency_hz", "max_frequency_hz"):
                # The clamp would otherwise park the output inside the band.
                if lo < getattr(self, name) < hi:
                    raise ConfigError(
                        f"skip band [{lo!r}, {hi!r}] Hz contains {name} = {getattr(self, name)!r}"
                    )
        for (lo1, hi1), (lo2, hi2) in zip(bands, bands[1:]):
            if lo2 <= hi1:
                raise ConfigError(
                    f"skip bands [{lo1!r}, {hi1!r}] and [{lo2!r}, {hi2!r}] Hz overlap or touch; "
                    "merge them into one"
                )

    @classmethod
    def from_params(cls, values: Mapping[str, Any]) -> "VfdConfig":
        """From a node's parameter values (unrelated keys such as update_rate_hz are ignored)."""
        mine = {k: v for k, v in values.items() if k in _SPECS}
        return cls(**validate(VFD_PARAMS, mine))

    @property
    def bands(self) -> tuple[tuple[float, float], ...]:
        return tuple(sorted(zip(self.skip_bands_hz[0::2], self.skip_bands_hz[1::2])))

    def skip_band_containing(self, frequency_hz: float) -> tuple[float, float] | None:
        """The skip band strictly containing ``frequency_hz`` (its edges are allowed), if any."""
        return next(((lo, hi) for lo, hi in self.bands if lo < frequency_hz < hi), None)

    @property
    def accel_rate_hz_s(self) -> float:
        return self.max_frequency_hz / self.accel_time_s

    @property
    def decel_rate_hz_s(self) -> float:
        return self.max_frequency_hz / self.decel_time_s


class Vfd:
    """One drive. Commands (start, stop, reset_fault, set_reference, measure_speed) act at once;
    the output changes only in :meth:`step`."""

    def __init__(self, config: VfdConfig | None = None):
        self.config = config if config is not None else VfdConfig()
        self._reference_hz = 0.0
        self._output_hz = 0.0
        self._run = False
        self._fault: Fault | None = None
        self._fault_detail = ""
        self._direction = (
            0  # sign of the last output change: which side a skip band was entered from
        )
        self._since_setpoint_s = 0.0
        self._speed_rad_s: float | None = None
        self._speed_age_s = 0.0
        self._slip_high_s = 0.0
        self._fault_history: collections.deque[Fault] = collections.deque(
            maxlen=FAULT_HISTORY_LENGTH
        )
        self._fault_count = 0
        self._start_count = 0
        self._run_time_s = 0.0

    # --- commands -------------------------------------------------------------------------------
    def reconfigure(self, **changes: Any) -> None:
        """Change settings while running; the whole new combination is validated first."""
        self.config = dataclasses.replace(self.config, **changes)

    def set_reference(self, value: Any) -> SetpointResult:
        """Take a new frequency reference (Hz). Raises :class:`SetpointError` and keeps the last
        one if ``value`` is not a finite number >= 0; a value above the maximum is clamped and says
        so."""
        keep = f"keeping {self._reference_hz:g} Hz"
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SetpointError(
                f"frequency setpoint {value!r} refused: not a number; {keep}", value
            )
        if not math.isfinite(value):
            raise SetpointError(
                f"frequency setpoint {value!r} Hz refused: not finite; {keep}", value
            )
        if value < 0.0:
            raise SetpointError(
                f"frequency setpoint {value!r} Hz refused: negative (the drive does not reverse); "
                f"{keep}",
                value,
            )
        requested = abs(float(value))  # abs: -0.0 is a valid zero
        # Kept as requested and limited where it is used, so a later rise of max_frequency_hz
        # applies.
        self._reference_hz = requested
        self._since_setpoint_s = 0.0
        reference = min(requested, self.config.max_frequency_hz)
        return SetpointResult(requested, reference, reference < requested)

    def start(self) -> Outcome:
        if self._fault is not None:
            return Outcome(
                False,
                f"cannot start: fault '{self._fault.value}' is active; call reset_fault first",
            )
        if self._run:
            return Outcome(True, "already running")
        self._run = True
        self._start_count += 1
        self._since_setpoint_s = (
            0.0  # the watchdog counts from the start, not from a latched old setpoint
        )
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
        if self._fault is not None:
            return Outcome(
                True, f"fault '{self._fault.value}' is active; the output is already off"
            )
        if not self._run:
            return Outcome(
                True, "already stopped" if self._output_hz == 0.0 else "already ramping to stop"
            )
        self._run = False
        return Outcome(True, f"ramping to stop from {self._output_hz:g} Hz")

    def reset_fault(self) -> Outcome:
        if self._fault is None:
            return Outcome(True, "no fault to reset")
        if self._fault is Fault.SETPOINT_TIMEOUT and self._watchdog_expired():
            return Outcome(
                False,
                f"cannot reset '{self._fault.value}': still no setpoint for "
                f"{self._since_setpoint_s:.3g} s (timeout {self.config.setpoint_timeout_s:g} s); "
                "publish a frequency setpoint first",
            )
        # A stall is gone once the output is off, which a fault guarantees.
        cleared = self._fault
        self._fault = None
        self._fault_detail = ""
        return Outcome(True, f"fault '{cleared.value}' reset; drive stopped, call start to run")

    def trip(self, fault: Fault, detail: str) -> None:
        """Trip on a fault found outside the drive core (a fieldbus watchdog); a fault already
        active is kept, as the first fault is the one that explains the stop."""
        if self._fault is None:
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
        if self._fault is None:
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
        self._fault = fault
        self._fault_detail = detail
        self._fault_history.appendleft(fault)
        self._fault_count += 1
        self._run = False
        self._output_hz = 0.0
        self._direction = 0
        self._slip_high_s = 0.0

    # --- read-outs ------------------------------------------------------------------------------
    @property
    def effective_reference_hz(self) -> float:
        """What the output ramps to now: the reference clamped to the limits and kept out of skip
        bands."""
        if self._fault is not None or not self._run:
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
        if not self._run or self._fault is not None:
            return False
        return self.config.skip_band_containing(self._limited_reference_hz()) is not None

    def _limited_reference_hz(self) -> float:
        c = self.config
        return min(max(self._reference_hz, c.min_frequency_hz), c.max_frequency_hz)

    @property
    def state(self) -> DriveState:
        if self._fault is not None:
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
        return self._fault

    @property
    def fault_detail(self) -> str:
        return self._fault_detail

    @property
    def fault_history(self) -> tuple[Fault, ...]:
        """The last FAULT_HISTORY_LENGTH faults, newest first (a reset does not clear them)."""
        return tuple(self._fault_history)

    @property
    def fault_count(self) -> int:
        """Faults since the drive was created."""
        return self._fault_count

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
