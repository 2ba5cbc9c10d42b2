"""TwinNode: the rclpy Node of the twin's nodes, without the default QoS-event handlers.

rclpy 7.1 gives every publisher and subscription default handlers for incompatible QoS and
incompatible types, and an executor visits every handler in Python at every wake-up, whatever
woke it (measured with rclpy's SingleThreadedExecutor: some 20 us per handler per wake-up; 14
publishers and subscriptions made an idle wake-up about twice as dear, 0.9-1.1 ms instead of
0.4-0.55 ms; nodes/executor.InlineExecutor still adds and checks each one). Those handlers
only log a warning when a peer's QoS does not match. So the twin's nodes create their
publishers and subscriptions without them unless a caller passes its own ``event_callbacks``;
``ros2 topic info --verbose`` shows a QoS mismatch instead (docs/efficiency.md, "Live twin CPU").

sim_node stays a plain Node: its executor is nearly idle (its worker thread publishes), and as a
TwinNode a newly started participant did not see its name on the graph within 8 s (not
understood; ``up``'s check for a twin already running, test_several_twins, caught it).
"""

from __future__ import annotations

from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node


class TwinNode(Node):
    def create_publisher(self, *args, event_callbacks=None, **kwargs):
        if event_callbacks is None:
            event_callbacks = PublisherEventCallbacks(use_default_callbacks=False)
        return super().create_publisher(*args, event_callbacks=event_callbacks, **kwargs)

    def create_subscription(self, *args, event_callbacks=None, **kwargs):
        if event_callbacks is None:
            event_callbacks = SubscriptionEventCallbacks(use_default_callbacks=False)
        return super().create_subscription(*args, event_callbacks=event_callbacks, **kwargs)
