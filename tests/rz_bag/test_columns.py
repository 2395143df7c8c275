"""Bulk column decoding equals rosbags' generic deserializer."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rz_bag.columns import read_columns
from rz_bag.metadata import TopicInfo
from rz_bag.reader import decode, open_bag
from rz_bag.writer import BagWriter
from rz_cdr.codec import encode_joint_state, encode_vector3_stamped, encode_wrench_stamped


def test_bulk_decoding_equals_the_generic_decoder(tmp_path: Path) -> None:
    bag = tmp_path / "b"
    rng = np.random.default_rng(0)
    with BagWriter(bag) as writer:
        travel = writer.add_topic(TopicInfo("/fl/suspension/travel", "sensor_msgs/msg/JointState"))
        force = writer.add_topic(TopicInfo("/fl/normal_reaction", "geometry_msgs/msg/WrenchStamped"))
        mu = writer.add_topic(TopicInfo("/fl/peak_friction", "geometry_msgs/msg/Vector3Stamped"))
        for k in range(3000):
            sec, nanosec = divmod(1_700_000_000_000_000_000 + k * 1_000_000, 1_000_000_000)
            x = rng.normal(size=4).tolist()
            writer.write(travel, k, encode_joint_state(sec, nanosec, b"", b"fl_suspension", x[0], x[1]))
            writer.write(force, k, encode_wrench_stamped(sec, nanosec, b"fl_contact", x[2]))
            if k % 10 == 0:
                writer.write(mu, k, encode_vector3_stamped(sec, nanosec, b"fl_contact", *x[1:]))
    contents = open_bag(bag)
    cols = read_columns(contents, ["/fl/suspension/travel", "/fl/normal_reaction", "/fl/peak_friction"])
    for msg in list(contents.messages())[::97]:
        generic = decode(msg.type, msg.data)
        c = cols[msg.topic]
        stamp = generic.header.stamp.sec * 10**9 + generic.header.stamp.nanosec
        i = int(np.searchsorted(c.stamps_ns, stamp))
        assert c.stamps_ns[i] == stamp
        if msg.topic.endswith("travel"):
            assert (c.fields["position"][i], c.fields["effort"][i]) == (generic.position[0], generic.effort[0])
        elif msg.topic.endswith("reaction"):
            assert c.fields["force_z"][i] == generic.wrench.force.z
        else:
            assert (c.fields["x"][i], c.fields["y"][i], c.fields["z"][i]) == (
                generic.vector.x, generic.vector.y, generic.vector.z)
    assert cols["/fl/suspension/travel"].count == 3000 and cols["/fl/peak_friction"].count == 300


def test_messages_of_varying_layout_fall_back_to_one_by_one(tmp_path: Path) -> None:
    bag = tmp_path / "v"
    with BagWriter(bag) as writer:
        topic = writer.add_topic(TopicInfo("/x/suspension/travel", "sensor_msgs/msg/JointState"))
        for k, name in enumerate(["a", "bbbbbbbbbbbbb", "ccc"]):  # name lengths change the layout
            writer.write(topic, k, encode_joint_state(k, 0, b"", name.encode(), float(k), 2.0 * k))
    cols = read_columns(open_bag(bag), ["/x/suspension/travel"])["/x/suspension/travel"]
    assert cols.fields["position"].tolist() == [0.0, 1.0, 2.0]
    assert cols.fields["effort"].tolist() == [0.0, 2.0, 4.0]
    assert cols.stamps_ns.tolist() == [0, 1_000_000_000, 2_000_000_000]
