"""rosbag2 bags with MCAP storage, written with rosbags (ROS-free: no rclpy needed).

``conveyor-twin record`` writes the live graph's serialized messages through it; a program
without ROS (the scenario runner) can write the same topics from its own data::

    with BagWriter("out_bag") as bag:
        Vector3Stamped = bag.types["geometry_msgs/msg/Vector3Stamped"]
        bag.write("/trough/displacement", "geometry_msgs/msg/Vector3Stamped", stamp_ns, message)

A bag is a directory with ``metadata.yaml`` and one ``.mcap`` file carrying the ros2msg schema
of every type and CDR messages, so ``ros2 bag info``/``play``, Foxglove and PlotJuggler read it.
Message types come from the ROS 2 Jazzy type store that rosbags ships.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from conveyor_twin.errors import ConfigError

#: rosbag2 metadata version of ROS 2 Jazzy
BAG_VERSION = 9


@dataclass(frozen=True)
class TopicQos:
    """What the recorded publishers offered, for ``ros2 bag play`` to offer again."""

    reliable: bool = True
    transient_local: bool = False
    depth: int = 10


class BagWriter:
    """One new bag; refuses an existing path. A context manager (closing writes the metadata)."""

    def __init__(self, path: str | Path):
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import Stores, get_typestore

        self.path = Path(path)
        if self.path.exists():
            raise ConfigError(
                f"{self.path} exists already; not overwriting it (choose another --out)"
            )
        self._typestore = get_typestore(Stores.ROS2_JAZZY)
        self._writer = Writer(self.path, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._connections: dict[str, Any] = {}
        self.counts: dict[str, int] = {}

    @property
    def types(self) -> dict[str, type]:
        """Message classes by name (``geometry_msgs/msg/Vector3Stamped``), for :meth:`write`."""
        return self._typestore.types

    def add_topic(self, topic: str, msgtype: str, qos: TopicQos | None = None) -> None:
        """Declare a topic before its first message (else :meth:`write` declares it, defaults)."""
        from rosbags.interfaces import (
            Qos,
            QosDurability,
            QosHistory,
            QosLiveliness,
            QosReliability,
            QosTime,
        )

        if topic in self._connections:
            raise ConfigError(f"topic {topic} is already in the bag")
        if msgtype not in self._typestore.types:
            raise ConfigError(f"topic {topic}: message type '{msgtype}' is not a ROS 2 Jazzy type")
        qos = qos or TopicQos()
        never = QosTime(sec=0, nsec=0)
        offered = Qos(
            history=QosHistory.KEEP_LAST,
            depth=qos.depth,
            reliability=QosReliability.RELIABLE if qos.reliable else QosReliability.BEST_EFFORT,
            durability=(
                QosDurability.TRANSIENT_LOCAL if qos.transient_local else QosDurability.VOLATILE
            ),
            deadline=never,
            lifespan=never,
            liveliness=QosLiveliness.AUTOMATIC,
            liveliness_lease_duration=never,
            avoid_ros_namespace_conventions=False,
        )
        self._connections[topic] = self._writer.add_connection(
            topic, msgtype, typestore=self._typestore, offered_qos_profiles=[offered]
        )
        self.counts[topic] = 0

    def write(self, topic: str, msgtype: str, stamp_ns: int, message_or_cdr: Any) -> None:
        """Write one message at log time ``stamp_ns``: CDR bytes as they are, or a message object
        of :attr:`types`, serialized here."""
        connection = self._connections.get(topic)
        if connection is None:
            self.add_topic(topic, msgtype)
            connection = self._connections[topic]
        elif connection.msgtype != msgtype:
            raise ConfigError(f"topic {topic} is recorded as {connection.msgtype}, not {msgtype}")
        if isinstance(message_or_cdr, (bytes, bytearray, memoryview)):
            data = bytes(message_or_cdr)
        else:
            data = self._typestore.serialize_cdr(message_or_cdr, msgtype)
        self._writer.write(connection, int(stamp_ns), data)
        self.counts[topic] += 1

    def close(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None

    def __enter__(self) -> "BagWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
