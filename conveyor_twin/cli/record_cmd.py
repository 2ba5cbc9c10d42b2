"""conveyor-twin record: the live twin's topics to a rosbag2 bag with MCAP storage.

As ``ros2 bag record``, minus ROS: each topic is subscribed raw (the CDR bytes as published are
written, nothing is decoded), with the reliability and durability its publishers offer (a
best-effort stream is taken best effort, a latched state reliable and transient local), and each
message is logged at its wall-clock receive time; the samples' own stamps are simulation time.
Topics appearing later (a node started after the recording) are picked up once a second.
The writer is conveyor_twin.recording.bag (ROS-free).
"""

from __future__ import annotations

import importlib
import signal
import time

from conveyor_twin.cli.common import add_namespace_argument, positive_float
from conveyor_twin.errors import ConfigError

_GRAPH_POLL_S = 1.0
#: history of each raw subscription: the sim publishes a chunk of samples at once
_DEPTH = 1000


def add_parser(sub) -> None:
    p = sub.add_parser(
        "record",
        help="record the running twin's topics to a rosbag2 bag (MCAP)",
        description=__doc__.splitlines()[0].split(": ", 1)[1],
    )
    p.add_argument(
        "--out", required=True, metavar="PATH", help="bag directory to create (must not exist)"
    )
    p.add_argument(
        "--topics",
        nargs="+",
        metavar="TOPIC",
        help="topics to record, relative to --namespace or absolute (default: every topic of "
        "the twin, its clock and /diagnostics)",
    )
    p.add_argument(
        "--duration",
        type=positive_float,
        metavar="S",
        help="stop after S wall seconds (default: at Ctrl-C)",
    )
    p.add_argument(
        "--timeout",
        type=positive_float,
        default=10.0,
        metavar="S",
        help="how long to wait for the first topic to appear, s (default 10)",
    )
    add_namespace_argument(p)
    p.set_defaults(run=run)


def _message_class(type_name: str):
    """``geometry_msgs/msg/Vector3Stamped`` -> the rclpy message class."""
    package, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)


class _Recorder:
    """Raw subscriptions of the wanted topics, each written to the bag as it arrives."""

    def __init__(self, client, bag, wanted: list[str]):
        self.client, self.bag, self.wanted = client, bag, wanted
        self._subscriptions: dict[str, object] = {}

    def subscribe_new(self) -> None:
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

        from conveyor_twin.recording.bag import TopicQos

        node = self.client.node
        types = dict(node.get_topic_names_and_types())
        for topic in self.wanted:
            if topic in self._subscriptions or not types.get(topic):
                continue
            publishers = node.get_publishers_info_by_topic(topic)
            if not publishers:
                continue
            offered = [p.qos_profile for p in publishers]
            qos = TopicQos(
                reliable=all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered),
                transient_local=all(
                    q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered
                ),
                depth=max(q.depth for q in offered) or 10,
            )  # discovery may not tell the depth (0)
            type_name = types[topic][0]
            self.bag.add_topic(topic, type_name, qos)
            profile = QoSProfile(
                depth=_DEPTH,
                reliability=(
                    ReliabilityPolicy.RELIABLE if qos.reliable else ReliabilityPolicy.BEST_EFFORT
                ),
                durability=(
                    DurabilityPolicy.TRANSIENT_LOCAL
                    if qos.transient_local
                    else DurabilityPolicy.VOLATILE
                ),
            )
            clock = node.get_clock()

            def write(data, topic=topic, type_name=type_name):
                self.bag.write(topic, type_name, clock.now().nanoseconds, data)

            self._subscriptions[topic] = node.create_subscription(
                _message_class(type_name), topic, write, profile, raw=True
            )

    @property
    def topics(self) -> list[str]:
        return list(self._subscriptions)


def check_topic_names(topics: list[str], namespace: str) -> None:
    """Refuse (ConfigError) a ``--topics`` name that rclpy would not resolve, naming the rule it
    breaks: checked before the bag exists, so a refused record leaves nothing behind."""
    from conveyor_twin.nodes.names import topic_name_error

    for topic in topics:
        error = topic_name_error(topic, namespace)
        if error is not None:
            raise ConfigError(f"--topics: {topic!r} is not a valid topic name: {error}")


def wanted_topics(client, topics: list[str] | None) -> list[str]:
    from conveyor_twin.nodes import interface as I

    if topics:
        return [client.node.resolve_topic_name(t) for t in topics]
    names = [client.node.resolve_topic_name(t) for t in I.RECORDED_TOPICS]
    return [I.clock_topic(client.namespace), *names, I.DIAGNOSTICS]


def run(args) -> int:
    from conveyor_twin.nodes.client import session
    from conveyor_twin.recording.bag import BagWriter

    if args.topics:
        check_topic_names(args.topics, args.namespace)
    bag = BagWriter(args.out)  # an existing PATH is refused before anything else happens
    stop: list[int] = []
    # A flag, not KeyboardInterrupt: a signal must not land in the middle of a write to the bag.
    previous = {
        s: signal.signal(s, lambda signum, frame: stop.append(signum))
        for s in (signal.SIGINT, signal.SIGTERM)
    }
    try:
        with session(args.namespace, args.timeout, name="conveyor_twin_record") as client:
            recorder = _Recorder(client, bag, wanted_topics(client, args.topics))
            deadline = time.monotonic() + args.timeout
            while not stop and not recorder.topics and time.monotonic() < deadline:
                client.spin_until(lambda: bool(stop), 0.2)
                recorder.subscribe_new()
            if not recorder.topics:
                if stop:
                    raise KeyboardInterrupt  # before anything was recorded
                raise ConfigError(
                    f"none of the topics appeared within {args.timeout:g} s: "
                    f"{', '.join(recorder.wanted)} (is the twin running?)"
                )
            print(
                f"conveyor-twin record: recording {', '.join(recorder.topics)} to {args.out}"
                + (f" for {args.duration:g} s" if args.duration else "; Ctrl-C stops"),
                flush=True,
            )
            end = None if args.duration is None else time.monotonic() + args.duration
            while not stop and (end is None or time.monotonic() < end):
                left = _GRAPH_POLL_S if end is None else min(_GRAPH_POLL_S, end - time.monotonic())
                client.spin_until(lambda: bool(stop), max(0.0, left))
                recorder.subscribe_new()
    except BaseException:
        # a record that failed before its first message leaves nothing, so PATH can be given
        # again; one that recorded some keeps them (closed, readable)
        if not any(bag.counts.values()):
            bag.discard()
        raise
    finally:
        bag.close()
        for s, handler in previous.items():
            signal.signal(s, handler)
    total = sum(bag.counts.values())
    print(
        f"conveyor-twin record: {total} messages on {len(bag.counts)} topics written to "
        f"{args.out} "
        f"(rosbag2, MCAP storage)"
    )
    return 0
