"""sim_node observed and driven over DDS by the test's own rclpy node: the Probe (recorders for
everything sim_node publishes, the client side of its services) and the sim_node the
test_sim_node_* modules start (presynchronised at SPEED with FEED_KG, shipped config otherwise).
"""

import time
from contextlib import contextmanager

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray, TwistStamped, Vector3Stamped
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from processes import node_process
from ros_graph import GraphNode, stamp_s
from conveyor_twin.params.sim import SIM_PARAMS
from conveyor_twin.params.spec import load_node_params

SPEED = 160.0
FEED_KG = 1.0
_SHIPPED = load_node_params(SIM_PARAMS, "sim_node")
RATES = {
    "displacement": _SHIPPED["displacement_rate_hz"],
    "joint_states": _SHIPPED["joint_state_rate_hz"],
    "particles": _SHIPPED["particles_rate_hz"],
    "clock": _SHIPPED["clock_rate_hz"],
}
CHUNK_S = _SHIPPED["chunk_duration_s"]
SENSOR = QoSProfile(depth=5000, reliability=ReliabilityPolicy.BEST_EFFORT)
#: every sample stream Probe.record_streams can record
STREAMS = ("displacement", "tau", "feed_velocity", "joints", "particles")


class Probe(GraphNode):
    """Recorders for everything sim_node publishes, and the client side of its services."""

    def __init__(self):
        super().__init__("sim_probe")
        self.clock = []  # (wall s, sim s)
        self.displacement = []  # (stamp, x, z, frame)
        self.tau = []  # (stamp, position, velocity, effort)
        self.feed_velocity = []  # (stamp, v)
        self.joints = []  # (stamp, names, positions, velocities)
        self.particles = []  # (stamp, n poses, frame, xs, zs)
        self.diagnostics = []  # (wall s, level, message, values)
        n = self.node
        n.create_subscription(
            Clock,
            "/clock",
            lambda m: self.clock.append((time.monotonic(), stamp_s(m.clock))),
            5000,
        )
        n.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 100)
        self._streams = []

    def record_streams(self, names=STREAMS):
        """Subscribe the sample streams (a Python executor cannot take all of them for long on a
        busy machine)."""
        n = self.node
        subscriptions = {
            "displacement": (
                Vector3Stamped,
                "trough/displacement",
                lambda m: self.displacement.append(
                    (stamp_s(m.header.stamp), m.vector.x, m.vector.z, m.header.frame_id)
                ),
            ),
            "tau": (
                JointState,
                "eliminator/tau",
                lambda m: self.tau.append(
                    (stamp_s(m.header.stamp), m.position[0], m.velocity[0], m.effort[0])
                ),
            ),
            "feed_velocity": (
                TwistStamped,
                "feed/velocity",
                lambda m: self.feed_velocity.append((stamp_s(m.header.stamp), m.twist.linear.x)),
            ),
            "joints": (
                JointState,
                "joint_states",
                lambda m: self.joints.append(
                    (stamp_s(m.header.stamp), list(m.name), list(m.position), list(m.velocity))
                ),
            ),
            "particles": (
                PoseArray,
                "feed/particles",
                lambda m: self.particles.append(
                    (
                        stamp_s(m.header.stamp),
                        len(m.poses),
                        m.header.frame_id,
                        [p.position.x for p in m.poses],
                        [p.position.z for p in m.poses],
                    )
                ),
            ),
        }
        for name in names:
            self._streams.append(n.create_subscription(*subscriptions[name], SENSOR))

    def stop_streams(self):
        for subscription in self._streams:
            self.node.destroy_subscription(subscription)
        self._streams = []

    def _on_diagnostics(self, msg):
        for s in msg.status:
            if s.name == "/sim_node: simulation":
                self.diagnostics.append(
                    (
                        time.monotonic(),
                        ord(s.level),
                        s.message,
                        {kv.key: kv.value for kv in s.values},
                    )
                )

    def sim_time(self):
        return self.clock[-1][1] if self.clock else 0.0

    def next_diagnostics(self, what="/diagnostics"):
        seen = len(self.diagnostics)
        self.spin_until(lambda: len(self.diagnostics) > seen, what=what)
        return self.diagnostics[-1]

    def trigger(self, name):
        return self.client.trigger(f"sim/{name}")

    def set(self, name, value):
        return self.client.set_parameter("sim_node", name, value)


@contextmanager
def started_sim(graph, log_dir, streams=(), params=()):
    """sim_node presynchronised at SPEED with FEED_KG (diagnostics every 0.5 s, and ``params``,
    each NAME:=VALUE) and a Probe on it recording ``streams``, once its first /clock has arrived;
    at the end the node must exit 0 without a traceback."""
    with node_process(
        "sim_node",
        log_dir,
        graph,
        f"initial_synchronous_speed_rad_s:={SPEED}",
        f"feed_mass_kg:={FEED_KG}",
        "diagnostics_period_s:=0.5",
        *params,
    ) as proc:
        probe = Probe()
        try:
            if streams:
                probe.record_streams(streams)
            # The node starts integrating when it is ready, whether or not this probe has been
            # matched yet: what a test records starts at the first sample that arrives.
            probe.spin_until(lambda: probe.clock, timeout_s=90.0, what="the first /clock")
            yield probe
        finally:
            probe.close()
    assert proc.returncode == 0, (log_dir / "sim_node.log").read_text()
