"""What the Modbus tests share: a free port, and a client of the independent library pyModbusTCP."""
import socket
import time

from pyModbusTCP.client import ModbusClient

from conveyor_twin.drive import modbus_map as M


def free_port() -> int:
    """A TCP port nobody listens on now (the OS's choice; not the shipped 5020)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def client(port: int, timeout_s: float = 5.0) -> ModbusClient:
    return ModbusClient(host="127.0.0.1", port=port, auto_open=True, timeout=timeout_s)


def wait_listening(port: int, timeout_s: float = 60.0, alive=lambda: True) -> ModbusClient:
    """A client once the server at ``port`` answers (a node takes seconds to start on a busy machine)."""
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
        for w in words[r.address:r.address + r.words]:
            raw = (raw << 16) | w
        if r.signed:
            raw = M.decode_signed(raw)
        out[r.name] = raw / r.scale
    return out


def refused_with(c: ModbusClient, result, code: int) -> bool:
    """The request got no data and Modbus exception ``code``."""
    return result in (None, False) and c.last_except == code
