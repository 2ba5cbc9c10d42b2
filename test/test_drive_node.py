"""drive_node talked to over DDS by the test's own rclpy node: in this process (on the wall clock)
and as a process of its own (on simulation time).

Ramp rates are measured against the stamps of drive/motor_supply (the drive's own clock), so the
checks do not depend on how fast this machine runs.
"""

import math
import os
import time
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
import pytest
from rcl_interfaces.msg import Log, Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
import rclpy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from conveyor_twin.nodes.drive_node import DriveNode
from processes import start_node, stop_process
from ros_graph import GraphNode, latched

ROOT = Path(__file__).resolve().parent.parent
POLE_PAIRS = 2
MAX_HZ = 60.0
LATCHED = latched()
LATCHED_HISTORY = latched(1000)


class Probe(GraphNode):
    """The test's side of the graph: publishers, recorders and service clients for one drive."""

    def __init__(self, name):
        super().__init__(name, timeout_s=15.0)
        self.output = []  # drive/output_frequency values
        self.supply = []  # (stamp s, w_ss, w_ut)
        self.warnings = []
        self.diagnostics = []
        n = self.node
        n.create_subscription(
            Float64, "drive/output_frequency", lambda m: self.output.append(m.data), 100
        )
        n.create_subscription(JointState, "drive/motor_supply", self._on_supply, LATCHED_HISTORY)
        n.create_subscription(Log, "/rosout", self._on_log, latched(100))
        n.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 10)
        self.setpoint = n.create_publisher(Float64, "drive/frequency_setpoint", LATCHED)
        self.clock = n.create_publisher(Clock, "/clock", 10)
        self.joint_states = n.create_publisher(JointState, "joint_states", 10)
        self.clients = {
            s: n.create_client(Trigger, f"drive/{s}") for s in ("start", "stop", "reset_fault")
        }
        self.set_parameters = n.create_client(SetParameters, "drive_node/set_parameters")

    def _on_supply(self, msg):
        self.supply.append((msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, *msg.velocity))
        assert list(msg.name) == ["synchronous_speed", "breakdown_speed"]

    def _on_log(self, msg):
        if msg.name == "drive_node" and msg.level >= Log.WARN:
            self.warnings.append(msg.msg)

    def _on_diagnostics(self, msg):
        for status in msg.status:
            if status.name == "/drive_node: VFD":
                self.diagnostics.append({kv.key: kv.value for kv in status.values})

    def trigger(self, service):
        return self.call(self.clients[service], Trigger.Request())

    def publish_setpoint(self, value):
        self.setpoint.publish(Float64(data=value))

    def wait_output(self, condition, what, timeout_s=15.0):
        self.spin_until(lambda: self.output and condition(self.output[-1]), timeout_s, what)


pytestmark = pytest.mark.usefixtures("graph")


def start_drive(tmp_path, *overrides):
    _, proc, log = start_node("drive_node", tmp_path, dict(os.environ), *overrides)
    return proc, log


def stop_drive(proc, log, tmp_path):
    stop_process(proc, timeout_s=10)
    log.close()
    return (tmp_path / "drive_node.log").read_text()


def ramp_rate_hz_s(supply, lo_hz, hi_hz):
    """Slope of the output frequency (from w_ss) against the drive's stamps, between lo and hi."""
    pts = [(t, w * POLE_PAIRS / (2 * math.pi)) for t, w, _ in supply]
    pts = [(t, f) for t, f in pts if lo_hz < f < hi_hz]
    assert len(pts) >= 5, f"only {len(pts)} samples on the ramp"
    t, f = np.array(pts).T
    return np.polyfit(t - t[0], f, 1)[0]


@pytest.fixture
def drive():
    """A drive_node in this process beside the probe, on the probe's executor (the tests on the
    wall clock need no process of their own; the one on simulation time below starts one)."""
    # 3 s to 60 Hz: 20 Hz/s. The default skip band stays in: the ramp crosses it at the same rate.
    node = DriveNode(
        {
            "accel_time_s": 3.0,
            "decel_time_s": 3.0,
            "max_frequency_hz": MAX_HZ,
            "stall_trip_time_s": 0.5,
            "modbus_enabled": False,
        }
    )
    probe = Probe("drive_probe")
    probe.executor.add_node(node)
    yield probe
    probe.executor.remove_node(node)
    node.destroy_node()
    probe.close()


def test_drive_ramps_at_the_configured_rate_refuses_bad_setpoints_and_stops(drive):
    reply = drive.trigger("start")
    assert reply.success, reply.message
    drive.publish_setpoint(20.0)
    drive.wait_output(lambda f: f == 20.0, "the output to reach 20 Hz")
    # The two topics arrive independently: wait for the supply sample of the same tick.
    w_expected = 2 * math.pi * 20.0 / POLE_PAIRS  # 62.83 rad/s
    drive.spin_until(
        lambda: drive.supply and drive.supply[-1][1] == pytest.approx(w_expected, rel=1e-12),
        what="motor_supply at 20 Hz",
    )
    assert ramp_rate_hz_s(drive.supply, 1.0, 19.0) == pytest.approx(20.0, rel=0.10)
    _, w_ss, w_ut = drive.supply[-1]
    assert w_ut == pytest.approx(0.9 * w_ss, rel=1e-12)

    for bad, shown in ((math.nan, "nan"), (-5.0, "-5.0")):
        drive.publish_setpoint(bad)
        drive.spin_until(
            lambda: any(shown in w and "refused" in w for w in drive.warnings),
            what=f"the WARN refusing {shown}",
        )
        seen = len(drive.output)
        drive.spin_until(lambda: len(drive.output) >= seen + 20, what="more output samples")
        assert drive.output[seen:] == [20.0] * (len(drive.output) - seen)

    drive.publish_setpoint(75.0)
    drive.spin_until(
        lambda: any("75" in w and "clamped" in w for w in drive.warnings), what="the clamp WARN"
    )
    drive.wait_output(lambda f: f == MAX_HZ, "the output to reach the maximum")

    reply = drive.trigger("stop")
    assert reply.success, reply.message
    start = len(drive.supply)
    drive.wait_output(lambda f: f == 0.0, "the output to ramp down to 0")
    assert ramp_rate_hz_s(drive.supply[start:], 1.0, MAX_HZ - 1.0) == pytest.approx(
        -20.0, rel=0.10
    )
    drive.diagnostics.clear()
    drive.spin_until(lambda: drive.diagnostics, what="/diagnostics")
    diag = drive.diagnostics[-1]
    assert diag["state"] == "stopped" and diag["fault"] == ""
    assert (
        float(diag["output_frequency_hz"]) == 0.0 and float(diag["synchronous_speed_rad_s"]) == 0.0
    )
    assert float(diag["reference_hz"]) == 75.0


def test_drive_trips_on_stalled_vibrators_and_resets(drive):
    reply = drive.trigger("reset_fault")
    assert reply.success and "no fault" in reply.message
    assert drive.trigger("start").success
    drive.publish_setpoint(20.0)
    drive.wait_output(lambda f: f == 20.0, "the output to reach 20 Hz")
    w_ss = 2 * math.pi * 20.0 / POLE_PAIRS
    stalled = JointState(
        name=["trough_x", "vibrator_1", "vibrator_2"], velocity=[0.0, 0.5 * w_ss, -0.5 * w_ss]
    )

    def feed_until_tripped():
        drive.joint_states.publish(stalled)
        return drive.output[-1] == 0.0

    drive.spin_until(
        feed_until_tripped, what="the stall trip"
    )  # slip 0.5 for stall_trip_time_s 0.5 s
    drive.spin_until(
        lambda: any("motor stalled" in w for w in drive.warnings), what="the fault ERROR"
    )
    drive.spin_until(
        lambda: drive.supply[-1][1:] == (0.0, 0.0), what="the motors to be switched off"
    )
    reply = drive.trigger("start")
    assert not reply.success and "reset_fault" in reply.message
    reply = drive.trigger("reset_fault")
    assert reply.success, reply.message
    drive.diagnostics.clear()
    drive.spin_until(lambda: drive.diagnostics, what="/diagnostics")
    assert drive.diagnostics[-1]["state"] == "stopped"


def test_drive_refuses_a_bad_runtime_parameter_with_the_reason(drive):
    value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=-1.0)
    result = drive.call(
        drive.set_parameters,
        SetParameters.Request(parameters=[Parameter(name="accel_time_s", value=value)]),
        repeatable=False,
    ).results[0]
    assert not result.successful and "accel_time_s" in result.reason and "-1.0" in result.reason


def test_drive_with_sim_time_ramps_in_simulation_time(tmp_path):
    proc, log = start_drive(
        tmp_path,
        "use_sim_time:=true",
        "accel_time_s:=6.0",
        f"max_frequency_hz:={MAX_HZ}",
        "modbus_enabled:=false",
    )
    probe = Probe("drive_sim_probe")
    try:
        assert probe.trigger("start").success
        probe.publish_setpoint(5.0)  # 10 Hz/s, so 0.5 s of simulation time
        # a clock that starts far from zero: the first tick must not integrate the jump
        t0 = 1000.0
        sim_t = t0
        while not (probe.output and probe.output[-1] == 5.0):
            assert sim_t < t0 + 30.0, "no ramp in simulation time"
            sim_t += 0.005
            probe.clock.publish(Clock(clock=rclpy.time.Time(seconds=sim_t).to_msg()))
            probe.executor.spin_once(timeout_sec=0.005)
        stamps = [t for t, w, _ in probe.supply if w > 0.0]
        assert t0 <= stamps[0] <= sim_t  # stamped with simulation time
        assert ramp_rate_hz_s(probe.supply, 0.5, 4.5) == pytest.approx(10.0, rel=0.10)
    finally:
        probe.close()
        text = stop_drive(proc, log, tmp_path)
    assert "Traceback" not in text, text


def test_a_flood_of_refused_setpoints_is_a_few_warn_lines_and_a_count(drive):
    # 1000 refusals in 1.2 s were 1000 WARN lines (the Modbus path had its burst limit already)
    flood = drive.node.create_publisher(Float64, "drive/frequency_setpoint", latched(100))
    for _ in range(60):
        flood.publish(Float64(data=math.nan))
    drive.spin_until(
        lambda: sum("nan" in w for w in drive.warnings) >= 5, what="the first refusals"
    )
    drive.spin_for(0.3)
    time.sleep(1.0)  # the window ends: the next refusal carries the count of those left out
    drive.publish_setpoint(-7.0)
    drive.spin_until(
        lambda: any("-7.0" in w for w in drive.warnings), what="the refusal after the window"
    )
    # log_throttle.BURST a window: 5, or 10 where a slow host spread the 60 over two windows
    assert 5 <= sum("nan" in w for w in drive.warnings) <= 10
    counted = [w for w in drive.warnings if "more not logged: more than 5 in 1 s" in w]
    assert len(counted) >= 1, drive.warnings
