"""Faults injected into the running twin (real processes on one private graph), issue 11.

sim_node starts pre-synchronised at 160 rad/s with a drive on simulation time running at the same
synchronous speed (50.93 Hz, 2 pole pairs; near-instant ramps so the drive takes over at once), and
analysis_node films it. The tests run in file order and each leaves the twin as the next needs it:
kill -9 of the drive (the machine coasts and the sim says why; sim/reset keeps it unpowered; a
restarted drive takes over), kill -9 of the sim (drive and analysis go STALE; a sim restarted from
rest stays at rest on a stale latched supply; they recover when its time runs again).
"""

import math
import signal
import time

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import Log
from sensor_msgs.msg import JointState

from sim_probe import Probe
from processes import start_node, stop_process
from ros_graph import latched

SPEED_RAD_S = 160.0
SETPOINT_HZ = SPEED_RAD_S * 2 / (2 * math.pi)  # 2 pole pairs
DRIVE_ARGS = (
    "use_sim_time:=true",
    "accel_time_s:=0.05",
    "decel_time_s:=0.05",
    "diagnostics_period_s:=0.5",
    "clock_timeout_s:=1.0",
    "modbus_enabled:=false",  # not the point here, and 5020 may be another twin's
)
OK, WARN, STALE = 0, 1, 3  # diagnostic_msgs/DiagnosticStatus levels


class FaultProbe(Probe):
    def __init__(self):
        super().__init__()
        self.status = {}  # node -> (wall s, level, message, values) of its last /diagnostics
        self.logs = []  # (node, text) at WARN and above
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_status, 100)
        # transient local, as /rosout's writers offer it (with a 10 s lifespan): a node started
        # after the probe logs at once, before the two have matched, and its first logs still come
        self.node.create_subscription(
            Log,
            "/rosout",
            lambda m: self.logs.append((m.name, m.msg)) if m.level >= Log.WARN else None,
            latched(1000),
        )

    def logged(self, node, *words) -> int:
        """How many of ``node``'s logs at WARN and above hold all of ``words``."""
        return sum(n == node and all(w in t for w in words) for n, t in self.logs)

    def wait_logged(self, node, *words, what):
        """Spin until ``node`` has logged ``words``: /rosout is another topic than /diagnostics,
        so a log may arrive after the report that follows it."""
        self.spin_until(lambda: self.logged(node, *words) >= 1, what=what)

    def _on_status(self, msg):
        for s in msg.status:
            self.status[s.name.split(":")[0].split("/")[-1]] = (  # "/ns/node: what" -> node
                time.monotonic(),
                ord(s.level),
                s.message,
                {kv.key: kv.value for kv in s.values},
            )

    def wait_status(self, node, condition, what, timeout_s=40.0):
        """Wait for a report of ``node`` from now on with ``condition(level, message, values)``."""
        since = time.monotonic()

        def met():
            s = self.status.get(node)
            return s is not None and s[0] > since and condition(*s[1:])

        assert self.client.spin_until(met, timeout_s), (
            f"timed out waiting for {what}; last: {self.status.get(node)}"
        )
        return self.status[node]

    def sim_value(self, key):
        return float(self.status["sim_node"][3][key])


class Twin:
    def __init__(self, env, log_dir):
        self.env, self.log_dir, self.procs, self.logs = env, log_dir, {}, []
        self.probe = FaultProbe()

    def start(self, name, *overrides):
        _, proc, log = start_node(name, self.log_dir, self.env, *overrides)
        self.procs[name] = proc
        self.logs.append((name, log))

    def kill(self, name):
        proc = self.procs[name]
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        assert proc.returncode == -signal.SIGKILL

    def run_drive(self):
        """Start a drive and run it at the working point (as scenario starts do)."""
        self.start("drive_node", *DRIVE_ARGS)
        # A killed drive's services stay in the graph until its lease runs out: call the new one
        # only once it is up (it reports on the wall clock).
        self.probe.wait_status(
            "drive_node", lambda lv, m, v: True, "the new drive's first report", 60.0
        )
        assert self.probe.client.trigger("drive/start").success
        self.probe.client.send_setpoint(SETPOINT_HZ)


@pytest.fixture(scope="module")
def twin(graph, tmp_path_factory):
    twin = Twin(graph, tmp_path_factory.mktemp("faults"))
    try:
        twin.run_drive()
        twin.start(
            "sim_node",
            f"initial_synchronous_speed_rad_s:={SPEED_RAD_S}",
            "diagnostics_period_s:=0.5",
        )
        twin.start(
            "analysis_node",
            "use_sim_time:=true",
            "diagnostics_period_s:=0.5",
            "clock_timeout_s:=1.0",
        )
        yield twin
    finally:
        twin.probe.close()
        for proc in twin.procs.values():
            stop_process(proc)
        for name, log in twin.logs:
            log.close()
        for path in twin.log_dir.iterdir():
            assert "Traceback" not in path.read_text(), path.read_text()


def _on_drive(level, message, values):
    return (
        values["motor_supply"] == "drive"
        and abs(float(values["synchronous_speed_rad_s"]) - SPEED_RAD_S) < 0.01
        and float(values["vibrator_1_speed_rad_s"]) > 0.95 * SPEED_RAD_S
    )


def test_a_killed_drive_leaves_the_motors_unpowered_and_the_sim_says_why(twin):
    p = twin.probe
    working = p.wait_status(
        "sim_node", _on_drive, "the machine at the working point on the drive's supply", 90.0
    )
    # a drive starved of CPU on a loaded machine may have lapsed before: count from here
    losses_before = int(working[3]["motor_supply_losses"])
    twin.kill("drive_node")
    level, message, values = p.wait_status(
        "sim_node",
        lambda lv, m, v: v["motor_supply"] == "none",
        "the sim to notice the dead drive",
    )[1:]
    assert level == WARN
    assert "no motor supply from the drive for" in message and "motors unpowered" in message
    assert (
        float(values["synchronous_speed_rad_s"]) == 0.0
        and float(values["breakdown_speed_rad_s"]) == 0.0
    )
    assert int(values["motor_supply_losses"]) == losses_before + 1
    p.wait_logged("sim_node", "motors unpowered", what="the sim's log: motors unpowered")
    # The bearings alone take a time constant J/b_s of about 1.1 s: the vibrators coast down.
    p.wait_status(
        "sim_node",
        lambda lv, m, v: float(v["vibrator_1_speed_rad_s"]) < 0.8 * SPEED_RAD_S,
        "the vibrators to coast below 80 % of their speed",
    )


def test_a_reset_with_the_drive_dead_keeps_the_motors_unpowered(twin):
    p = twin.probe
    reply = p.trigger("reset")
    assert reply.success and "motors unpowered" in reply.message, reply.message
    # back at the pre-synchronised state, but not on the start supply: the drive had spoken
    _, level, _, values = p.wait_status(
        "sim_node",
        lambda lv, m, v: float(v["sim_time_s"]) > 1.0,
        "1 s of simulation after the reset",
    )
    assert level == WARN and values["motor_supply"] == "none"
    assert float(values["synchronous_speed_rad_s"]) == 0.0
    assert float(values["vibrator_1_speed_rad_s"]) < 0.9 * SPEED_RAD_S


def test_a_restarted_drive_takes_over(twin):
    twin.run_drive()
    twin.probe.wait_status(
        "sim_node", _on_drive, "the vibrators back at speed on the new drive's supply", 90.0
    )


def test_a_killed_sim_makes_the_drive_and_the_analysis_stale(twin):
    p = twin.probe
    p.wait_status("drive_node", lambda lv, m, v: lv == OK, "the drive at level OK")
    twin.kill("sim_node")
    for node in ("drive_node", "analysis_node"):
        _, message, values = p.wait_status(
            node, lambda lv, m, v: lv == STALE, f"{node} to report STALE"
        )[1:]
        assert "simulation time stopped at t = " in message, message
        assert float(values["clock_still_s"]) >= 1.0  # clock_timeout_s, to the 0.1 s shown
    assert "at_reference" in p.status["drive_node"][2]  # the last state, no longer claimed at OK


def test_a_sim_restarted_from_rest_with_the_drive_dead_stays_at_rest_on_a_stale_latched_supply(
    twin,
):
    p = twin.probe
    twin.kill("drive_node")
    # what the dead drive's last latched sample looked like, stamped in the old run's time
    stale = JointState(
        name=["synchronous_speed", "breakdown_speed"], velocity=[SPEED_RAD_S, 0.9 * SPEED_RAD_S]
    )
    stale.header.stamp = rclpy.time.Time(seconds=30.0).to_msg()
    p.node.create_publisher(JointState, "drive/motor_supply", latched()).publish(stale)
    twin.start("sim_node", "diagnostics_period_s:=0.5")
    _, level, message, values = p.wait_status(
        "sim_node",
        lambda lv, m, v: float(v["sim_time_s"]) > 1.0,
        "1 s of simulation of the restarted sim",
        90.0,
    )
    assert level == WARN and "motors unpowered" in message
    assert values["motor_supply"] == "none" and float(values["synchronous_speed_rad_s"]) == 0.0
    assert abs(float(values["vibrator_1_speed_rad_s"])) < 0.01
    p.wait_logged(
        "sim_node",
        "refused: stamped 30.000 s, ahead of simulation time",
        what="the sim's log refusing the stale supply",
    )
    # the analysis's clock went back to the new run and moves: no longer stale
    p.wait_status("analysis_node", lambda lv, m, v: lv != STALE, "analysis_node to recover")


def test_a_drive_started_on_the_restarted_sim_powers_it_and_is_not_stale(twin):
    twin.run_drive()
    p = twin.probe
    p.wait_status("drive_node", lambda lv, m, v: lv == OK, "the new drive at level OK")
    p.wait_status(
        "sim_node",
        lambda lv, m, v: (
            v["motor_supply"] == "drive" and float(v["vibrator_1_speed_rad_s"]) > 10.0
        ),
        "the machine to run up on the drive",
    )


_PLAIN_PUBLISHER = """
import sys, time, rclpy
from std_msgs.msg import Float64
rclpy.init()
node = rclpy.create_node("plain_setpoint_publisher")
pub = node.create_publisher(Float64, "drive/frequency_setpoint", 10)  # default QoS: volatile
end = time.monotonic() + float(sys.argv[2])
while time.monotonic() < end:
    pub.publish(Float64(data=float(sys.argv[1])))
    time.sleep(0.1)
"""


def test_setpoints_from_a_default_qos_publisher_in_another_process_reach_the_drive(twin):
    import subprocess
    import sys

    proc = subprocess.Popen([sys.executable, "-c", _PLAIN_PUBLISHER, "45.5", "60"], env=twin.env)
    try:
        twin.probe.wait_status(
            "drive_node",
            lambda lv, m, v: float(v["reference_hz"]) == 45.5,
            "the drive to take the volatile setpoint",
            60.0,
        )
    finally:
        stop_process(proc)


def test_a_latched_setpoint_reaches_both_of_the_drives_readers_but_is_taken_once(twin):
    p = twin.probe
    p.client.send_setpoint(75.0)  # above max_frequency_hz: each one taken is logged as clamped
    p.wait_status(
        "drive_node", lambda lv, m, v: float(v["reference_hz"]) == 75.0, "the latched setpoint"
    )
    # the first log waited for, then a second given the time to show
    p.wait_logged("drive_node", "75", "clamped", what="the drive's log of the clamped setpoint")
    p.spin_for(1.0)
    assert p.logged("drive_node", "75", "clamped") == 1
