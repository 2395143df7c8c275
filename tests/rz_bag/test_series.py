"""load_series against rosbags: the same stamps, log times and values for every per-corner topic of the sample bags.

Oracle: rosbags' AnyReader and its own deserializer, message by message (not our reader or rz_cdr's decoders,
which load_series uses for the per-corner types).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from rz_bag.series import load_series

pytestmark = pytest.mark.offline

SAMPLES = Path(__file__).parents[2] / "bags" / "samples"


def _row(msg: Any) -> list[float]:
    if hasattr(msg, "position"):
        return [*msg.position, *msg.velocity, *msg.effort]
    if hasattr(msg, "wrench"):
        return [msg.wrench.force.z]
    return [msg.vector.x, msg.vector.y, msg.vector.z]


@pytest.mark.parametrize("name", ["passive", "active"])
def test_every_per_corner_topic_reads_as_rosbags_reads_it(name: str) -> None:
    series, events = load_series(SAMPLES / name)
    seen = set()
    with AnyReader([SAMPLES / name]) as reader:
        for conn in reader.connections:
            if conn.topic == "/diagnostics":
                continue
            seen.add(conn.topic)
            stamps, logs, rows = [], [], []
            for _, log_time, raw in reader.messages([conn]):
                msg = reader.deserialize(raw, conn.msgtype)
                stamps.append(msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec)
                logs.append(log_time)
                rows.append(_row(msg))
            got = series[conn.topic]
            assert got.type == conn.msgtype
            assert got.stamps_ns.tolist() == stamps, conn.topic
            assert got.log_times_ns.tolist() == logs, conn.topic
            assert got.values.tolist() == rows, conn.topic  # to the bit
            assert np.isfinite(got.values).all()
    assert seen == set(series) and len(seen) >= 7  # travel, truth, state, R_z, friction, margins, limits
    assert events  # the diagnostics, read by rosbags as before


def test_topics_read_in_bulk_and_message_by_message_as_rosbags_reads_them(tmp_path: Path,
                                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    """Fixed-layout topics are read as byte matrices; a topic whose messages change length, or keep their length but
    change their names, and a topic of another type are read message by message: each as rosbags reads the files and
    rclpy deserializes them."""
    from geometry_msgs.msg import Vector3Stamped, WrenchStamped
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    from rz_bag.metadata import QosProfile, TopicInfo
    from rz_bag.writer import BagWriter

    types = {"/fl/suspension/travel": "sensor_msgs/msg/JointState", "/fl/normal_reaction": "geometry_msgs/msg/"
             "WrenchStamped", "/fl/v": "geometry_msgs/msg/Vector3Stamped", "/grows": "sensor_msgs/msg/JointState",
             "/renamed": "sensor_msgs/msg/JointState", "/note": "std_msgs/msg/String"}
    bag = tmp_path / "mixed"
    with BagWriter(bag, chunk_size=2048) as writer:
        offered = [QosProfile()]
        channels = {t: writer.add_topic(TopicInfo(t, ty, offered_qos_profiles=offered)) for t, ty in types.items()}
        for i in range(300):
            stamp = {"sec": 1 + i // 1000, "nanosec": (i % 1000) * 1_000_000}
            msgs = {"/fl/suspension/travel": JointState(name=["fl_suspension"], position=[i * 1e-4], velocity=[0.5],
                                                        effort=[-2.0 * i]),
                    "/fl/normal_reaction": WrenchStamped(),
                    "/fl/v": Vector3Stamped(),
                    "/grows": JointState(name=["a"] * (1 + i // 100), position=[float(i)] * (1 + i // 100)),
                    "/renamed": JointState(name=["ab" if i % 2 else "cd"], position=[float(i)]),
                    "/note": String(data=f"n{i}")}
            msgs["/fl/normal_reaction"].wrench.force.z = 1000.0 + i
            msgs["/fl/v"].vector.x, msgs["/fl/v"].vector.z = float(i), -float(i)
            for k, (topic, msg) in enumerate(msgs.items()):
                if topic != "/note":
                    msg.header.stamp.sec, msg.header.stamp.nanosec = stamp["sec"], stamp["nanosec"]
                    msg.header.frame_id = "fl_wheel"
                writer.write(channels[topic], 10_000 + 10 * i + k, serialize_message(msg))
    import rz_bag.series

    gathered: list[set[str]] = []  # the topics each load_series got as byte matrices

    def spy(*args: Any) -> Any:
        matrices = chunk_matrices(*args)
        gathered.append(set(matrices or ()))
        return matrices

    chunk_matrices = rz_bag.series.chunk_matrices
    monkeypatch.setattr(rz_bag.series, "chunk_matrices", spy)
    series, _ = load_series(bag)  # /grows changes length within a chunk: all message by message
    fixed = ["/fl/suspension/travel", "/fl/normal_reaction", "/fl/v", "/renamed"]
    subset, _ = load_series(bag, fixed)  # three in bulk; /renamed's names differ: message by message
    assert gathered == [set(), set(fixed)]
    with AnyReader([bag]) as reader:
        expected = {}
        for conn in reader.connections:
            if conn.topic == "/note":
                continue
            kind = {"sensor_msgs/msg/JointState": JointState, "geometry_msgs/msg/WrenchStamped": WrenchStamped,
                    "geometry_msgs/msg/Vector3Stamped": Vector3Stamped}[conn.msgtype]
            # rosbags reads the files; rclpy deserializes (rosbags refuses rclpy's trailing padding)
            rows = [(deserialize_message(raw, kind), log) for _, log, raw in reader.messages([conn])]
            expected[conn.topic] = ([m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec for m, _ in rows],
                                    [log for _, log in rows], [_row(m) for m, _ in rows])
    assert set(series) == set(expected) and set(subset) == set(fixed)  # a String has no header: no time series
    for result in (series, subset):
        for topic, got in result.items():
            stamps, logs, rows = expected[topic]
            width = max(len(r) for r in rows)
            padded = [r + [np.nan] * (width - len(r)) for r in rows]  # /grows: NaN-padded to its longest
            assert got.stamps_ns.tolist() == stamps and got.log_times_ns.tolist() == logs, topic
            np.testing.assert_array_equal(got.values, np.array(padded), err_msg=topic)


def test_vehicle_streams_split_in_bulk_as_message_by_message(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A vehicle-stream bag (rclpy-serialized, a /joint_states with a joint of another kind, corners invalid or without
    a sigma in some samples) splits into the same per-corner series in bulk as message by message."""
    from rclpy.serialization import serialize_message
    from rz_interfaces.msg import WheelFriction, WheelLoads, WheelMargins
    from sensor_msgs.msg import JointState

    from rz_bag.metadata import QosProfile, TopicInfo
    from rz_bag.writer import BagWriter

    corners = ["fl", "fr"]
    types = {"/joint_states": "sensor_msgs/msg/JointState", "/vehicle/ground_truth/state": "sensor_msgs/msg/JointState",
             "/vehicle/normal_reaction": "rz_interfaces/msg/WheelLoads",
             "/vehicle/ground_truth/normal_reaction": "rz_interfaces/msg/WheelLoads",
             "/vehicle/peak_friction": "rz_interfaces/msg/WheelFriction",
             "/vehicle/margins": "rz_interfaces/msg/WheelMargins"}
    bag = tmp_path / "vehicle"
    with BagWriter(bag, chunk_size=4096) as writer:
        offered = [QosProfile()]
        channels = {t: writer.add_topic(TopicInfo(t, ty, offered_qos_profiles=offered)) for t, ty in types.items()}
        for i in range(400):
            k = np.arange(2) + i
            msgs = {"/joint_states": JointState(name=["fl_suspension", "steer", "fr_suspension"],
                                                position=[1e-4 * i, 0.1, -1e-4 * i], effort=[3.0, 0.0, float(i)]),
                    "/vehicle/ground_truth/state": JointState(
                        name=[f"{c}_{p}" for c in corners for p in ("sprung", "unsprung", "ground")],
                        position=[float(i + j) for j in range(6)], velocity=[-float(i)] * 6, effort=[0.5 * i] * 6),
                    "/vehicle/normal_reaction": WheelLoads(corner=corners, normal_reaction=1e3 + k, sigma=0.1 * k,
                                                           state=[(i % 3 != 0) | 32 * (i % 5 != 1), 1 | 32]),
                    "/vehicle/ground_truth/normal_reaction": WheelLoads(corner=corners, normal_reaction=2e3 + k,
                                                                        sigma=[0.0, 0.0], state=[0, 0]),
                    "/vehicle/peak_friction": WheelFriction(corner=corners, minimum=0.1 * k, mean=0.2 * k,
                                                            maximum=0.3 * k),
                    "/vehicle/margins": WheelMargins(corner=corners, valid=[i >= 50, i % 2 == 0], bearing_margin=k,
                                                     traction_margin=-k, steering_margin=2 * k,
                                                     bearing_capacity=3 * k, traction_limit=4 * k,
                                                     steering_limit=5 * k)}
            for j, (topic, msg) in enumerate(msgs.items()):
                msg.header.stamp.sec, msg.header.stamp.nanosec = i // 1000, (i % 1000) * 1_000_000
                writer.write(channels[topic], 10_000 + 10 * i + j, serialize_message(msg))
    import rz_bag.series

    split: list[str] = []  # the vehicle topics split in bulk
    corner_columns = rz_bag.series.corner_columns

    def spy(topic: str, *args: Any) -> Any:
        found = corner_columns(topic, *args)
        split.extend([topic] if found is not None else [])
        return found

    monkeypatch.setattr(rz_bag.series, "corner_columns", spy)
    bulk, events = load_series(bag)
    assert sorted(split) == sorted(types)
    oracle, oracle_events = load_series(bag, by_message=True)
    assert list(bulk) == list(oracle) and events == oracle_events == []
    assert {"/fl/suspension/travel", "/fr/normal_reaction_sigma", "/fr/margins", "/fl/limits"} <= set(bulk)
    assert bulk["/fl/normal_reaction"].count == 266 and bulk["/fl/margins"].count == 350  # only where valid
    for topic, got in bulk.items():
        want = oracle[topic]
        assert got.type == want.type, topic
        np.testing.assert_array_equal(got.stamps_ns, want.stamps_ns, err_msg=topic)
        np.testing.assert_array_equal(got.log_times_ns, want.log_times_ns, err_msg=topic)
        np.testing.assert_array_equal(got.values, want.values, err_msg=topic)
