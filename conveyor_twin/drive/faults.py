"""The drive's faults: what can trip it, the active fault and its memory of the last ones.

ROS-free. :class:`FaultLog` only records; deciding when to trip (supervision) and what a trip
does to the output (coast) is the state machine's, in ``drive/vfd.py``.
"""

from __future__ import annotations

import collections
import enum

#: how many faults the drive remembers (newest first)
FAULT_HISTORY_LENGTH = 4


class Fault(str, enum.Enum):
    MOTOR_STALLED = "motor stalled"
    SETPOINT_TIMEOUT = "setpoint timeout"
    COMMUNICATION_TIMEOUT = "communication timeout"


class FaultLog:
    """The active fault with its detail, the last FAULT_HISTORY_LENGTH faults and their count."""

    def __init__(self):
        self.active: Fault | None = None
        self.detail = ""
        self._history: collections.deque[Fault] = collections.deque(maxlen=FAULT_HISTORY_LENGTH)
        self.count = 0

    def record(self, fault: Fault, detail: str) -> None:
        self.active = fault
        self.detail = detail
        self._history.appendleft(fault)
        self.count += 1

    def clear(self) -> Fault | None:
        """End the active fault (the history and the count keep it); returns it."""
        cleared = self.active
        self.active = None
        self.detail = ""
        return cleared

    @property
    def history(self) -> tuple[Fault, ...]:
        """Newest first; a reset does not clear it."""
        return tuple(self._history)
