"""The tests' side of a ROS graph: a private domain, one rclpy node with its executor, and waits
that fail naming what they waited for.

Every test module that joins the graph itself builds its probe on ``GraphNode``; every process a
test starts gets ``private_env()`` (or the environment of the ``graph`` fixture in conftest.py).
"""

import os
import random
from typing import Callable

import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from conveyor_twin.nodes.client import TwinClient
from conveyor_twin.nodes.executor import InlineExecutor

#: keeps a test's ROS traffic on this machine
ISOLATION = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}


def latched(depth: int = 1) -> QoSProfile:
    """A state's QoS (reliable, transient local): a late reader still gets the last ``depth``."""
    return QoSProfile(
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )


def stamp_s(stamp) -> float:
    """A message's builtin_interfaces/Time in seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


#: the domain ids the tests draw from: clear of 0, everybody's default; ids above 232 would need
#: UDP ports beyond 65535
DOMAIN_IDS = range(1, 201)


def random_domain_id() -> str:
    """A domain id of this test process's share of :data:`DOMAIN_IDS`. Under pytest-xdist each
    worker draws from a slice of its own: modules run side by side on the workers, and two that
    drew the same domain would see each other's nodes."""
    worker = os.environ.get("PYTEST_XDIST_WORKER", "gw0")
    n_workers = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    i = int(worker.removeprefix("gw"))
    share = DOMAIN_IDS[i * len(DOMAIN_IDS) // n_workers : (i + 1) * len(DOMAIN_IDS) // n_workers]
    return str(random.choice(share))


def private_env(**extra: str) -> dict[str, str]:
    """``os.environ`` on a domain of its own, kept to this machine, with ``extra`` on top."""
    return {**os.environ, "ROS_DOMAIN_ID": random_domain_id(), **ISOLATION, **extra}


class GraphNode:
    """The test's rclpy node and executor, and a TwinClient for the twin's services and parameters.

    Probes subclass it and add their subscriptions and publishers to ``self.node``.
    """

    def __init__(self, name: str, timeout_s: float = 40.0):
        self.node = rclpy.create_node(name)
        self.executor = InlineExecutor()
        self.executor.add_node(self.node)
        self.client = TwinClient(self.node, self.executor, timeout_s=timeout_s)

    def spin_until(
        self,
        condition: Callable[[], object],
        timeout_s: float | None = None,
        what: str = "condition",
    ) -> None:
        """Spin until ``condition()`` is true; fail the test after ``timeout_s`` naming
        ``what``."""
        limit = self.client.timeout_s if timeout_s is None else timeout_s
        assert self.client.spin_until(lambda: bool(condition()), limit), (
            f"timed out after {limit:g} s waiting for {what}"
        )

    def spin_for(self, seconds: float) -> None:
        self.client.spin_until(lambda: False, seconds)

    def call(self, client, request, repeatable: bool = True):
        """A service call on a client of this node; the response (TwinClient.call: a repeatable
        request whose answer is lost is sent again)."""
        return self.client.call(client, request, repeatable)

    def close(self) -> None:
        self.executor.remove_node(self.node)
        self.node.destroy_node()
