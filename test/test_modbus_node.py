"""drive_node as a real process, driven over Modbus TCP (pyModbusTCP) and watched over ROS at once.

Each node gets a free port of its own (not the shipped 5020) and 1 s ramps to 60 Hz. Waits are for
states, never for times, so a busy machine only makes the tests slower.
"""

import math
import subprocess
import sys

import pytest
from sensor_msgs.msg import JointState

from conveyor_twin.drive import modbus_map as M
from modbus_helpers import (
    BAD_REQUESTS,
    free_port,
    inputs,
    polling_hmi,
    refused_with,
    status,
    wait_listening,
    wait_until,
)
from processes import stop_process
from test_drive_node import ROOT, Probe, start_drive, stop_drive

S = M.Status


pytestmark = pytest.mark.usefixtures("graph")


@pytest.fixture
def node(tmp_path, request):
    """(probe, Modbus client, process) of a drive_node; indirect parameters add overrides."""
    port = free_port()
    proc, log = start_drive(
        tmp_path,
        "accel_time_s:=1.0",
        "decel_time_s:=1.0",
        "stall_trip_time_s:=0.5",
        f"modbus_port:={port}",
        *getattr(request, "param", ()),
    )
    probe = Probe("modbus_probe")
    try:
        c = wait_listening(port, alive=lambda: proc.poll() is None)
        # Matched on the graph (so the drive's WARN lines on /rosout reach the probe from here on).
        probe.spin_until(lambda: probe.output, timeout_s=30.0, what="drive/output_frequency")
        yield probe, c, proc
        c.close()
    finally:
        probe.close()
        text = stop_drive(proc, log, tmp_path)
        assert "Traceback" not in text, text
        assert proc.returncode == 0, text


def test_modbus_run_ramps_to_the_reference_and_agrees_with_drive_output_frequency(node):
    probe, c, _ = node
    assert c.write_multiple_registers(0, [1, 5093]), c.last_except_as_txt
    wait_until(lambda: status(c) & S.AT_REFERENCE, "the drive at reference")
    assert c.read_input_registers(1, 1) == [5093]
    assert c.read_input_registers(5, 1) == [1600]  # 2*pi*50.93/2 = 160.0 rad/s
    # The ROS side reports the same drive.
    probe.wait_output(
        lambda f: f == pytest.approx(50.93, abs=1e-9), "drive/output_frequency at 50.93 Hz"
    )
    probe.diagnostics.clear()
    probe.spin_until(lambda: probe.diagnostics, what="/diagnostics")
    assert probe.diagnostics[-1]["state"] == "at_reference"
    assert float(probe.diagnostics[-1]["reference_hz"]) == pytest.approx(50.93, abs=1e-9)
    # Stopped from ROS: Modbus sees it, and its run bit (still 1) does not restart the drive.
    assert probe.trigger("stop").success
    probe.wait_output(lambda f: f == 0.0, "drive/output_frequency at 0")
    wait_until(lambda: c.read_input_registers(0, 2) == [int(S.READY), 0], "Modbus status stopped")
    assert c.write_single_register(0, 1) and c.read_input_registers(0, 1) == [int(S.READY)]
    # A ROS setpoint shows in the Modbus reference register.
    probe.publish_setpoint(33.3)
    probe.spin_until(
        lambda: c.read_holding_registers(1, 1) == [3330], what="the ROS setpoint over Modbus"
    )


def test_modbus_stop_fault_and_reset(node):
    probe, c, _ = node
    c.write_multiple_registers(0, [1, 2000])
    probe.wait_output(lambda f: f == 20.0, "the output at 20 Hz")
    assert c.write_single_register(0, 0)
    wait_until(lambda: status(c) & S.RAMPING, "ramping to stop")
    probe.wait_output(lambda f: f == 0.0, "the output at 0")
    assert c.read_input_registers(0, 3) == [int(S.READY), 0, 0]

    c.write_single_register(0, 1)
    probe.wait_output(lambda f: f == 20.0, "the output at 20 Hz again")
    w_ss = 2 * math.pi * 20.0 / 2
    stalled = JointState(name=["vibrator_1", "vibrator_2"], velocity=[0.5 * w_ss, -0.5 * w_ss])

    def feed_until_tripped():
        probe.joint_states.publish(stalled)
        return probe.output[-1] == 0.0

    probe.spin_until(feed_until_tripped, what="the stall trip")
    words = c.read_input_registers(0, 3)
    assert S(words[0]) & S.FAULT and not S(words[0]) & S.READY and words[2] == 1
    assert inputs(c)["fault history 1"] == 1
    assert c.write_single_register(0, 0b11)  # reset rising; run stays: no restart
    wait_until(lambda: c.read_input_registers(2, 1) == [0], "the fault code to clear")
    assert S(c.read_input_registers(0, 1)[0]) & S.READY
    probe.diagnostics.clear()
    probe.spin_until(lambda: probe.diagnostics, what="/diagnostics")
    assert probe.diagnostics[-1]["state"] == "stopped" and probe.diagnostics[-1]["fault"] == ""


def test_every_bad_request_is_refused_with_its_exception_and_a_warn_and_the_node_runs_on(node):
    probe, c, proc = node
    assert c.write_single_register(1, 2000)
    for request, code in BAD_REQUESTS:
        assert refused_with(c, request(c), code), (code, c.last_error_as_txt, c.last_except_as_txt)
        assert c.read_holding_registers(0, 2) == [0, 2000]
    assert inputs(c)["Modbus refused requests"] == len(BAD_REQUESTS)
    sent = len(BAD_REQUESTS)

    def warned():  # refused until the WARN is seen: /rosout may match the probe late
        nonlocal sent
        sent += refused_with(c, c.read_coils(7, 1), 2)
        return any("coils 7" in w and "answered exception 2" in w for w in probe.warnings)

    probe.spin_until(warned, what="a refusal's WARN line")
    assert all("\n" not in w for w in probe.warnings)
    assert inputs(c)["Modbus refused requests"] == sent
    probe.publish_setpoint(25.0)  # the ROS side still works
    probe.spin_until(lambda: c.read_holding_registers(1, 1) == [2500], what="the ROS setpoint")
    assert proc.poll() is None


@pytest.mark.parametrize(
    "node", [("modbus_timeout_s:=1.0", "modbus_timeout_action:=ramp_to_stop")], indirect=True
)
def test_watchdog_ramps_to_stop_when_modbus_falls_silent(node):
    probe, c, _ = node
    c.write_multiple_registers(0, [1, 3000])  # and from here the client is silent
    probe.spin_until(
        lambda: any("Modbus watchdog" in w and "ramping to stop" in w for w in probe.warnings),
        what="the watchdog WARN",
    )
    probe.wait_output(lambda f: f == 0.0, "the ramp down to 0")
    peak = probe.output.index(max(probe.output))
    assert max(probe.output) > 0.0
    assert any(0.0 < f < max(probe.output) for f in probe.output[peak:])  # ramped, not coasted
    assert c.read_input_registers(0, 3) == [int(S.READY), 0, 0]


@pytest.mark.parametrize(
    "node", [("modbus_timeout_s:=1.0", "modbus_timeout_action:=fault")], indirect=True
)
def test_watchdog_trips_communication_timeout(node):
    probe, c, _ = node
    c.write_multiple_registers(0, [1, 3000])
    probe.spin_until(
        lambda: any("communication timeout" in w for w in probe.warnings), what="the fault ERROR"
    )
    probe.wait_output(lambda f: f == 0.0, "the output off")
    words = c.read_input_registers(0, 3)
    assert S(words[0]) & S.FAULT and words[2] == 3
    probe.diagnostics.clear()
    probe.spin_until(lambda: probe.diagnostics, what="/diagnostics")
    assert probe.diagnostics[-1]["fault"] == "communication timeout"
    assert probe.trigger("reset_fault").success  # from ROS, as well
    assert c.read_input_registers(2, 1) == [0]


def test_two_clients_at_once(node):
    probe, plc, _ = node
    with polling_hmi(plc.port) as (reads, errors):
        for hz in (10, 20, 30):
            assert plc.write_multiple_registers(0, [1, hz * 100]), plc.last_error_as_txt
            wait_until(lambda: plc.read_input_registers(1, 1) == [hz * 100], f"{hz} Hz")
            wait_until(lambda: reads and reads[-1] == hz * 100, f"the HMI to see {hz} Hz")
    assert not errors and len(reads) >= 3 and reads == sorted(reads) and reads[-1] == 3000


def test_a_taken_port_ends_the_node_with_one_line_naming_it(node, tmp_path):
    _, c, _ = node
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "conveyor_twin.nodes.drive_node",
            "--ros-args",
            "-p",
            f"modbus_port:={c.port}",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert lines[-1].startswith("drive_node: error: Modbus TCP server cannot listen on 127.0.0.1:")
    assert f":{c.port}" in lines[-1] and "modbus_port" in lines[-1]
    assert "Traceback" not in result.stderr


def test_the_plc_example_runs_its_sequence_against_the_drive(node):
    probe, c, _ = node
    plc = subprocess.Popen(
        [sys.executable, "examples/plc_sequence.py", "--port", str(c.port), "--hold-s", "0.5"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        probe.spin_until(lambda: plc.poll() is not None, timeout_s=300.0, what="the PLC sequence")
    finally:
        stop_process(plc)
    out, err = plc.communicate()
    assert plc.returncode == 0, out + err
    steps = [line for line in out.splitlines() if not line.startswith(" ")]
    assert steps == [
        "drive ready",
        "run, up to the working point 50.93 Hz",
        "reference 50.93 Hz",
        "feed stop: down to the Frahm frequency 35.31 Hz",
        "reference 35.31 Hz",
        "feed on again: up to 50.93 Hz",
        "reference 50.93 Hz",
        "stop",
        "drive stopped: sequence done",
    ]
    assert max(probe.output) == pytest.approx(50.93, abs=1e-9) and 35.31 in probe.output
    probe.wait_output(lambda f: f == 0.0, "the drive stopped")


def test_the_plc_example_says_in_one_line_when_no_drive_answers():
    port = free_port()
    result = subprocess.run(
        [sys.executable, "examples/plc_sequence.py", "--port", str(port)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 2
    assert result.stderr.strip() == (
        f"plc_sequence: error: no Modbus TCP server at 127.0.0.1:"
        f"{port}; start the twin (conveyor-twin up) or check "
        "--host/--port"
    )
