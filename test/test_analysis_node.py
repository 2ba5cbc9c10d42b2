"""analysis_node as a real process, fed over DDS by the test's own synthetic publisher.

The test plays sim_node and drive_node on simulation time (starting at 1000 s, so a wall-clock
stamp would stand out): a known 26 Hz, 1.5 mm trough vibration at 30 deg on trough/displacement
(500 Hz), 20 feed markers with known velocities on feed/particles (200 Hz), the drive's output
frequency; then a slow ramp-down, then a vibration above the camera's Nyquist limit. The scenario
runs once (module fixture); the tests check what the node published. Default node parameters
(shipped config) except use_sim_time and the diagnostics period.
"""

import math
import time

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Pose, PoseArray, PolygonStamped, TwistStamped, Vector3Stamped
from rcl_interfaces.msg import Log, Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64

from processes import node_process
from ros_graph import GraphNode, latched, stamp_s

T0 = 1000.0
DISPLACEMENT_HZ = 500.0
PARTICLES_HZ = 200.0
CHUNK_S = 0.01  # simulation time published per step
REAL_TIME_FACTOR = 1.0  # as the sim publishes; faster starves the node on a loaded 2-core machine
FREQUENCY_HZ, AMPLITUDE_M, DIRECTION_DEG = 26.0, 1.5e-3, 30.0
POLE_PAIRS = 2  # the test's "drive": vibration frequency = output frequency / 2
VELOCITIES = np.linspace(0.25, 0.45, 20)  # mean 0.35 m/s
STEADY_S = 4.0
RAMP_RATE_HZ_S = (
    0.4  # of the drive output: 0.2 Hz/s of vibration, 0.4 Hz per 2 s window (< 0.5 Hz bins)
)
RAMP_END_HZ = 48.8
HOLD_S = 3.0  # > ramp_end_hold_s (2 s): the ramp counts as finished
ABOVE_NYQUIST_HZ = 60.0

SENSOR = QoSProfile(
    depth=200, reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE
)
LATCHED = latched()


class Rig(GraphNode):
    """Publishers of the inputs and recorders of everything analysis_node publishes."""

    def __init__(self):
        super().__init__("analysis_test_rig", timeout_s=20.0)
        n = self.node
        self.clock = n.create_publisher(Clock, "/clock", 10)
        self.displacement = n.create_publisher(Vector3Stamped, "trough/displacement", SENSOR)
        self.particles = n.create_publisher(PoseArray, "feed/particles", SENSOR)
        self.drive = n.create_publisher(Float64, "drive/output_frequency", 10)
        self.got = {
            k: []
            for k in ("vibration", "transport", "spectrum", "characteristic", "diagnostics", "log")
        }
        n.create_subscription(Vector3Stamped, "analysis/vibration", self._keep("vibration"), 100)
        n.create_subscription(
            TwistStamped, "analysis/transport_velocity", self._keep("transport"), 100
        )
        n.create_subscription(PolygonStamped, "analysis/spectrum", self._keep("spectrum"), 100)
        n.create_subscription(
            PolygonStamped, "analysis/characteristic", self._keep("characteristic"), LATCHED
        )
        n.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 100)
        n.create_subscription(Log, "/rosout", self._on_log, latched(100))
        self.set_parameters = n.create_client(SetParameters, "analysis_node/set_parameters")
        self.phase = "start"
        # The vibration phase is integrated chunk by chunk from the drive's frequency, as in a
        # machine.
        self._phase_at, self._phase_t, self._phase_f = 0.0, T0, FREQUENCY_HZ

    def _keep(self, key):
        return lambda msg: self.got[key].append((self.phase, msg))

    def _on_diagnostics(self, msg):
        for status in msg.status:
            if status.name == "/analysis_node: camera":
                self.got["diagnostics"].append((self.phase, status, stamp_s(msg.header.stamp)))

    def _on_log(self, msg):
        if msg.name == "analysis_node":
            self.got["log"].append((msg.level, msg.msg))

    def publish_segment(self, t_start, duration_s, drive_hz):
        """``duration_s`` of simulation from ``t_start``; ``drive_hz(t)`` is the drive output
        (Hz)."""
        t = t_start
        wall0, sim0 = time.monotonic(), t_start
        while t < t_start + duration_s - 1e-9:
            t_next = t + CHUNK_S
            self.clock.publish(Clock(clock=rclpy.time.Time(seconds=t_next).to_msg()))
            for ti in (
                np.arange(
                    math.ceil(t * DISPLACEMENT_HZ - 1e-6),
                    math.ceil(t_next * DISPLACEMENT_HZ - 1e-6),
                )
                / DISPLACEMENT_HZ
            ):
                s = AMPLITUDE_M * math.sin(self.phase_rad(ti))
                msg = Vector3Stamped()
                msg.header.stamp = rclpy.time.Time(seconds=ti).to_msg()
                msg.header.frame_id = "conveyor_base"
                b = math.radians(DIRECTION_DEG)
                msg.vector.x, msg.vector.z = s * math.cos(b), s * math.sin(b)
                self.displacement.publish(msg)
            for ti in (
                np.arange(
                    math.ceil(t * PARTICLES_HZ - 1e-6), math.ceil(t_next * PARTICLES_HZ - 1e-6)
                )
                / PARTICLES_HZ
            ):
                msg = PoseArray()
                msg.header.stamp = rclpy.time.Time(seconds=ti).to_msg()
                hop = 1e-3 * math.sin(2 * math.pi * FREQUENCY_HZ * ti)
                msg.poses = [Pose() for _ in VELOCITIES]
                for pose, v in zip(msg.poses, VELOCITIES):
                    pose.position.x = v * (ti - T0) + hop
                self.particles.publish(msg)
            self.drive.publish(Float64(data=drive_hz(t_next)))
            self._advance_phase(t, t_next, drive_hz)
            t = t_next
            self.executor.spin_once(timeout_sec=0.0)
            lag = (t - sim0) / REAL_TIME_FACTOR - (time.monotonic() - wall0)
            if lag > 0:
                time.sleep(lag)
        return t

    def phase_rad(self, ti):
        return self._phase_at + 2 * math.pi * self._phase_f * (ti - self._phase_t)

    def _advance_phase(self, t, t_next, drive_hz):
        self._phase_at = self.phase_rad(t_next)
        self._phase_t = t_next
        self._phase_f = drive_hz(t_next) / POLE_PAIRS


@pytest.fixture(scope="module")
def scenario(graph, tmp_path_factory):
    with node_process(
        "analysis_node",
        tmp_path_factory.mktemp("analysis"),
        graph,
        "use_sim_time:=true",
        "diagnostics_period_s:=0.25",
        timeout_s=10,
    ):
        rig = Rig()
        try:
            rig.spin_until(
                lambda: (
                    rig.displacement.get_subscription_count()
                    and rig.particles.get_subscription_count()
                    and rig.drive.get_subscription_count()
                    and rig.clock.get_subscription_count()
                    and rig.node.count_publishers("analysis/characteristic")
                ),
                30.0,
                "analysis_node to start",
            )
            time.sleep(0.5)  # let the node's subscriptions see our publishers too
            f_drive = FREQUENCY_HZ * POLE_PAIRS
            rig.phase = "steady"
            t = rig.publish_segment(T0, STEADY_S, lambda _: f_drive)
            rig.steady_end = t
            ramp_start = t
            ramp_s = (f_drive - RAMP_END_HZ) / RAMP_RATE_HZ_S
            rig.phase = "ramp"
            t = rig.publish_segment(
                t,
                ramp_s + HOLD_S,
                lambda ti: max(f_drive - RAMP_RATE_HZ_S * (ti - ramp_start), RAMP_END_HZ),
            )
            rig.spin_until(
                lambda: any("finished" in m for _, m in rig.got["log"]),
                10.0,
                "the ramp-down to finish",
            )
            rig.phase = "above_nyquist"

            def warned():
                return any(
                    s.level == DiagnosticStatus.WARN
                    for p, s, _ in rig.got["diagnostics"]
                    if p == "above_nyquist"
                )

            above_start = t
            while (
                not warned()
            ):  # the reference window needs 2 s of the new vibration, then a report
                assert t < above_start + 10.0, "no Nyquist WARN"
                t = rig.publish_segment(t, 0.5, lambda _: ABOVE_NYQUIST_HZ * POLE_PAIRS)
            rig.t_end = t
            yield rig
        finally:
            rig.close()


def in_phase(rig, key, phase):
    return [m for p, m in rig.got[key] if p == phase]


def test_vibration_of_the_steady_trough_is_measured_within_the_targets(scenario):
    # the first window (2 s) is ready after 2 s, then one every 1 s: 3 within the 4 s of steady
    # running
    # (the node may publish the last of them after the rig has moved on to the ramp)
    vib = [m for _, m in scenario.got["vibration"]][:3]
    assert len(vib) == 3
    for msg in vib:
        assert msg.vector.x == pytest.approx(FREQUENCY_HZ, rel=0.005)
        assert msg.vector.y == pytest.approx(AMPLITUDE_M, rel=0.05)
        assert msg.vector.z == pytest.approx(
            math.radians(DIRECTION_DEG), abs=math.radians(2.0)
        )  # REP-103: rad
        assert (
            T0 + 1.9 <= stamp_s(msg.header.stamp) <= scenario.t_end
        )  # simulation time, not wall time


def test_transport_velocity_of_the_tracked_markers_is_within_the_target(scenario):
    tr = in_phase(scenario, "transport", "steady") + in_phase(scenario, "transport", "ramp")
    assert len(tr) >= 3
    for msg in tr:
        assert msg.twist.linear.x == pytest.approx(VELOCITIES.mean(), rel=0.05)
        assert msg.header.frame_id == "conveyor_base"
        assert T0 <= stamp_s(msg.header.stamp) <= scenario.t_end


def test_spectrum_along_the_vibration_direction_peaks_at_the_vibration(scenario):
    spectra = in_phase(scenario, "spectrum", "steady")
    assert spectra
    points = spectra[-1].polygon.points
    f = np.array([p.x for p in points])
    a = np.array([p.y for p in points])
    assert (
        len(points) == 101 and f[0] == 0.0 and f[-1] == pytest.approx(50.0)
    )  # 200 frames at 100 Hz
    assert f[np.argmax(a)] == pytest.approx(FREQUENCY_HZ, abs=0.5)
    assert a.max() == pytest.approx(
        AMPLITUDE_M, rel=0.05
    )  # 26 Hz sits on a bin of the 0.5 Hz grid


def test_ramp_down_is_collected_into_the_characteristic_and_latched(scenario):
    final = [m for p, m in scenario.got["characteristic"] if p in ("ramp", "above_nyquist")]
    assert final
    points = final[-1].polygon.points
    w = np.array([p.x for p in points])
    a = np.array([p.y for p in points])
    lo, hi = 2 * math.pi * RAMP_END_HZ / POLE_PAIRS, 2 * math.pi * FREQUENCY_HZ
    assert len(points) >= 6  # 0.1 Hz bins over the 1.6 Hz swept in 8 s, one point a second
    assert np.all(w > lo - 1.0) and np.all(w < hi + 1.0) and np.all(np.diff(w) > 0)
    np.testing.assert_allclose(a, AMPLITUDE_M, rtol=0.05)
    # a subscriber that joins later still gets it (transient local)
    late = []
    sub = scenario.node.create_subscription(
        PolygonStamped, "analysis/characteristic", late.append, LATCHED
    )
    scenario.spin_until(lambda: late, 10.0, "the latched characteristic")
    assert [p.x for p in late[-1].polygon.points] == [p.x for p in points]
    scenario.node.destroy_subscription(sub)


def test_diagnostics_report_the_window_state_and_the_nyquist_warning(scenario):
    steady = [(s, t) for p, s, t in scenario.got["diagnostics"] if p == "steady"]
    assert steady
    values = [{kv.key: kv.value for kv in s.values} for s, _ in steady]
    assert values[0]["window_state"] == "filling" or values[0]["frames"] == "0"
    ready = [v for v in values if v["window_state"] == "ready"]
    assert ready and ready[-1]["nyquist_ok"] == "true"
    assert float(ready[-1]["frequency_hz"]) == pytest.approx(FREQUENCY_HZ, rel=0.005)
    assert (
        steady[-1][0].level == DiagnosticStatus.OK
        and steady[-1][0].name == "/analysis_node: camera"
    )
    # the ramp is slow enough for the window: no "ramp too fast" warning
    assert all(
        s.level == DiagnosticStatus.OK for p, s, _ in scenario.got["diagnostics"] if p == "ramp"
    )
    warn = [
        s
        for p, s, _ in scenario.got["diagnostics"]
        if p == "above_nyquist" and s.level == DiagnosticStatus.WARN
    ]
    assert "Nyquist" in warn[-1].message
    assert {kv.key: kv.value for kv in warn[-1].values}["nyquist_ok"] == "false"
    assert any(level == Log.WARN and "Nyquist" in m for level, m in scenario.got["log"])


def set_parameter(rig, name, value):
    request = SetParameters.Request(parameters=[Parameter(name=name, value=value)])
    assert rig.set_parameters.wait_for_service(timeout_sec=10.0)
    future = rig.set_parameters.call_async(request)
    rig.spin_until(future.done, 10.0, "set_parameters")
    return future.result().results[0]


def test_runtime_parameters_are_validated_with_the_reason(scenario):
    bad = set_parameter(
        scenario,
        "taper",
        ParameterValue(type=ParameterType.PARAMETER_STRING, string_value="blackman"),
    )
    assert not bad.successful and "taper" in bad.reason and "blackman" in bad.reason
    combo = set_parameter(
        scenario,
        "nyquist_reference_rate_hz",
        ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=50.0),
    )
    assert not combo.successful and "camera_rate_hz" in combo.reason
    good = set_parameter(
        scenario,
        "taper",
        ParameterValue(type=ParameterType.PARAMETER_STRING, string_value="flattop"),
    )
    assert good.successful
