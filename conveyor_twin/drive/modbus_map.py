"""The drive's Modbus register map: what each register means, its scaling, and what is refused.

ROS-free and protocol-free: :class:`DriveRegisters` answers reads and writes of register tables in
terms of 16-bit words and raises :class:`ModbusRefusal` (exception 2 or 3) for a request the drive
refuses; ``modbus_server`` puts it on TCP with pymodbus. docs/modbus.md is the manual of this map
(a test compares its tables with the declarations here).

Control word edges: the run bit starts the drive on 0 -> 1 and ramps it to stop on 1 -> 0, the
fault-reset bit acts on 0 -> 1; rewriting the same word (a PLC writes it cyclically) changes
nothing. So a drive stopped from elsewhere (ROS, a fault, the watchdog) restarts only on a new run
edge, never on its own.
"""

from __future__ import annotations

import enum
import math
import time
from dataclasses import dataclass
from typing import Callable, NoReturn, Sequence

from conveyor_twin.drive.shared_vfd import SharedVfd
from conveyor_twin.drive.faults import FAULT_HISTORY_LENGTH, Fault
from conveyor_twin.drive.vfd import DriveState, Outcome
from conveyor_twin.errors import ConveyorTwinError

ILLEGAL_DATA_ADDRESS = 2
ILLEGAL_DATA_VALUE = 3


class ModbusRefusal(ConveyorTwinError):
    """A request the drive answers with a Modbus exception (``code``: 2 or 3)."""

    def __init__(self, code: int, message: str):
        super().__init__(message)
        self.code = code


class Table(enum.Enum):
    COILS = "coils"
    DISCRETE_INPUTS = "discrete inputs"
    HOLDING = "holding registers"
    INPUT = "input registers"


class Control(enum.IntFlag):
    """Bits of holding register 0; every other bit is reserved (exception 3 if set)."""

    RUN = 1 << 0
    FAULT_RESET = 1 << 1


class Status(enum.IntFlag):
    """Bits of input register 0; the bits not listed are 0."""

    READY = 1 << 0  # no fault: a run command is taken
    RUNNING = 1 << 1  # the output is on (running, or ramping to stop)
    AT_REFERENCE = 1 << 2  # running, and the output is at what it ramps to
    FAULT = 1 << 3
    RAMPING = 1 << 4
    SKIP_BAND_HOLD = 1 << 5  # the reference lies in a skip band: the output waits at its edge
    MODBUS_CONTROL = 1 << 6  # the run command came over Modbus (the watchdog watches this run)
    SPEED_VALID = 1 << 7  # a fresh vibrator speed (younger than speed_timeout_s)


#: input register 2 and the fault history: 0 = no fault
FAULT_CODES = {Fault.MOTOR_STALLED: 1, Fault.SETPOINT_TIMEOUT: 2, Fault.COMMUNICATION_TIMEOUT: 3}
#: a fault this map does not know yet (the drive diagnostics name it)
OTHER_FAULT_CODE = 99


def fault_code(fault: Fault | None) -> int:
    return 0 if fault is None else FAULT_CODES.get(fault, OTHER_FAULT_CODE)


@dataclass(frozen=True)
class Register:
    """One value of the map: ``raw = round(value * scale)``; ``words`` 2: 32 bits, high word
    first."""

    address: int
    name: str
    unit: str
    scale: float = 1.0
    signed: bool = False
    words: int = 1


#: holding registers (FC 3 read, FC 6/16 write, FC 23 both)
CONTROL_WORD = Register(0, "control word", "bits")
FREQUENCY_REFERENCE = Register(1, "frequency reference", "0.01 Hz", 100.0, signed=True)
HOLDING_REGISTERS = (CONTROL_WORD, FREQUENCY_REFERENCE)

_FIRST_HISTORY = 17
#: input registers (FC 4 read)
INPUT_REGISTERS = (
    Register(0, "status word", "bits"),
    Register(1, "output frequency", "0.01 Hz", 100.0),
    Register(2, "fault code", "code"),
    Register(3, "vibrator 1 speed", "0.1 rad/s", 10.0),
    Register(4, "vibrator 2 speed", "0.1 rad/s", 10.0),
    Register(5, "synchronous speed", "0.1 rad/s", 10.0),
    Register(6, "effective reference", "0.01 Hz", 100.0),
    Register(7, "motor 1 torque estimate", "0.1 % of breakdown torque", 1000.0, signed=True),
    Register(8, "motor 2 torque estimate", "0.1 % of breakdown torque", 1000.0, signed=True),
    Register(9, "max frequency", "0.01 Hz", 100.0),
    Register(10, "min frequency", "0.01 Hz", 100.0),
    Register(11, "acceleration time", "0.1 s", 10.0),
    Register(12, "deceleration time", "0.1 s", 10.0),
    Register(13, "pole pairs", "1"),
    Register(14, "breakdown slip", "0.1 %", 1000.0),
    Register(15, "communication timeout", "0.1 s", 10.0),
    Register(16, "fault count", "1"),
    *(
        Register(_FIRST_HISTORY + i, f"fault history {i + 1}", "code")
        for i in range(FAULT_HISTORY_LENGTH)
    ),
    Register(21, "start count", "1"),
    Register(22, "run time", "s", words=2),
    Register(24, "Modbus requests", "1", words=2),
    Register(26, "Modbus refused requests", "1"),
)
INPUT_REGISTER_COUNT = INPUT_REGISTERS[-1].address + INPUT_REGISTERS[-1].words


def encode(register: Register, value: float) -> list[int]:
    """``value`` (in the unit before scaling) as the register's words, saturated to their range."""
    bits = 16 * register.words
    if register.signed:
        lo, hi = -(1 << (bits - 1)), (1 << (bits - 1)) - 1
    else:
        lo, hi = 0, (1 << bits) - 1
    raw = min(max(round(value * register.scale), lo), hi) & ((1 << bits) - 1)
    return [(raw >> (16 * (register.words - 1 - i))) & 0xFFFF for i in range(register.words)]


def decode_signed(word: int) -> int:
    return word - 0x10000 if word & 0x8000 else word


def kloss_torque_ratio(
    synchronous_rad_s: float, speed_rad_s: float, breakdown_slip: float
) -> float:
    """Motor torque / breakdown torque from the slip by the Kloss formula (the twin's motor model,
    SPEC section 2): what the drive can estimate from its own supply and the measured speed."""
    if synchronous_rad_s <= 0.0:
        return 0.0  # no supply, no torque
    s = (synchronous_rad_s - speed_rad_s) / synchronous_rad_s
    return 2.0 * s * breakdown_slip / (breakdown_slip * breakdown_slip + s * s)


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
