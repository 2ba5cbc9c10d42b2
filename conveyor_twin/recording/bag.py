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

import shutil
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
        from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
        from rosbags.typesys import Stores, get_typestore

        self.path = Path(path)
        if self.path.exists():
            raise self._exists()
        # the writer makes the missing parents too: discard() removes what this bag made
        self._made = [p for p in (self.path, *self.path.parents) if not p.exists()]
        self._typestore = get_typestore(Stores.ROS2_JAZZY)
        self._connections: dict[str, Any] = {}
        self.counts: dict[str, int] = {}
        self._writer = Writer(self.path, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
        try:
            self._writer.open()
        except WriterError:  # made by someone else since the check: theirs, left alone
            self._writer = None
            raise self._exists() from None
        except OSError as exc:
            self._writer = None
            self._remove_made()
            raise ConfigError(
                f"cannot create {self.path}: {exc.strerror or exc} (choose another --out)"
            ) from None

    def _exists(self) -> ConfigError:
        return ConfigError(
            f"{self.path} exists already; not overwriting it (choose another --out)"
        )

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

    def discard(self) -> None:
        """Close and remove the bag, and the parent directories it made that are still empty:
        a bag that holds nothing leaves nothing behind, so the same path can be given again."""
        self.close()
        self._remove_made()

    def _remove_made(self) -> None:
        # the bag's own directory is this writer's (an existing path is refused): all of it goes
        shutil.rmtree(self.path, ignore_errors=True)
        for directory in self._made[1:]:  # the parents, deepest first
            try:
                directory.rmdir()
            except OSError:  # something else was put there meanwhile
                pass

    def __enter__(self) -> "BagWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
