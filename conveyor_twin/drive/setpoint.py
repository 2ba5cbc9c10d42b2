"""A frequency reference as the drive takes it (ROS-free): what is refused, and the answer to one
that is taken. Every path a reference comes in by (ROS topic, scenario, Modbus after its own map
checks) ends in :meth:`Vfd.set_reference <conveyor_twin.drive.vfd.Vfd.set_reference>`, which
applies these rules.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from conveyor_twin.errors import ConveyorTwinError


class SetpointError(ConveyorTwinError, ValueError):
    """A frequency reference was refused (not a finite number >= 0); ``value`` is what was sent."""

    def __init__(self, message: str, value: Any):
        super().__init__(message)
        self.value = value


@dataclass(frozen=True)
class SetpointResult:
    """An accepted reference; ``clamped`` says it is above the maximum, so the drive runs at
    ``reference_hz`` = max_frequency_hz instead."""

    requested_hz: float
    reference_hz: float
    clamped: bool


def checked_reference_hz(value: Any, keeping_hz: float) -> float:
    """``value`` as a frequency reference in Hz, or :class:`SetpointError` naming it and the
    reference ``keeping_hz`` that stays."""
    keep = f"keeping {keeping_hz:g} Hz"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SetpointError(f"frequency setpoint {value!r} refused: not a number; {keep}", value)
    if not math.isfinite(value):
        raise SetpointError(f"frequency setpoint {value!r} Hz refused: not finite; {keep}", value)
    if value < 0.0:
        raise SetpointError(
            f"frequency setpoint {value!r} Hz refused: negative (the drive does not reverse); "
            f"{keep}",
            value,
        )
    return abs(float(value))  # abs: -0.0 is a valid zero
