"""The drive's Modbus TCP server against a Vfd in this process, over real TCP, with pyModbusTCP.

The test plays drive_node's part: it owns the Vfd and steps it; the server runs in its own thread.
The watchdog runs on a clock the test advances, so its timeouts are exact and take no wall time.
Raw words are asserted for the fixed part of the map (SPEC section 5), so the test does not rely
on the map's own scaling to read it back.
"""

import logging
import math
import socket
import time

import pytest

from conveyor_twin.drive import modbus_map as M
from conveyor_twin.drive.modbus_server import ModbusDriveServer
from conveyor_twin.drive.shared_vfd import SharedVfd
from conveyor_twin.drive.faults import Fault
from conveyor_twin.drive.vfd import Vfd
from conveyor_twin.drive.vfd_config import VfdConfig
from conveyor_twin.errors import ConfigError
from modbus_helpers import (
    BAD_REQUESTS,
    client,
    free_port,
    inputs,
    polling_hmi,
    refused_with,
    wait_until,
)

S = M.Status
DT = 0.01


class FakeClock:
    def __init__(self):
        self.now = 1000.0

    def __call__(self):
        return self.now


@pytest.fixture
def bench(caplog):
    """(vfd, server, client, clock): 1 s ramps to 60 Hz, stall trip after 0.2 s, no skip band."""
    caplog.set_level(logging.INFO, logger="drive")
    vfd = SharedVfd(
        Vfd(VfdConfig(accel_time_s=1.0, decel_time_s=1.0, skip_bands_hz=(), stall_trip_time_s=0.2))
    )
    clock = FakeClock()
    server = ModbusDriveServer(
        vfd, logging.getLogger("drive"), port=free_port(), timeout_s=0.5, clock=clock
    )
    server.start()
    c = client(server.port)
    yield vfd, server, c, clock
    c.close()
    server.stop()


def step(vfd, seconds):
    for _ in range(round(seconds / DT)):
        vfd.step(DT)


def warnings(caplog):
    return [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]


def test_run_command_and_reference_ramp_the_output_and_read_back(bench):
    vfd, _, c, _ = bench
    assert c.read_input_registers(0, 4) == [int(S.READY), 0, 0, 0]
    assert c.write_multiple_registers(0, [0b01, 5093]), c.last_except_as_txt  # run at 50.93 Hz
    assert vfd.running and vfd.reference_hz == pytest.approx(50.93, abs=1e-12)
    step(vfd, 0.5)  # 60 Hz/s: 30 Hz after 0.5 s
    words = c.read_input_registers(0, 2)
    assert S(words[0]) == S.READY | S.RUNNING | S.RAMPING | S.MODBUS_CONTROL
    assert words[1] == pytest.approx(3000, abs=1)
    step(vfd, 0.5)
    words = c.read_input_registers(0, 7)
    assert S(words[0]) == S.READY | S.RUNNING | S.AT_REFERENCE | S.MODBUS_CONTROL
    assert words[1] == 5093 and words[2] == 0
    assert words[5] == round(2 * math.pi * 50.93 / 2 * 10)  # synchronous 160.0 rad/s, in 0.1 rad/s
    assert words[6] == 5093  # what the output ramps to
    assert c.read_holding_registers(0, 2) == [0b01, 5093]
    assert c.write_single_register(1, 2500)  # a new reference alone, while running
    step(vfd, 0.5)
    assert c.read_input_registers(1, 1) == [2500]


def test_speed_and_torque_estimates_follow_the_measured_vibrator_speeds(bench):
    vfd, server, c, _ = bench
    c.write_multiple_registers(0, [1, 5093])
    step(vfd, 1.0)
    w_ss = 2 * math.pi * 50.93 / 2
    vfd.measure_speed(0.99 * w_ss)
    server.measure_vibrator_speeds(0.99 * w_ss, -0.98 * w_ss)  # the second turns the other way
    values = inputs(c)
    assert c.read_input_registers(3, 2) == [round(0.99 * w_ss * 10), round(0.98 * w_ss * 10)]
    assert S(int(values["status word"])) & S.SPEED_VALID
    s_k = 0.1
    for name, s in (("motor 1 torque estimate", 0.01), ("motor 2 torque estimate", 0.02)):
        assert values[name] == pytest.approx(2 * s * s_k / (s_k**2 + s**2), abs=0.0005)
    step(vfd, 1.0)  # no fresh speed for longer than speed_timeout_s
    values = inputs(c)
    assert not S(int(values["status word"])) & S.SPEED_VALID
    assert values["vibrator 1 speed"] == 0.0 and values["motor 1 torque estimate"] == 0.0


def test_run_bit_falling_ramps_to_stop(bench):
    vfd, _, c, _ = bench
    c.write_multiple_registers(0, [1, 3000])
    step(vfd, 1.0)
    assert c.write_single_register(0, 0)
    step(vfd, 0.25)  # 60 Hz/s down: 15 Hz after 0.25 s
    words = c.read_input_registers(0, 2)
    assert S(words[0]) == S.READY | S.RUNNING | S.RAMPING
    assert words[1] == pytest.approx(1500, abs=1)
    step(vfd, 0.5)
    assert c.read_input_registers(0, 2) == [int(S.READY), 0]
    assert c.read_holding_registers(0, 2) == [0, 3000]


def test_fault_is_reported_with_its_code_and_history_and_reset_on_the_rising_edge(bench, caplog):
    vfd, _, c, _ = bench
    c.write_multiple_registers(0, [1, 3000])
    step(vfd, 1.0)
    w_ss = 2 * math.pi * 30.0 / 2
    for _ in range(30):  # slip 0.5 > breakdown slip for 0.3 s: trips after stall_trip_time_s 0.2 s
        vfd.measure_speed(0.5 * w_ss)
        vfd.step(DT)
    assert vfd.fault is Fault.MOTOR_STALLED
    words = c.read_input_registers(0, 3)
    assert S(words[0]) == S.FAULT | S.SPEED_VALID and words[1] == 0 and words[2] == 1
    values = inputs(c)
    assert values["fault count"] == 1
    assert values["fault history 1"] == 1 and values["fault history 2"] == 0
    # A new run edge while the fault is active starts nothing (and says so).
    assert c.write_single_register(0, 0) and c.write_single_register(0, 1)
    assert not vfd.running
    assert any("start: cannot start" in w for w in warnings(caplog))
    assert c.write_single_register(0, 0b11)  # reset (rising); run stays 1: no new edge, no restart
    assert vfd.fault is None and not vfd.running
    assert c.read_input_registers(0, 3) == [int(S.READY | S.SPEED_VALID), 0, 0]
    assert inputs(c)["fault history 1"] == 1  # a reset keeps the history
    assert c.write_single_register(0, 0) and c.write_single_register(0, 1)
    assert vfd.running and S(c.read_input_registers(0, 1)[0]) & S.MODBUS_CONTROL


@pytest.mark.parametrize("request_, code", BAD_REQUESTS)
def test_bad_requests_get_the_modbus_exception_and_keep_the_last_good_values(
    bench, caplog, request_, code
):
    vfd, _, c, _ = bench
    assert c.write_single_register(1, 2000)
    caplog.clear()
    assert refused_with(c, request_(c), code), (c.last_error_as_txt, c.last_except_as_txt)
    assert c.read_holding_registers(0, 2) == [0, 2000]
    assert not vfd.running and vfd.reference_hz == 20.0
    refusals = [w for w in warnings(caplog) if f"exception {code}" in w]
    assert len(refusals) == 1 and "\n" not in refusals[0]
    assert inputs(c)["Modbus refused requests"] == 1


def test_watchdog_ramps_to_stop_when_the_master_falls_silent(bench, caplog):
    vfd, _, c, clock = bench
    c.write_multiple_registers(0, [1, 3000])
    step(vfd, 1.0)
    for _ in range(10):  # requests every 0.3 s keep it alive for 3 s (timeout 0.5 s)
        clock.now += 0.3
        assert c.read_input_registers(0, 1) is not None
    time.sleep(0.2)  # a few watchdog periods (it polls every 50 ms)
    assert vfd.running
    clock.now += 0.6
    # Waited for through the log, not through Modbus (a request would feed the watchdog), and
    # not through vfd.running: the watchdog thread stops the drive before it logs why.
    wait_until(
        lambda: any("Modbus watchdog" in w and "ramping to stop" in w for w in warnings(caplog)),
        "the watchdog's warning",
        timeout_s=5.0,
    )
    assert not vfd.running
    assert vfd.fault is None and vfd.output_frequency_hz == 30.0  # ramping down, not coasting


def test_watchdog_fault_trips_with_its_own_fault_code(caplog):
    vfd = SharedVfd(Vfd(VfdConfig(accel_time_s=1.0, skip_bands_hz=())))
    clock = FakeClock()
    server = ModbusDriveServer(
        vfd,
        logging.getLogger("drive"),
        port=free_port(),
        timeout_s=0.5,
        timeout_action="fault",
        clock=clock,
    )
    server.start()
    c = client(server.port)
    try:
        c.write_multiple_registers(0, [1, 3000])
        step(vfd, 1.0)
        clock.now += 0.6
        deadline = time.monotonic() + 5.0
        while vfd.fault is None:
            assert time.monotonic() < deadline, "the watchdog did not trip"
            time.sleep(0.01)
        assert vfd.fault is Fault.COMMUNICATION_TIMEOUT and vfd.output_frequency_hz == 0.0
        words = c.read_input_registers(0, 3)
        assert S(words[0]) == S.FAULT
        assert words[2] == M.FAULT_CODES[Fault.COMMUNICATION_TIMEOUT] == 3
        assert c.write_single_register(0, 0b10)  # run bit falls, reset rises
        assert vfd.fault is None
    finally:
        c.close()
        server.stop()


def test_watchdog_leaves_a_run_started_elsewhere_alone(bench):
    vfd, _, c, clock = bench
    assert c.write_single_register(1, 3000)
    assert vfd.start().success  # as drive/start does
    clock.now += 10.0
    time.sleep(0.2)
    assert vfd.running
    assert not S(c.read_input_registers(0, 1)[0]) & S.MODBUS_CONTROL


def test_two_clients_at_once_and_a_misbehaving_one_do_not_disturb_each_other(bench):
    vfd, server, plc, _ = bench
    # A client that sends garbage, and one that connects and says nothing.
    garbage, silent = (
        socket.create_connection(("127.0.0.1", server.port)),
        socket.create_connection(("127.0.0.1", server.port)),
    )
    garbage.sendall(b"\x00\x01\x12\x34\x00\x06\xff\x03" + bytes(range(256)) * 4)
    try:
        with polling_hmi(server.port) as (reads, errors):
            for hz in (10, 20, 30, 40, 50):
                assert plc.write_multiple_registers(0, [1, hz * 100]), plc.last_error_as_txt
                step(vfd, 1.0)
                assert plc.read_input_registers(1, 1) == [hz * 100]
                wait_until(lambda: reads and reads[-1] == hz * 100, f"the HMI to see {hz} Hz")
    finally:
        garbage.close()
        silent.close()
    assert not errors and len(reads) >= 5
    assert all(0 <= f <= 5000 for f in reads) and reads == sorted(reads)  # the ramp only rose


def test_a_flood_of_bad_requests_is_logged_throttled_and_counted(bench, caplog):
    _, _, c, _ = bench
    caplog.clear()
    for _ in range(50):
        assert c.read_input_registers(500, 1) is None
    refusals = [w for w in warnings(caplog) if "exception 2" in w]
    assert 1 <= len(refusals) <= 10
    assert inputs(c)["Modbus refused requests"] == 50


def test_a_taken_port_is_one_clear_error_naming_address_port_and_parameter():
    port = free_port()
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", port))
        busy.listen()
        server = ModbusDriveServer(SharedVfd(Vfd()), logging.getLogger("drive"), port=port)
        with pytest.raises(ConfigError) as err:
            server.start()
    message = str(err.value)
    assert f"127.0.0.1:{port}" in message and "modbus_port" in message and "\n" not in message


def _raw_request(port: int, pdu: bytes) -> bytes:
    """One Modbus TCP frame of ``pdu`` (unit 1, transaction 7); the answer's PDU."""
    with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
        s.sendall(b"\x00\x07\x00\x00" + (len(pdu) + 1).to_bytes(2, "big") + b"\x01" + pdu)
        head = _received(s, 7)
        return _received(s, int.from_bytes(head[4:6], "big") - 1)


def _received(s: socket.socket, n: int) -> bytes:
    data = b""
    while len(data) < n:  # TCP may hand a frame over in parts
        part = s.recv(n - len(data))
        assert part, "the server closed the connection"
        data += part
    return data


def test_requests_the_protocol_refuses_are_counted_and_logged_as_the_maps_own(bench, caplog):
    _, server, c, _ = bench
    caplog.clear()
    before = inputs(c)["Modbus refused requests"]
    # FC 3 of 0 registers and an unknown FC 0x41 (frames pymodbus cannot decode: it answers FC 0,
    # exception 1, and logs them), FC 16 whose byte count disagrees with its count: register 26
    # missed all three, and the last had no WARN line
    for pdu, answer in (
        (b"\x03\x00\x00\x00\x00", b"\x80\x01"),
        (b"\x41", b"\x80\x01"),
        (b"\x10\x00\x00\x00\x02\x02\x00\x01\x00\x02", b"\x90\x03"),
    ):
        assert _raw_request(server.port, pdu) == answer
    assert inputs(c)["Modbus refused requests"] == before + 3
    logged = warnings(caplog)
    assert sum(w.startswith("Modbus: pymodbus: Unable to decode frame") for w in logged) == 2
    assert [w for w in logged if "refused by the protocol" in w] == [
        "Modbus: FC 16 request refused by the protocol layer before the register map saw it; "
        "answered exception 3"
    ]
