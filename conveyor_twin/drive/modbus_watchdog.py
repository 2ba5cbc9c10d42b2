"""The Modbus communication watchdog: what a drive does when its fieldbus master falls silent.

ROS-free. While the drive runs on a Modbus run command and no request (from any client) has
arrived for ``timeout_s`` of wall-clock time (a cable break, a PLC in STOP), it either ramps the
drive to stop or trips the fault 'communication timeout' (fault code 3). A run started elsewhere
(ROS) is not watched: its master is not on the fieldbus.
"""

from __future__ import annotations

from typing import Callable

from conveyor_twin.drive.modbus_registers import DriveRegisters
from conveyor_twin.drive.shared_vfd import SharedVfd
from conveyor_twin.drive.faults import Fault
from conveyor_twin.params.drive import MODBUS_PARAMS

#: ramp_to_stop, fault
ACTIONS = next(s.choices for s in MODBUS_PARAMS if s.name == "modbus_timeout_action")


class CommunicationWatchdog:
    def __init__(
        self,
        vfd: SharedVfd,
        registers: DriveRegisters,
        timeout_s: float,
        action: str,
        clock: Callable[[], float],
    ):
        if action not in ACTIONS:
            raise ValueError(f"watchdog action {action!r}: allowed {', '.join(ACTIONS)}")
        self._vfd = vfd
        self._registers = registers
        self.timeout_s = timeout_s
        self.action = action
        self._clock = clock

    def poll(self) -> str | None:
        """Act if the timeout has run out; the one-line account of what was done, else None."""
        if self.timeout_s <= 0.0:
            return None
        with self._vfd.lock:
            silent_s = self._clock() - self._registers.last_request_s
            if not self._registers.modbus_in_control or silent_s <= self.timeout_s:
                return None
            why = (
                f"no Modbus request for {silent_s:.2f} s (modbus_timeout_s {self.timeout_s:g}) "
                "while running on a Modbus run command"
            )
            if self.action == "fault":
                self._vfd.trip(Fault.COMMUNICATION_TIMEOUT, why)
                return (
                    f"fault '{Fault.COMMUNICATION_TIMEOUT.value}': {why}; output off (motors "
                    "coast), reset with control word bit 1 or drive/reset_fault"
                )
            self._vfd.stop()
            return f"{why}: ramping to stop"
