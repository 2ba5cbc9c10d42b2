"""The drive's Modbus register map: what each register means, its scaling and words, the bits of
the control and status words, the fault codes, and the exceptions a refused request gets.

ROS-free and protocol-free declarations; ``modbus_registers`` answers requests with them,
``modbus_server`` puts that on TCP with pymodbus. docs/modbus.md is the manual of this map (a
test compares its tables with the declarations here).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from conveyor_twin.drive.faults import FAULT_HISTORY_LENGTH, Fault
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
