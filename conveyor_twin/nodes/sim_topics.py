"""sim_node's SPEC topics: one table of what each sample stream publishes, one reused message a
topic, and a row of a ``runner/samples`` table written into the stream's messages.

Positions are from the static equilibrium under the current feed, in frame ``conveyor_base``;
the columns of each row are named in ``runner/samples.py``. Interfaces: docs/architecture.md.
"""

from __future__ import annotations

from typing import Callable

from geometry_msgs.msg import Pose, PoseArray, TwistStamped, Vector3Stamped, WrenchStamped
from rclpy.node import Node
from rclpy.qos import ReliabilityPolicy
from sensor_msgs.msg import JointState

from conveyor_twin.nodes import interface as I
from conveyor_twin.physics import layout as L

_BEST, _RELIABLE = ReliabilityPolicy.BEST_EFFORT, ReliabilityPolicy.RELIABLE

#: each sample stream's topics, in publishing order: (topic, reliability, its message)
TOPICS: dict[str, tuple[tuple[str, ReliabilityPolicy, Callable[[], object]], ...]] = {
    "displacement": (
        (I.TROUGH_DISPLACEMENT, _BEST, Vector3Stamped),
        (I.ELIMINATOR_TAU, _BEST, lambda: JointState(name=[I.ELIMINATOR_JOINT])),
        (I.FEED_VELOCITY, _BEST, TwistStamped),
    ),
    "joint_state": (
        (I.JOINT_STATES, _RELIABLE, lambda: JointState(name=list(L.JOINT_NAMES))),
        (I.FOUNDATION_FORCE, _BEST, WrenchStamped),
    ),
    "particles": (
        (I.FEED_PARTICLES, _BEST, lambda: PoseArray(poses=[Pose() for _ in range(L.N_PARTICLES)])),
    ),
}


def _write_displacement(messages, row: list[float], _loads) -> None:
    _, x, z, tau, tau_velocity, tau_force, feed_velocity = row
    displacement, eliminator, velocity = messages
    displacement.vector.x, displacement.vector.z = x, z
    eliminator.position, eliminator.velocity, eliminator.effort = (
        [tau],
        [tau_velocity],
        [tau_force],
    )
    velocity.twist.linear.x = feed_velocity


def _write_joint_state(messages, row: list[float], loads) -> None:
    effort, force = loads
    joints, foundation = messages
    joints.position, joints.velocity = row[1 : 1 + L.N_Q], row[1 + L.N_Q :]
    joints.effort = effort.tolist()
    foundation.wrench.force.x, foundation.wrench.force.z = float(force[0]), float(force[1])


def _write_particles(messages, row: list[float], _loads) -> None:
    (particles,) = messages
    n = L.N_PARTICLES
    for pose, x, z in zip(particles.poses, row[1 : 1 + n], row[1 + n :]):
        pose.position.x, pose.position.z = x, z


_WRITE = {
    "displacement": _write_displacement,
    "joint_state": _write_joint_state,
    "particles": _write_particles,
}


class SpecTopics:
    """The publishers of :data:`TOPICS`, each with the message it reuses (publish serialises at
    once), and the sample rows written into them."""

    def __init__(self, node: Node, depth: Callable[[str], int]):
        """``depth(stream)``: the writer history of the stream's topics."""
        self._messages: dict[str, tuple] = {}
        self._publishers: dict[str, tuple] = {}
        for stream, topics in TOPICS.items():
            messages = tuple(make() for _, _, make in topics)
            for msg in messages:
                msg.header.frame_id = I.FRAME_ID
            self._messages[stream] = messages
            self._publishers[stream] = tuple(
                node.create_publisher(type(msg), topic, I.volatile_qos(depth(stream), reliability))
                for (topic, reliability, _), msg in zip(topics, messages)
            )

    def read(self) -> dict[str, list]:
        """Each stream's (publisher, message) pairs that somebody subscribes to now."""
        return {
            stream: [
                (p, m)
                for p, m in zip(publishers, self._messages[stream])
                if p.get_subscription_count()
            ]
            for stream, publishers in self._publishers.items()
        }

    def publish(self, stream: str, row: list[float], read: list, loads=None) -> None:
        """Write one sample ``row`` (stamp first) into the stream's messages and publish those
        ``read``; ``loads``: (motor torques, foundation force) of a joint_state row."""
        messages = self._messages[stream]
        for msg in messages:
            I.stamp(msg.header.stamp, row[0])
        _WRITE[stream](messages, row, loads)
        for publisher, msg in read:
            publisher.publish(msg)
