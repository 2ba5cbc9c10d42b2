"""The drive's Modbus TCP server: pymodbus in a thread of its own, ``modbus_registers`` behind it.

ROS-free. pymodbus serves every client on one asyncio loop in this thread, so a slow or silent
client never blocks another. Each register request reaches :meth:`ModbusDriveServer._on_request`
(pymodbus' ``SimDevice`` action), which answers it from :class:`DriveRegisters` under the drive's
lock: a write is checked and applied, or refused with exception 2 or 3, inside the transaction.
The whole 0-65535 range of every table is handed to pymodbus as valid so that every request comes
here and is refused with a reason this module can log; the map alone decides what exists.

Every refused request is one WARN line; a client that floods gets at most
``log_throttle.BURST`` lines per ``log_throttle.WINDOW_S`` and then a count of those left out
(input register 26 counts them all).
"""

from __future__ import annotations

import asyncio
import logging
import socket
import threading
import time
from typing import Any, Protocol

from pymodbus.constants import ExcCodes
from pymodbus.pdu import ExceptionResponse
from pymodbus.pdu.device import ModbusDeviceIdentification
from pymodbus.server import ModbusTcpServer
from pymodbus.simulator import DataType, SimData, SimDevice

from conveyor_twin.drive.modbus_map import ILLEGAL_DATA_ADDRESS, ModbusRefusal, Table
from conveyor_twin.drive.modbus_registers import DriveRegisters
from conveyor_twin.drive.modbus_watchdog import CommunicationWatchdog
from conveyor_twin.drive.shared_vfd import SharedVfd
from conveyor_twin.errors import ConfigError
from conveyor_twin.log_throttle import ThrottledWarnings
from conveyor_twin.tcp_ports import bind_refusal

_TABLES = {
    1: Table.COILS,
    5: Table.COILS,
    15: Table.COILS,
    2: Table.DISCRETE_INPUTS,
    3: Table.HOLDING,
    6: Table.HOLDING,
    16: Table.HOLDING,
    22: Table.HOLDING,
    23: Table.HOLDING,
    4: Table.INPUT,
}
_START_TIMEOUT_S = 10.0
_STOP_TIMEOUT_S = 5.0
#: how often the watchdog looks (wall clock); a timeout acts at most this late
_WATCHDOG_PERIOD_S = 0.05


class Logger(Protocol):
    """What the server logs through: rclpy's node logger and logging.Logger both have these."""

    def info(self, message: str) -> Any: ...

    def warning(self, message: str) -> Any: ...

    def error(self, message: str) -> Any: ...


class _PymodbusToLogger(logging.Handler):
    """pymodbus' own warnings (a malformed frame, say) as one throttled line each."""

    def __init__(self, warnings: ThrottledWarnings):
        super().__init__(logging.WARNING)
        self._warnings = warnings

    def emit(self, record: logging.LogRecord) -> None:
        lines = record.getMessage().strip().splitlines()
        self._warnings.warning(f"Modbus: pymodbus: {lines[0] if lines else ''}")


def _cannot_listen(host: str, port: int, reason: str) -> ConfigError:
    return ConfigError(
        f"Modbus TCP server cannot listen on {host}:{port}: {reason}; choose "
        "another port with the parameter modbus_port (or modbus_bind_address), or "
        "modbus_enabled:=false"
    )


def _check_can_listen(host: str, port: int) -> None:
    """Raise ConfigError naming address, port and the parameters if ``host:port`` cannot be bound
    (pymodbus only logs such a failure)."""
    exc = bind_refusal(host, port)
    if isinstance(exc, socket.gaierror):
        raise _cannot_listen(host, port, f"modbus_bind_address: {exc.strerror}")
    if exc is not None:
        raise _cannot_listen(host, port, exc.strerror or str(exc))


class ModbusDriveServer:
    """Serve ``vfd`` at ``host:port`` until :meth:`stop`. ``timeout_s`` > 0 arms the communication
    watchdog with ``timeout_action`` (ramp_to_stop or fault)."""

    def __init__(
        self,
        vfd: SharedVfd,
        logger: Logger,
        host: str = "127.0.0.1",
        port: int = 5020,
        timeout_s: float = 0.0,
        timeout_action: str = "ramp_to_stop",
        clock=time.monotonic,
    ):
        self.host, self.port = host, port
        self._vfd = vfd
        self._logger = logger
        self._warnings = ThrottledWarnings(logger, clock)
        self.registers = DriveRegisters(vfd, timeout_s, clock)
        self._watchdog = CommunicationWatchdog(
            vfd, self.registers, timeout_s, timeout_action, clock
        )
        self._pymodbus_log = _PymodbusToLogger(self._warnings)
        self._thread: threading.Thread | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stop_requested: asyncio.Event | None = None
        self._ready = threading.Event()
        self._error: ConfigError | None = None
        # exception answers _on_request gave and counted, not yet seen leaving by _on_pdu
        self._own_exceptions = 0

    # --- lifetime -------------------------------------------------------------------------------
    def start(self) -> None:
        """Listen, or raise ConfigError with the one-line reason."""
        _check_can_listen(self.host, self.port)
        logging.getLogger("pymodbus").addHandler(self._pymodbus_log)
        # A daemon thread: a node that dies without stop() must not hang on its server.
        self._thread = threading.Thread(target=self._run, name="modbus-server", daemon=True)
        self._thread.start()
        if not self._ready.wait(_START_TIMEOUT_S):
            self._error = _cannot_listen(
                self.host, self.port, f"not listening after {_START_TIMEOUT_S:g} s"
            )
        if self._error is not None:
            self.stop()
            raise self._error
        timeout = self._watchdog.timeout_s
        watchdog = "watchdog off"
        if timeout > 0:
            watchdog = f"watchdog {timeout:g} s ({self._watchdog.action})"
        self._logger.info(f"Modbus TCP server listening on {self.host}:{self.port}, {watchdog}")

    def stop(self) -> None:
        if self._loop is not None and self._stop_requested is not None:
            try:
                self._loop.call_soon_threadsafe(self._stop_requested.set)
            except RuntimeError:
                pass  # the loop has already ended
        if self._thread is not None:
            self._thread.join(_STOP_TIMEOUT_S)
        logging.getLogger("pymodbus").removeHandler(self._pymodbus_log)

    def measure_vibrator_speeds(self, speed_1_rad_s: float, speed_2_rad_s: float) -> None:
        with self._vfd.lock:
            self.registers.measure_vibrator_speeds(speed_1_rad_s, speed_2_rad_s)

    # --- the server thread ----------------------------------------------------------------------
    def _run(self) -> None:
        try:
            asyncio.run(self._serve())
        except Exception as exc:  # noqa: BLE001 - reported as the start error, or logged once
            if not self._ready.is_set():
                self._error = _cannot_listen(self.host, self.port, f"{type(exc).__name__}: {exc}")
                self._ready.set()
            else:
                self._logger.error(f"Modbus TCP server stopped: {type(exc).__name__}: {exc}")

    async def _serve(self) -> None:
        self._loop = asyncio.get_running_loop()
        self._stop_requested = asyncio.Event()
        # 65536 of each (pymodbus builds bits from the list, registers from value x count: the
        # other spellings are quadratic or slow).
        bits = [False] * 65536
        device = SimDevice(
            id=0,  # any unit id: a Modbus TCP drive answers whatever id the PLC uses
            simdata=(
                [SimData(0, values=bits, datatype=DataType.BITS)],
                [SimData(0, values=bits, datatype=DataType.BITS)],
                [SimData(0, count=65536, datatype=DataType.REGISTERS)],
                [SimData(0, count=65536, datatype=DataType.REGISTERS)],
            ),
            action=self._on_request,
        )
        identity = ModbusDeviceIdentification(
            info_name={
                "VendorName": "conveyor_twin",
                "ProductCode": "VFD",
                "ProductName": "conveyor_twin drive",
            }
        )
        server = ModbusTcpServer(
            device,
            address=(self.host, self.port),
            identity=identity,
            trace_pdu=self._on_pdu,
        )
        try:
            await server.serve_forever(background=True)
        except RuntimeError:
            self._error = _cannot_listen(self.host, self.port, "pymodbus could not listen")
            self._ready.set()
            return
        self._ready.set()
        try:
            while not self._stop_requested.is_set():
                try:
                    await asyncio.wait_for(self._stop_requested.wait(), _WATCHDOG_PERIOD_S)
                except asyncio.TimeoutError:
                    self._poll_watchdog()
        finally:
            await server.shutdown()

    def _poll_watchdog(self) -> None:
        action = self._watchdog.poll()
        if action is None:
            return
        if self._watchdog.action == "fault":
            self._logger.error(f"Modbus watchdog: {action}")
        else:
            self._logger.warning(f"Modbus watchdog: {action}")

    async def _on_request(
        self,
        function_code: int,
        start_address: int,
        address: int,
        count: int,
        registers: list[int],
        values: list[int] | list[bool] | None,
    ) -> ExcCodes | None:
        """pymodbus' action: fill ``registers`` for a read, check and apply a write, or refuse."""
        table = _TABLES.get(function_code)
        try:
            if table is None:
                raise ModbusRefusal(
                    ILLEGAL_DATA_ADDRESS, f"function code {function_code} has no register table"
                )
            if values is None:
                words = self.registers.read(table, address, count)
                registers[address - start_address : address - start_address + count] = words
                return None
            for outcome in self.registers.write(table, address, [int(v) for v in values]):
                if outcome.success:
                    self._logger.info(f"Modbus: {outcome.message}")
                else:
                    self._warnings.warning(f"Modbus: {outcome.message}")
        except ModbusRefusal as exc:
            self._warnings.warning(f"Modbus: {exc}; answered exception {exc.code}")
            self._own_exceptions += 1
            return ExcCodes(exc.code)
        except Exception as exc:  # noqa: BLE001 - nothing a client sends may end the server
            self._logger.error(
                f"Modbus: request FC {function_code} at {address} failed: "
                f"{type(exc).__name__}: {exc}; answered exception 4"
            )
            self._own_exceptions += 1
            return ExcCodes.DEVICE_FAILURE
        return None

    def _on_pdu(self, sending: bool, pdu):
        """pymodbus' trace of every PDU: an exception it answered itself, before a request
        reached :meth:`_on_request` (a count or byte count out of range, a function it does not
        serve), is counted and logged as the map's own refusals are."""
        if not (sending and isinstance(pdu, ExceptionResponse)):
            return pdu
        if self._own_exceptions:
            self._own_exceptions -= 1  # counted and logged where it was refused
            return pdu
        self.registers.count_protocol_refusal()
        code = pdu.function_code & 0x7F
        if code:  # a frame pymodbus could not decode (FC 0 here) it has logged itself
            self._warnings.warning(
                f"Modbus: FC {code} request refused by the protocol layer before the register map "
                f"saw it; answered exception {pdu.exception_code}"
            )
        return pdu


def start_from_params(
    vfd: SharedVfd, logger: Logger, values: dict[str, Any]
) -> ModbusDriveServer | None:
    """The server the node parameters ask for, listening; None if ``modbus_enabled`` is false."""
    if not values["modbus_enabled"]:
        return None
    server = ModbusDriveServer(
        vfd,
        logger,
        values["modbus_bind_address"],
        values["modbus_port"],
        values["modbus_timeout_s"],
        values["modbus_timeout_action"],
    )
    server.start()
    return server
