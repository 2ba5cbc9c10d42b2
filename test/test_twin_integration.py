"""sim_node + drive_node (+ analysis_node) as real processes on one isolated graph.

The drive runs on the simulation's /clock (use_sim_time) with a short ramp (2 s to 60 Hz). The
test starts it, sends 50.93 Hz (2 pole pairs: 160 rad/s synchronous) through the client the CLI
uses, and follows the ramp in drive/motor_supply (stamped with simulation time) and the vibrator
speeds in joint_states up to the working point; then every kind of bad input, while the twin runs.
"""

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest
from geometry_msgs.msg import Vector3Stamped
from rcl_interfaces.msg import Log
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from conveyor_twin.cli.up_children import Child, stop_children
from conveyor_twin.physics import layout as L
from conveyor_twin.physics.harmonics import harmonic, motion_ellipse, whole_periods
from processes import assert_clean_exits, start_node, stop_process
from ros_graph import latched, stamp_s
from sim_probe import Probe

SETPOINT_HZ = 50.93
POLE_PAIRS = 2
ACCEL_TIME_S = 2.0  # 0 -> 60 Hz: 30 Hz/s
MAX_HZ = 60.0
SLIP = 0.1  # the drive's breakdown_slip (shipped)
#: how far (simulation time) the sim may apply a supply after the drive stamped it: the drive ticks
#: on /clock, the sim takes the new supply at its next chunk
SUPPLY_LATENCY_S = 0.1
HAS_ANALYSIS = importlib.util.find_spec("conveyor_twin.nodes.analysis_node") is not None
LATCHED = latched()
LATCHED_HISTORY = latched(5000)


class TwinProbe(Probe):
    def __init__(self):
        super().__init__()
        self.supply = []  # (stamp, w_ss, w_ut)
        self.output = []  # drive/output_frequency
        self.vibration = []  # (stamp, frequency Hz, amplitude m, direction deg)
        self.logs = []  # (node, level, text) at WARN and above
        n = self.node
        n.create_subscription(
            JointState,
            "drive/motor_supply",
            lambda m: self.supply.append((stamp_s(m.header.stamp), *m.velocity)),
            LATCHED_HISTORY,
        )
        n.create_subscription(
            Float64, "drive/output_frequency", lambda m: self.output.append(m.data), 1000
        )
        n.create_subscription(
            Vector3Stamped,
            "analysis/vibration",
            lambda m: self.vibration.append(
                (stamp_s(m.header.stamp), m.vector.x, m.vector.y, math.degrees(m.vector.z))
            ),
            100,
        )  # topic: rad
        n.create_subscription(
            Log,
            "/rosout",
            lambda m: self.logs.append((m.name, m.level, m.msg)) if m.level >= Log.WARN else None,
            latched(1000),  # as /rosout's writers offer it: a node's logs from before the match
        )
        # the QoS of the topics' subscribers (a volatile publisher would not reach them)
        self.bad_supply = n.create_publisher(JointState, "drive/motor_supply", LATCHED)
        self.setpoint = n.create_publisher(Float64, "drive/frequency_setpoint", LATCHED)

    def warned(self, node, *words):
        return any(name == node and all(w in text for w in words) for name, _, text in self.logs)


@pytest.fixture(scope="module")
def twin(graph, tmp_path_factory):
    log_dir = tmp_path_factory.mktemp("twin")
    nodes = [
        start_node("sim_node", log_dir, graph, "diagnostics_period_s:=0.5"),
        start_node(
            "drive_node",
            log_dir,
            graph,
            "use_sim_time:=true",
            f"accel_time_s:={ACCEL_TIME_S}",
            f"decel_time_s:={ACCEL_TIME_S}",
            f"max_frequency_hz:={MAX_HZ}",
            "modbus_enabled:=false",
        ),
    ]
    if HAS_ANALYSIS:
        nodes.append(start_node("analysis_node", log_dir, graph, "use_sim_time:=true"))
    probe = TwinProbe()
    probe.record_streams(["joints"])
    try:
        yield probe, nodes
    finally:
        probe.close()
        codes = {name: stop_process(proc) for name, proc, _ in nodes}
        for _, _, log in nodes:
            log.close()
        assert_clean_exits(codes, log_dir)


def supply_at(supply, t):
    """The drive's synchronous speed in force at simulation time ``t`` (latest stamp <= t)."""
    stamps = np.array([s[0] for s in supply])
    i = np.searchsorted(stamps, t, side="right") - 1
    return supply[i][1] if i >= 0 else 0.0


def test_drive_ramp_brings_the_vibrators_to_the_working_point_and_the_trough_vibrates(twin):
    probe, _ = twin
    reply = probe.client.trigger("drive/start")
    assert reply.success, reply.message
    probe.client.send_setpoint(SETPOINT_HZ)
    w_set = 2 * math.pi * SETPOINT_HZ / POLE_PAIRS  # 160.0 rad/s
    probe.spin_until(
        lambda: probe.supply and probe.supply[-1][1] == pytest.approx(w_set, rel=1e-9),
        timeout_s=90.0,
        what="the drive to reach the setpoint",
    )
    ramp_end = probe.supply[-1][0]
    probe.spin_until(
        lambda: probe.sim_time() > ramp_end + 2.0, timeout_s=90.0, what="2 s at the working point"
    )
    assert probe.output[-1] == pytest.approx(SETPOINT_HZ, rel=1e-9)

    # The ramp: 30 Hz/s in simulation time (through the skip band at the same rate).
    ramp = [
        (t, w * POLE_PAIRS / (2 * math.pi))
        for t, w, _ in probe.supply
        if 1.0 < w * POLE_PAIRS / (2 * math.pi) < SETPOINT_HZ - 1.0
    ]
    t, f = np.array(ramp).T
    assert np.polyfit(t, f, 1)[0] == pytest.approx(MAX_HZ / ACCEL_TIME_S, rel=0.10)
    assert all(
        w_ut == pytest.approx((1 - SLIP) * w_ss, rel=1e-9) for _, w_ss, w_ut in probe.supply
    )

    # The vibrators follow the synchronous speed within the slip, both of them, all the way up.
    joints = [(t, v[3], v[4]) for t, _, _, v in probe.joints]
    followed = 0
    for t, v1, v2 in joints:
        w_now, w_before = supply_at(probe.supply, t), supply_at(probe.supply, t - SUPPLY_LATENCY_S)
        if w_before < 20.0:
            continue
        for v in (v1, v2):
            assert (1 - SLIP) * w_before - 0.5 <= v <= w_now + 0.5, (t, v, w_before, w_now)
        followed += 1
    assert followed > 100
    steady = np.array([(t, v1, v2) for t, v1, v2 in joints if t > ramp_end + 1.0])
    speed = float(steady[:, 1:].mean())
    assert (1 - SLIP) * w_set < speed < w_set and speed == pytest.approx(159.77, abs=0.1)
    assert abs(float(np.mean(steady[:, 1] - steady[:, 2]))) < 0.05  # synchronised

    # Steady vibration along ~30 deg at the vibrator speed (joint_states positions at 200 Hz).
    rows = [(t, p[0], p[1]) for t, _, p, _ in probe.joints if t > ramp_end + 1.0]
    t, x, z = np.array(rows).T
    w = whole_periods(t, speed)
    vibration = motion_ellipse(harmonic(t[w], x[w], speed), harmonic(t[w], z[w], speed))
    print(
        f"after the ramp: {speed:.3f} rad/s, trough {vibration.amplitude_m * 1e3:.3f} mm at "
        f"{vibration.direction_deg:.1f} deg"
    )
    assert vibration.amplitude_m > 0.2e-3
    assert vibration.direction_deg == pytest.approx(
        29.5, abs=5.0
    )  # still settling (seconds of time constant)
    if HAS_ANALYSIS:
        probe.spin_until(
            lambda: any(s > ramp_end + 2.0 for s, *_ in probe.vibration),
            timeout_s=60.0,
            what="a camera estimate of the steady vibration",
        )
        _, frequency_hz, amplitude_m, direction_deg = next(
            v for v in probe.vibration if v[0] > ramp_end + 2.0
        )
        assert frequency_hz == pytest.approx(
            speed / (2 * math.pi), abs=0.5
        )  # 2 s window: 0.5 Hz bins
        assert direction_deg == pytest.approx(29.5, abs=5.0)


def test_every_bad_input_is_refused_while_the_twin_keeps_running(twin):
    probe, nodes = twin
    client = probe.client
    for bad, shown in ((math.nan, "nan"), (-5.0, "-5.0")):
        probe.setpoint.publish(Float64(data=bad))
        probe.spin_until(
            lambda: probe.warned("drive_node", shown, "refused"),
            what=f"the drive refusing {shown}",
        )
    for node, name, value, words in (
        ("drive_node", "accel_time_s", -1.0, ("accel_time_s", "-1.0")),
        ("sim_node", "feed_mass_kg", -1.0, ("feed_mass_kg", "-1.0", "allowed")),
        ("sim_node", "feed_mass_kg", math.nan, ("feed_mass_kg", "nan")),
        ("sim_node", "excitation_n", 50, ("excitation_n", "40, 80")),
        ("sim_node", "real_time_factor", -1.0, ("real_time_factor", "-1.0")),
        ("sim_node", "contact_stiffness_n_m", 1.0, ("read-only", "contact_stiffness_n_m")),
    ):
        result = client.set_parameter(node, name, value)
        assert not result.successful and all(w in result.reason for w in words), (
            name,
            result.reason,
        )
    # A supply the motors cannot have: break-down above synchronous, and not a number. The sim
    # reads the topic at depth 1, so the drive's next supply (100 Hz) may overwrite one before it
    # is taken: sent until refused.
    for velocity, shown in (
        ([100.0, 150.0], "above the synchronous speed"),
        ([math.nan, 0.0], "nan"),
    ):

        def refused():
            probe.bad_supply.publish(
                JointState(name=["synchronous_speed", "breakdown_speed"], velocity=velocity)
            )
            probe.spin_for(0.2)
            return probe.warned("sim_node", "drive/motor_supply refused", shown)

        probe.spin_until(refused, what=f"the sim refusing a supply ({shown})")
    reply = client.trigger("sim/step")
    assert not reply.success and "sim/pause" in reply.message
    reply = client.trigger("drive/reset_fault")
    assert reply.success and "no fault" in reply.message

    # Still running at the working point, every process alive, time going on.
    t0 = probe.sim_time()
    probe.spin_until(lambda: probe.sim_time() > t0 + 0.5, what="simulation time to go on")
    assert probe.output[-1] == pytest.approx(SETPOINT_HZ, rel=1e-9)
    _, _, _, velocities = probe.joints[-1]
    assert velocities[L.PHI1] == pytest.approx(159.77, abs=0.5)
    assert all(proc.poll() is None for _, proc, _ in nodes)
    diag = probe.next_diagnostics()
    assert (
        diag[1] != 2 and float(diag[3]["feed_mass_kg"]) == 1.0 and diag[3]["excitation_n"] == "40"
    )


def test_twin_stops_cleanly_on_sigint_sim_first(twin):
    # as `conveyor-twin up` stops it (up_children.stop_children says why in that order)
    _, nodes = twin
    killed = stop_children([Child(name, proc) for name, proc, _ in nodes])
    log_dir = Path(nodes[0][2].name).parent
    assert_clean_exits({name: proc.returncode for name, proc, _ in nodes}, log_dir)
    assert killed == []
