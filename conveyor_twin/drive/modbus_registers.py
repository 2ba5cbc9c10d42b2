"""The register map over one drive: reads and writes of register tables in 16-bit words.

ROS-free and protocol-free: :class:`DriveRegisters` answers a request from the drive's state, or
raises :class:`~conveyor_twin.drive.modbus_map.ModbusRefusal` (exception 2 or 3) for one the drive
refuses; ``modbus_server`` puts it on TCP with pymodbus.

Control word edges: the run bit starts the drive on 0 -> 1 and ramps it to stop on 1 -> 0, the
fault-reset bit acts on 0 -> 1; rewriting the same word (a PLC writes it cyclically) changes
nothing. So a drive stopped from elsewhere (ROS, a fault, the watchdog) restarts only on a new run
edge, never on its own.
"""

from __future__ import annotations

import math
import time
from typing import Callable, NoReturn, Sequence

from conveyor_twin.drive.faults import FAULT_HISTORY_LENGTH
from conveyor_twin.drive.modbus_map import (
    FREQUENCY_REFERENCE,
    HOLDING_REGISTERS,
    ILLEGAL_DATA_ADDRESS,
    ILLEGAL_DATA_VALUE,
    INPUT_REGISTER_COUNT,
    INPUT_REGISTERS,
    Control,
    ModbusRefusal,
    Status,
    Table,
    decode_signed,
    encode,
    fault_code,
    kloss_torque_ratio,
)
from conveyor_twin.drive.shared_vfd import SharedVfd
from conveyor_twin.drive.vfd import DriveState, Outcome


def _span(table: Table, address: int, count: int, size: int) -> str:
    last = f"-{address + count - 1}" if count > 1 else ""
    where = f"{table.value} {address}{last}"
    return f"{where} outside the map (0-{size - 1})"


def _no_table(what: str, table: Table, address: int) -> str:
    return (
        f"{what} {table.value} {address}: the drive has none "
        "(its map is in holding and input registers)"
    )


class DriveRegisters:
    """The map over one drive, for any number of clients (the caller serialises requests).

    ``timeout_s`` is only shown (input register 15); :mod:`modbus_watchdog` acts on it. ``clock``
    stamps the last request (wall clock: the communication runs in real time).
    """

    def __init__(
        self, vfd: SharedVfd, timeout_s: float = 0.0, clock: Callable[[], float] = time.monotonic
    ):
        self._vfd = vfd
        self._timeout_s = timeout_s
        self._clock = clock
        self._control = 0
        # the drive's start count of the run Modbus commanded
        self._modbus_start: int | None = None
        self._vibrator_speeds = (0.0, 0.0)
        self.last_request_s = clock()
        self.requests = 0
        self.refused = 0

    # --- the drive side -------------------------------------------------------------------------
    def measure_vibrator_speeds(self, speed_1_rad_s: float, speed_2_rad_s: float) -> None:
        """The last measured speed magnitudes of both vibrators (rad/s), for input registers
        3, 4, 7, 8."""
        speeds = (abs(speed_1_rad_s), abs(speed_2_rad_s))
        if all(math.isfinite(s) for s in speeds):
            self._vibrator_speeds = speeds

    @property
    def modbus_in_control(self) -> bool:
        """The drive is running on the run command of a Modbus client (a later start elsewhere,
        or any stop, ends it)."""
        with self._vfd.lock:
            return (
                self._modbus_start is not None
                and self._vfd.running
                and self._vfd.start_count == self._modbus_start
            )

    # --- requests -------------------------------------------------------------------------------
    def read(self, table: Table, address: int, count: int) -> list[int]:
        """``count`` words from ``address`` of ``table``."""
        words = self._table(table, address, count)
        return words[address : address + count]

    def write(self, table: Table, address: int, words: Sequence[int]) -> list[Outcome]:
        """Write holding registers: all words are checked before any takes effect. Returns what
        the drive did (a refused run command is an Outcome with success False, not an exception:
        the write itself was valid)."""
        self._count_request()
        if table is not Table.HOLDING:
            self._refuse(ILLEGAL_DATA_ADDRESS, _no_table("write to", table, address))
        if address < 0 or not words or address + len(words) > len(HOLDING_REGISTERS):
            self._refuse(
                ILLEGAL_DATA_ADDRESS,
                "write of " + _span(table, address, len(words), len(HOLDING_REGISTERS)),
            )
        new = dict(zip(range(address, address + len(words)), words))
        with self._vfd.lock:
            reference_hz = self._check_reference(new[1]) if 1 in new else None
            control = self._check_control(new[0]) if 0 in new else None
            outcomes = []
            # The reference first: a word pair (run, reference) starts at the new reference.
            if reference_hz is not None:
                self._vfd.set_reference(reference_hz)
            if control is not None:
                outcomes = self._apply_control(control)
        return outcomes

    # --- internals ------------------------------------------------------------------------------
    def _count_request(self) -> None:
        self.requests += 1
        self.last_request_s = self._clock()

    def count_protocol_refusal(self) -> None:
        """A request the protocol layer answered with an exception before the map saw it."""
        self._count_request()
        self.refused += 1

    def _refuse(self, code: int, message: str) -> NoReturn:
        self.refused += 1
        raise ModbusRefusal(code, message)

    def _table(self, table: Table, address: int, count: int) -> list[int]:
        self._count_request()
        if table is Table.HOLDING:
            size = len(HOLDING_REGISTERS)
        elif table is Table.INPUT:
            size = INPUT_REGISTER_COUNT
        else:
            self._refuse(ILLEGAL_DATA_ADDRESS, _no_table("read of", table, address))
        if address < 0 or count < 1 or address + count > size:
            self._refuse(ILLEGAL_DATA_ADDRESS, "read of " + _span(table, address, count, size))
        with self._vfd.lock:
            if table is Table.HOLDING:
                return [self._control, *encode(FREQUENCY_REFERENCE, self._vfd.reference_hz)]
            return self._input_words()

    def _check_reference(self, word: int) -> float:
        hz = decode_signed(word) / FREQUENCY_REFERENCE.scale
        keep = f"keeping {self._vfd.reference_hz:.2f} Hz"
        if hz < 0.0:
            self._refuse(
                ILLEGAL_DATA_VALUE,
                f"frequency reference {word} = {hz:.2f} Hz refused: "
                f"negative (the drive does not reverse); {keep}",
            )
        maximum = self._vfd.config.max_frequency_hz
        if hz > maximum:
            self._refuse(
                ILLEGAL_DATA_VALUE,
                f"frequency reference {word} = {hz:.2f} Hz refused: "
                f"above max_frequency_hz {maximum:g} Hz; {keep}",
            )
        return hz

    def _check_control(self, word: int) -> int:
        reserved = word & ~int(Control.RUN | Control.FAULT_RESET)
        if reserved:
            self._refuse(
                ILLEGAL_DATA_VALUE,
                f"control word 0x{word:04x} refused: reserved bits 0x{reserved:04x} set "
                f"(only bit 0 run and bit 1 fault reset); keeping 0x{self._control:04x}",
            )
        return word

    def _apply_control(self, word: int) -> list[Outcome]:
        rising, falling = word & ~self._control, self._control & ~word
        self._control = word
        outcomes = []
        # Reset before run: one write of both bits clears a fault and starts.
        if rising & Control.FAULT_RESET:
            outcomes.append(self._named("reset_fault", self._vfd.reset_fault()))
        if rising & Control.RUN:
            outcome = self._vfd.start()
            if outcome.success and self._vfd.running:
                self._modbus_start = self._vfd.start_count
            outcomes.append(self._named("start", outcome))
        if falling & Control.RUN:
            outcomes.append(self._named("stop", self._vfd.stop()))
            self._modbus_start = None
        return outcomes

    @staticmethod
    def _named(command: str, outcome: Outcome) -> Outcome:
        return Outcome(outcome.success, f"{command}: {outcome.message}")

    def _status_word(self) -> int:
        v = self._vfd
        state = v.state
        status = Status(0)
        if v.fault is None:
            status |= Status.READY
        if state not in (DriveState.STOPPED, DriveState.FAULT):
            status |= Status.RUNNING
        if v.running and state is DriveState.AT_REFERENCE:
            status |= Status.AT_REFERENCE
        if state is DriveState.FAULT:
            status |= Status.FAULT
        if state in (DriveState.ACCELERATING, DriveState.DECELERATING):
            status |= Status.RAMPING
        if v.held_at_skip_band:
            status |= Status.SKIP_BAND_HOLD
        if self.modbus_in_control:
            status |= Status.MODBUS_CONTROL
        if v.measured_speed_rad_s is not None:
            status |= Status.SPEED_VALID
        return int(status)

    def _input_words(self) -> list[int]:
        v = self._vfd
        c = v.config
        fresh = v.measured_speed_rad_s is not None
        speeds = self._vibrator_speeds if fresh else (0.0, 0.0)
        w_ss = v.synchronous_speed_rad_s
        torques = [kloss_torque_ratio(w_ss, s, c.breakdown_slip) if fresh else 0.0 for s in speeds]
        history = [fault_code(f) for f in v.fault_history]
        history += [0] * (FAULT_HISTORY_LENGTH - len(history))
        values = [
            self._status_word(),
            v.output_frequency_hz,
            fault_code(v.fault),
            *speeds,
            w_ss,
            v.effective_reference_hz,
            *torques,
            c.max_frequency_hz,
            c.min_frequency_hz,
            c.accel_time_s,
            c.decel_time_s,
            c.pole_pairs,
            c.breakdown_slip,
            self._timeout_s,
            v.fault_count,
            *history,
            v.start_count,
            v.run_time_s,
            self.requests,
            self.refused,
        ]
        words: list[int] = []
        for register, value in zip(INPUT_REGISTERS, values, strict=True):
            words += encode(register, value)
        return words
