"""The ROS-free bag writer: rosbag2 metadata + MCAP (ros2msg schemas, CDR), read back with mcap."""

import subprocess
import sys

import pytest
import yaml

from conveyor_twin.errors import ConfigError
from conveyor_twin.recording.bag import BagWriter, TopicQos

VECTOR3_STAMPED = "geometry_msgs/msg/Vector3Stamped"


def _read(bag):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    (path,) = bag.glob("*.mcap")
    out = []
    with open(path, "rb") as f:
        for schema, channel, message, decoded in make_reader(
            f, decoder_factories=[DecoderFactory()]
        ).iter_decoded_messages():
            out.append((channel.topic, schema.name, schema.encoding, message.log_time, decoded))
    return out


def test_messages_written_from_plain_data_are_read_back_by_another_reader(tmp_path):
    bag = tmp_path / "run_bag"
    with BagWriter(bag) as writer:
        writer.add_topic(
            "/line2/trough/displacement", VECTOR3_STAMPED, TopicQos(reliable=False, depth=100)
        )
        Vector3Stamped = writer.types[VECTOR3_STAMPED]
        Header, Time, Vector3 = (
            writer.types[t]
            for t in (
                "std_msgs/msg/Header",
                "builtin_interfaces/msg/Time",
                "geometry_msgs/msg/Vector3",
            )
        )
        for i in range(50):
            t_ns = i * 1_000_000  # 1 kHz of simulation time
            msg = Vector3Stamped(
                header=Header(stamp=Time(sec=0, nanosec=t_ns), frame_id="conveyor_base"),
                vector=Vector3(x=1e-3 * i, y=0.0, z=-2e-3 * i),
            )
            writer.write("/line2/trough/displacement", VECTOR3_STAMPED, t_ns, msg)
    messages = _read(bag)
    assert len(messages) == 50
    for i, (topic, schema, encoding, log_time, m) in enumerate(messages):
        assert (topic, schema, encoding) == (
            "/line2/trough/displacement",
            VECTOR3_STAMPED,
            "ros2msg",
        )
        assert log_time == i * 1_000_000 and m.header.stamp.nanosec == i * 1_000_000
        assert m.vector.x == pytest.approx(1e-3 * i, abs=0) and m.vector.z == pytest.approx(
            -2e-3 * i, abs=0
        )
        assert m.header.frame_id == "conveyor_base"
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["storage_identifier"] == "mcap" and info["message_count"] == 50
    (topic,) = info["topics_with_message_count"]
    assert topic["topic_metadata"]["type"] == VECTOR3_STAMPED
    assert topic["topic_metadata"]["offered_qos_profiles"][0]["reliability"] == "best_effort"


def test_cdr_bytes_are_written_as_they_are(tmp_path):
    bag = tmp_path / "raw_bag"
    with BagWriter(bag) as writer:
        from rosbags.typesys import Stores, get_typestore

        store = get_typestore(Stores.ROS2_JAZZY)  # CDR as a publisher would send it
        cdr = store.serialize_cdr(
            store.types["std_msgs/msg/Float64"](data=50.93), "std_msgs/msg/Float64"
        )
        writer.write("/drive/output_frequency", "std_msgs/msg/Float64", 5, cdr)
        with pytest.raises(
            ConfigError, match="recorded as std_msgs/msg/Float64, not std_msgs/msg/String"
        ):
            writer.write("/drive/output_frequency", "std_msgs/msg/String", 6, b"")
    ((_, _, _, _, m),) = _read(bag)
    assert m.data == 50.93


def test_an_existing_path_is_never_overwritten(tmp_path):
    bag = tmp_path / "bag"
    bag.mkdir()
    with pytest.raises(ConfigError, match="exists already; not overwriting it"):
        BagWriter(bag)
    assert list(bag.iterdir()) == []


def test_an_unknown_message_type_is_refused_naming_it(tmp_path):
    with (
        BagWriter(tmp_path / "bag") as writer,
        pytest.raises(ConfigError, match="'foo_msgs/msg/Bar'"),
    ):
        writer.add_topic("/x", "foo_msgs/msg/Bar")


def test_the_writer_needs_no_ros():
    code = (
        "import sys, tempfile; from conveyor_twin.recording.bag import BagWriter; "
        "BagWriter(tempfile.mkdtemp() + '/b').close(); print('rclpy' in sys.modules)"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0 and run.stdout.strip() == "False", run.stderr
