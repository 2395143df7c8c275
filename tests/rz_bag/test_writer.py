"""BagWriter round trips: rosbags AnyReader, the mcap reader, and metadata.yaml."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
from mcap.reader import make_reader
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from sensor_msgs.msg import JointState

from rz_bag.errors import BagWriteError
from rz_bag.metadata import QosProfile, TopicInfo, load_metadata
from rz_bag.writer import BagWriter

pytestmark = pytest.mark.offline

T0 = 1_718_000_000_000_000_000
STORE = get_typestore(Stores.ROS2_JAZZY)
TOPICS = {
    "/corner/joint_states": "sensor_msgs/msg/JointState",
    "/corner/rz": "geometry_msgs/msg/WrenchStamped",
    "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
}
COUNTS = {"/corner/joint_states": 300, "/corner/rz": 200, "/diagnostics": 7}


def installed_hash(type_name: str) -> str:
    package, _, name = type_name.split("/")
    data = json.loads((Path(sys.prefix) / "share" / package / "msg" / f"{name}.json").read_text())
    return str(data["type_hashes"][0]["hash_string"])


def wire(data: bytes, type_name: str) -> bytes:
    """Cut rclpy's serialize_message output to the message's CDR length (what the wire carries).

    Fast DDS's serialize_message can append 8 bytes to a JointState; raw subscription bytes,
    which the recorder writes, end at the message (see test_recorder.py).
    """
    msgdef = STORE.get_msgdef(type_name)
    _, end = msgdef.deserialize_cdr_le(memoryview(data)[4:], 0, msgdef.cls, STORE)
    return data[: 4 + end]


def make(topic: str, i: int) -> Any:
    if topic == "/corner/joint_states":
        msg = JointState(name=["z_s", "z_u"], position=[0.01 * i, -0.02 * i], velocity=[float(i), 1.0], effort=[])
        msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id = i, 1000 * i, "corner_fl"
        return msg
    if topic == "/corner/rz":
        msg = WrenchStamped()
        msg.header.frame_id = "contact_fl"
        msg.wrench.force.z, msg.wrench.torque.x = 13751.0 + i, -0.5 * i
        return msg
    status = DiagnosticStatus(level=bytes([i % 4]), name=f"monitor: margins {i}", message="ok", hardware_id="fl",
                              values=[KeyValue(key="rz", value=str(i)), KeyValue(key="unit", value="N")])
    return DiagnosticArray(status=[status])


def expected(topic: str, i: int) -> dict[str, Any]:
    if topic == "/corner/joint_states":
        return {"sec": i, "nanosec": 1000 * i, "frame": "corner_fl", "name": ["z_s", "z_u"],
                "position": [0.01 * i, -0.02 * i], "velocity": [float(i), 1.0], "effort": []}
    if topic == "/corner/rz":
        return {"frame": "contact_fl", "fz": 13751.0 + i, "tx": -0.5 * i}
    return {"level": i % 4, "name": f"monitor: margins {i}", "hw": "fl", "values": [("rz", str(i)), ("unit", "N")]}


def observed(topic: str, msg: Any) -> dict[str, Any]:
    if topic == "/corner/joint_states":
        return {"sec": msg.header.stamp.sec, "nanosec": msg.header.stamp.nanosec, "frame": msg.header.frame_id,
                "name": list(msg.name), "position": list(msg.position), "velocity": list(msg.velocity),
                "effort": list(msg.effort)}
    if topic == "/corner/rz":
        return {"frame": msg.header.frame_id, "fz": msg.wrench.force.z, "tx": msg.wrench.torque.x}
    status = msg.status[0]
    return {"level": int(status.level), "name": status.name, "hw": status.hardware_id,
            "values": [(v.key, v.value) for v in status.values]}


def schedule() -> list[tuple[str, int, int]]:
    """(topic, index, log time): the topics interleaved, strictly increasing times."""
    events = [(t, i, T0 + i * 1_000_000 * (k + 1) + k) for k, t in enumerate(TOPICS) for i in range(COUNTS[t])]
    return sorted(events, key=lambda e: e[2])


@pytest.fixture(scope="module")
def bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    directory = tmp_path_factory.mktemp("w") / "roundtrip"
    offered = QosProfile(history="unknown", depth=0, reliability="reliable")
    with BagWriter(directory, chunk_size=8192) as writer:
        channels = {t: writer.add_topic(TopicInfo(t, ty, offered_qos_profiles=[offered])) for t, ty in TOPICS.items()}
        for topic, i, stamp in schedule():
            writer.write(channels[topic], stamp, wire(serialize_message(make(topic, i)), TOPICS[topic]))
    return directory


def test_rosbags_anyreader_reads_every_message_back(bag: Path) -> None:
    seen: dict[str, list[dict[str, Any]]] = {t: [] for t in TOPICS}
    times = []
    with AnyReader([bag], default_typestore=STORE) as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == TOPICS
        for connection, stamp, raw in reader.messages():
            seen[connection.topic].append(observed(connection.topic, reader.deserialize(raw, connection.msgtype)))
            times.append(stamp)
    assert times == [e[2] for e in schedule()]
    for topic in TOPICS:
        want = [expected(topic, i) for i in range(COUNTS[topic])]
        assert len(seen[topic]) == COUNTS[topic]
        for got, ref in zip(seen[topic], want, strict=True):
            assert got.keys() == ref.keys()
            for key in ref:
                np.testing.assert_array_equal(np.asarray(got[key], dtype=object), np.asarray(ref[key], dtype=object))


def test_mcap_records_follow_the_ros2_profile(bag: Path) -> None:
    total = sum(COUNTS.values())
    with (bag / "roundtrip_0.mcap").open("rb") as stream:
        reader = make_reader(stream)
        header = reader.get_header()
        assert header.profile == "ros2"
        assert header.library.startswith("rz_bag 0.1.0; mcap ")
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert {s.name: s.encoding for s in summary.schemas.values()} == dict.fromkeys(TOPICS.values(), "ros2msg")
        assert len(summary.chunk_indexes) > 1
        assert summary.statistics.message_count == total
        for channel in summary.channels.values():
            assert channel.message_encoding == "cdr"
            type_name = summary.schemas[channel.schema_id].name
            assert type_name == TOPICS[channel.topic]
            assert channel.metadata["topic_type_hash"] == installed_hash(type_name)
            qos = yaml.safe_load(channel.metadata["offered_qos_profiles"])
            assert isinstance(qos, list) and qos[0]["reliability"] == "reliable"
            assert qos[0]["deadline"] == {"sec": 9223372036, "nsec": 854775807}
        records = [m for m in reader.iter_metadata() if m.name == "rosbag2"]
        assert len(records) == 2  # at open (zero counts) and at close, as rosbag2 writes them
        first, last = (yaml.safe_load(r.metadata["serialized_metadata"]) for r in records)
        assert first["message_count"] == 0 and last["message_count"] == total
        assert "rosbag2_bagfile_information" not in last
        assert {t["topic_metadata"]["name"]: t["message_count"] for t in last["topics_with_message_count"]} == COUNTS
        sequences: dict[str, list[int]] = {t: [] for t in TOPICS}
        for _, channel, message in reader.iter_messages(log_time_order=False):
            sequences[channel.topic].append(message.sequence)
        assert all(sequences[t] == list(range(COUNTS[t])) for t in TOPICS)


def test_metadata_yaml_is_v9_with_the_written_counts(bag: Path) -> None:
    raw = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert raw["version"] == 9 and raw["ros_distro"] == "jazzy" and raw["storage_identifier"] == "mcap"
    assert raw["compression_format"] == "" and raw["compression_mode"] == ""
    info = load_metadata(bag)
    assert {t.name: t.message_count for t in info.topics} == COUNTS
    assert {t.name: t.type_description_hash for t in info.topics} == {t: installed_hash(ty) for t, ty in TOPICS.items()}
    times = [e[2] for e in schedule()]
    assert info.message_count == sum(COUNTS.values())
    assert info.starting_time_ns == times[0] and info.duration_ns == times[-1] - times[0]
    assert info.relative_file_paths == ["roundtrip_0.mcap"]
    assert info.files[0].message_count == info.message_count
    assert not list(bag.glob("*.tmp"))


def test_existing_non_empty_directory_is_refused(tmp_path: Path) -> None:
    (tmp_path / "old").mkdir()
    (tmp_path / "old" / "keep.txt").write_text("x")
    with pytest.raises(BagWriteError, match="is not empty"):
        BagWriter(tmp_path / "old")
    (tmp_path / "file").write_text("x")
    with pytest.raises(BagWriteError, match="not a directory"):
        BagWriter(tmp_path / "file")
    with pytest.raises(BagWriteError, match="cannot create"):
        BagWriter(tmp_path / "file" / "bag")
    assert (tmp_path / "old" / "keep.txt").read_text() == "x"


def test_empty_existing_directory_is_used(tmp_path: Path) -> None:
    with BagWriter(tmp_path) as writer:
        pass
    assert writer.file_path == tmp_path / f"{tmp_path.name}_0.mcap"
    assert load_metadata(tmp_path).message_count == 0


@pytest.mark.parametrize(("option", "value"), [("chunk_size", 0), ("compression", "lz5")])
def test_bad_options_are_refused(tmp_path: Path, option: str, value: object) -> None:
    with pytest.raises(BagWriteError, match=option):
        BagWriter(tmp_path / "b", **{option: value})  # type: ignore[arg-type]
    assert not (tmp_path / "b").exists()


def test_misuse_raises_clear_errors(tmp_path: Path) -> None:
    writer = BagWriter(tmp_path / "b", compression="none")
    channel = writer.add_topic(TopicInfo("/t", "std_msgs/msg/String"))
    with pytest.raises(BagWriteError, match="already registered"):
        writer.add_topic(TopicInfo("/t", "std_msgs/msg/String"))
    with pytest.raises(BagWriteError, match="unknown message type nosuch_msgs/msg/X"):
        writer.add_topic(TopicInfo("/u", "nosuch_msgs/msg/X"))
    with pytest.raises(BagWriteError, match="channel 99 is not registered"):
        writer.write(99, T0, b"\x00\x01\x00\x00")
    writer.write(channel, T0, serialize_message(make("/diagnostics", 0)))
    assert writer.close().message_count == 1
    assert writer.close().message_count == 1  # idempotent
    with pytest.raises(BagWriteError, match="is closed"):
        writer.write(channel, T0, b"")
