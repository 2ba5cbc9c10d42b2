"""What the Modbus tests share: a free port, a client of the independent library pyModbusTCP."""

import contextlib
import socket
import threading
import time

from pyModbusTCP.client import ModbusClient

from polling import wait_until  # noqa: F401 - the Modbus tests take it from here

from conveyor_twin.drive import modbus_map as M

ILLEGAL_ADDRESS, ILLEGAL_VALUE = 2, 3

#: (request, the exception it must get) for every kind of bad request, on a drive whose
#: max_frequency_hz is 60 and whose reference is 20 Hz
BAD_REQUESTS = [
    (lambda c: c.read_input_registers(M.INPUT_REGISTER_COUNT, 1), ILLEGAL_ADDRESS),
    # a block that runs past the end
    (lambda c: c.read_input_registers(M.INPUT_REGISTER_COUNT - 2, 5), ILLEGAL_ADDRESS),
    (lambda c: c.read_input_registers(40000, 1), ILLEGAL_ADDRESS),
    (lambda c: c.read_holding_registers(2, 1), ILLEGAL_ADDRESS),
    (lambda c: c.read_holding_registers(0, 3), ILLEGAL_ADDRESS),
    (lambda c: c.write_single_register(2, 1), ILLEGAL_ADDRESS),
    (lambda c: c.write_multiple_registers(1, [1000, 1]), ILLEGAL_ADDRESS),
    (lambda c: c.read_coils(0, 1), ILLEGAL_ADDRESS),
    (lambda c: c.write_single_coil(0, True), ILLEGAL_ADDRESS),
    (lambda c: c.read_discrete_inputs(0, 1), ILLEGAL_ADDRESS),
    (lambda c: c.write_single_register(1, 6001), ILLEGAL_VALUE),  # 60.01 Hz > max_frequency_hz
    (lambda c: c.write_single_register(1, 0xFF9C), ILLEGAL_VALUE),  # -100: -1.00 Hz
    (lambda c: c.write_single_register(0, 0b100), ILLEGAL_VALUE),  # reserved bit 2
    (lambda c: c.write_single_register(0, 0x8001), ILLEGAL_VALUE),  # reserved bit 15 with run
    # run, with a bad reference: refused whole
    (lambda c: c.write_multiple_registers(0, [1, 7000]), ILLEGAL_VALUE),
    (lambda c: c.write_read_multiple_registers(0, [0x0101, 1000], 0, 2), ILLEGAL_VALUE),
]


def free_port() -> int:
    """A TCP port nobody listens on now (the OS's choice; not the shipped 5020)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def client(port: int, timeout_s: float = 5.0) -> ModbusClient:
    return ModbusClient(host="127.0.0.1", port=port, auto_open=True, timeout=timeout_s)


def wait_listening(port: int, timeout_s: float = 60.0, alive=lambda: True) -> ModbusClient:
    """A client once the server at ``port`` answers (a node takes seconds to start under load)."""
    c = client(port)
    deadline = time.monotonic() + timeout_s
    while c.read_input_registers(0, 1) is None:
        assert alive(), "the server's process ended"
        assert time.monotonic() < deadline, f"no Modbus server on port {port} after {timeout_s} s"
        time.sleep(0.2)
    return c


def status(c: ModbusClient) -> M.Status:
    words = c.read_input_registers(0, 1)
    assert words is not None, f"status read failed: {c.last_error_as_txt} / {c.last_except_as_txt}"
    return M.Status(words[0])


def inputs(c: ModbusClient) -> dict[str, float]:
    """Every input register, by name, scaled back to the unit before scaling."""
    words = c.read_input_registers(0, M.INPUT_REGISTER_COUNT)
    assert words is not None, f"input read failed: {c.last_error_as_txt} / {c.last_except_as_txt}"
    out = {}
    for r in M.INPUT_REGISTERS:
        raw = 0
        for w in words[r.address : r.address + r.words]:
            raw = (raw << 16) | w
        if r.signed:
            raw = M.decode_signed(raw)
        out[r.name] = raw / r.scale
    return out


def refused_with(c: ModbusClient, result, code: int) -> bool:
    """The request got no data and Modbus exception ``code``."""
    return result in (None, False) and c.last_except == code


@contextlib.contextmanager
def polling_hmi(port: int):
    """A second client, an HMI, reading every input register in a loop on its own thread while
    the block runs; yields (output frequency words it read, the errors it met)."""
    hmi = client(port)
    stop, reads, errors = threading.Event(), [], []

    def poll():
        while not stop.is_set():
            words = hmi.read_input_registers(0, M.INPUT_REGISTER_COUNT)
            if words is None:
                errors.append(hmi.last_error_as_txt)
            else:
                reads.append(words[1])

    reader = threading.Thread(target=poll)
    reader.start()
    try:
        yield reads, errors
    finally:
        stop.set()
        reader.join(10.0)
        hmi.close()
