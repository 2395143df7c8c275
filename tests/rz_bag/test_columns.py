"""Bulk column decoding equals rosbags' generic deserializer; damaged chunks are skipped; joints chosen by name."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.typesys import Stores, get_typestore

from rz_bag.columns import JointStates, read_columns, read_joint_states
from rz_bag.errors import BagReadError
from rz_bag.metadata import TopicInfo
from rz_bag.reader import decode, open_bag
from rz_bag.writer import BagWriter
from rz_cdr.codec import encode_imu_accel_z, encode_joint_state, encode_vector3_stamped, encode_wrench_stamped
from rz_cdr.vehicle import joint_states_encoder

pytestmark = pytest.mark.offline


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


TRAVEL = "/fl/suspension/travel"


def write_travel(bag: Path, count: int, *, varying: bool = False, chunk_size: int = 16384) -> None:
    """``count`` one-joint travel samples at 1 kHz, uncompressed chunks (frame ids of two lengths if ``varying``)."""
    with BagWriter(bag, chunk_size=chunk_size, compression="none") as writer:
        topic = writer.add_topic(TopicInfo(TRAVEL, "sensor_msgs/msg/JointState"))
        for k in range(count):
            sec, nanosec = divmod(1_700_000_000_000_000_000 + k * 1_000_000, 1_000_000_000)
            frame = b"base" if varying and k % 2 else b""
            writer.write(topic, 1_700_000_000_000_000_000 + k * 1_000_000,
                         encode_joint_state(sec, nanosec, frame, b"fl_suspension", 1e-3 * k, float(k)))


@pytest.mark.parametrize("varying", [False, True], ids=["bulk", "one_by_one"])
def test_a_chunk_failing_its_crc_is_reported_and_skipped(tmp_path: Path, varying: bool) -> None:
    bag = tmp_path / "b"
    write_travel(bag, 3000, varying=varying)
    mcap = next(bag.glob("*.mcap"))
    with mcap.open("rb") as stream:  # the mcap library, not ours, says where the chunk and its messages are
        reader = make_reader(stream)
        index = sorted(reader.get_summary().chunk_indexes, key=lambda i: i.chunk_start_offset)[3]
        in_chunk = [m for _, _, m in reader.iter_messages() if
                    index.message_start_time <= m.log_time <= index.message_end_time]
    clean = read_columns(open_bag(bag), [TRAVEL])[TRAVEL]
    data = bytearray(mcap.read_bytes())
    victim = in_chunk[len(in_chunk) // 2].data
    at = data.find(victim, index.chunk_start_offset)
    assert index.chunk_start_offset < at < index.chunk_start_offset + index.chunk_length
    data[at + len(victim) - 2] ^= 0x40  # the effort's exponent: a plausible, wrong number
    mcap.write_bytes(bytes(data))

    damaged: list = []
    cols = read_columns(open_bag(bag), [TRAVEL], damaged=damaged)[TRAVEL]
    assert [(d.file, d.offset, d.length) for d in damaged] == [(mcap, index.chunk_start_offset, index.chunk_length)]
    assert "CRCValidationError" in damaged[0].reason
    lost = {m.log_time for m in in_chunk}
    keep = ~np.isin(clean.stamps_ns, list(lost))  # header stamps equal log times here
    assert cols.count == clean.count - len(lost) and 50 < len(lost) < 500
    assert np.array_equal(cols.stamps_ns, clean.stamps_ns[keep])
    assert np.array_equal(cols.fields["effort"], clean.fields["effort"][keep])
    with pytest.raises(BagReadError, match=f"damaged chunk at byte {index.chunk_start_offset}"):
        read_columns(open_bag(bag), [TRAVEL])


def joint_states(names: list[str], count: int, *, varying: bool) -> list[bytes]:
    """Multi-joint JointStates serialized by rosbags (the oracle), joint j of sample k at position k + j / 10."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types = store.types
    out = []
    for k in range(count):
        header = types["std_msgs/msg/Header"](stamp=types["builtin_interfaces/msg/Time"](sec=k, nanosec=0),
                                              frame_id="base" * (k % 2 if varying else 1))
        msg = types["sensor_msgs/msg/JointState"](
            header=header, name=names, position=np.array([k + j / 10 for j in range(len(names))]),
            velocity=np.array([], dtype=np.float64), effort=np.array([-k - j / 10 for j in range(len(names))]))
        out.append(bytes(store.serialize_cdr(msg, "sensor_msgs/msg/JointState")))
    return out


@pytest.mark.parametrize("varying", [False, True], ids=["bulk", "one_by_one"])
def test_the_named_joint_of_a_multi_joint_state_is_read(tmp_path: Path, varying: bool) -> None:
    bag = tmp_path / "j"
    names = ["steer", "fl_shock", "drive"]
    with BagWriter(bag) as writer:
        topic = writer.add_topic(TopicInfo("/vehicle/joints", "sensor_msgs/msg/JointState"))
        for k, data in enumerate(joint_states(names, 500, varying=varying)):
            writer.write(topic, k, data)
    contents = open_bag(bag)
    cols = read_columns(contents, ["/vehicle/joints"], joints={"/vehicle/joints": "fl_shock"})["/vehicle/joints"]
    k = np.arange(500)
    assert np.array_equal(cols.fields["position"], k + 0.1) and np.array_equal(cols.fields["effort"], -k - 0.1)
    assert np.array_equal(cols.stamps_ns, k * 1_000_000_000)
    with pytest.raises(BagReadError, match=r"carries 3 joints \('steer', 'fl_shock', 'drive'\); name the one"):
        read_columns(contents, ["/vehicle/joints"])
    with pytest.raises(BagReadError, match="has no joint 'fl_suspension'"):
        read_columns(contents, ["/vehicle/joints"], joints={"/vehicle/joints": "fl_suspension"})


def _as_generic(block: JointStates) -> list[tuple[int, int, list[str], list[float], list[float]]]:
    return [(int(block.sec[i]), int(block.nanosec[i]), list(block.names), block.position[i].tolist(),
             block.effort[i].tolist()) for i in range(block.sec.size)]


def _written(bag: Path, datas: list[bytes]) -> None:
    with BagWriter(bag) as writer:
        topic = writer.add_topic(TopicInfo("/fl/suspension/travel", "sensor_msgs/msg/JointState"))
        for k, data in enumerate(datas):
            writer.write(topic, k, data)


def _rosbags(bag: Path) -> list[tuple[int, int, list[str], list[float], list[float]] | None]:
    out = []
    for msg in open_bag(bag).messages(["/fl/suspension/travel"]):
        try:
            g = decode(msg.type, msg.data)
        except BagReadError:
            out.append(None)
            continue
        out.append((g.header.stamp.sec, g.header.stamp.nanosec, list(g.name), g.position.tolist(), g.effort.tolist()))
    return out


def test_joint_states_of_the_graph_come_back_as_one_block_equal_to_the_generic_decoder(tmp_path: Path) -> None:
    bag = tmp_path / "uniform"
    rng = np.random.default_rng(1)
    for effort in (True, False):  # active and passive corners (no F_sd)
        _written(bag, [encode_joint_state(1000 + k // 1000, (k % 1000) * 1_000_000, b"", b"fl_suspension",
                                          float(rng.normal()), float(rng.normal()) if effort else None)
                       for k in range(2500)])
        blocks = read_joint_states(open_bag(bag), "/fl/suspension/travel")
        assert len(blocks) == 1 and blocks[0].effort.shape == (2500, 1 if effort else 0)
        assert _as_generic(blocks[0]) == _rosbags(bag)
        shutil.rmtree(bag)


@pytest.mark.parametrize(("velocities", "efforts"), [(0, 5), (0, 0), (5, 5), (5, 2), (0, 7)])
def test_a_vehicles_joint_states_are_decoded_in_bulk_equal_to_the_generic_decoder(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, velocities: int, efforts: int) -> None:
    """Four corners and a steering joint in a fixed order, with velocities as ros2_control's broadcaster sends
    them and effort arrays of any length: one block from the bulk path (the one-by-one decoder is not called)."""
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState

    import rz_bag.columns

    def one_by_one(_datas: object) -> None:
        raise AssertionError("decoded one by one")

    monkeypatch.setattr(rz_bag.columns, "grouped_joint_states", one_by_one)
    bag = tmp_path / "vehicle"
    names = ["fl_suspension", "steering", "fr_suspension", "rl_suspension", "rr_suspension"]
    rng = np.random.default_rng(2)
    datas = []
    for k in range(2500):
        msg = JointState(name=names, position=rng.normal(size=5).tolist(),
                         velocity=rng.normal(size=velocities).tolist(), effort=rng.normal(size=efforts).tolist())
        msg.header.stamp.sec, msg.header.stamp.nanosec = 1000 + k // 1000, (k % 1000) * 1_000_000
        msg.header.frame_id = "base_link"
        datas.append(serialize_message(msg))
    _written(bag, datas)
    blocks = read_joint_states(open_bag(bag), "/fl/suspension/travel")
    assert len(blocks) == 1 and blocks[0].position.shape == (2500, 5)
    assert blocks[0].effort.shape == (2500, efforts) and list(blocks[0].names) == names
    assert _as_generic(blocks[0]) == _rosbags(bag)


def test_a_message_size_changing_at_a_chunk_boundary_reads_one_by_one(tmp_path: Path) -> None:
    """Two joints, then three (the driver added one), in small chunks: whichever message the chunk ends at, every
    message comes back in order, equal to the generic decoder, instead of a failed bulk gather."""
    two = joint_states_encoder("base", ["fl_suspension", "fr_suspension"], True)
    three = joint_states_encoder("base", ["fl_suspension", "fr_suspension", "steering"], True)
    for switch in range(100, 160, 4):
        bag = tmp_path / f"switch_{switch}"
        with BagWriter(bag, chunk_size=4096) as writer:
            topic = writer.add_topic(TopicInfo("/fl/suspension/travel", "sensor_msgs/msg/JointState"))
            for k in range(400):
                encode, n = (two, 2) if k < switch else (three, 3)
                writer.write(topic, k, encode(1, k, [0.001 * k] * n, [1.0] * n))
        parts = read_joint_states(open_bag(bag), "/fl/suspension/travel")
        flat = [row for p in parts if isinstance(p, JointStates) for row in _as_generic(p)]
        assert flat == _rosbags(bag), switch


def test_joint_states_of_mixed_layout_keep_every_message_in_order(tmp_path: Path) -> None:
    """Names, lengths and stamps as sent, so an observer can judge each one; what does not decode is kept in place."""
    bag = tmp_path / "mixed"
    datas = [encode_joint_state(5, k, b"", b"fl_suspension", 0.1 * k, 1.0) for k in range(3)]
    datas += [encode_joint_state(6, 0, b"", b"fl_suspension", 0.5, None), b"\x00\x01\x00\x00garbage",
              encode_joint_state(6, 1_000_000_000, b"", b"fr_suspension", float("nan"), 2.0)]
    datas += [encode_joint_state(7, k, b"", b"fl_suspension", 0.2 * k, 3.0) for k in range(2)]
    _written(bag, datas)
    parts = read_joint_states(open_bag(bag), "/fl/suspension/travel")
    assert [type(p).__name__ for p in parts] == ["JointStates", "JointStates", "Undecodable", "JointStates",
                                                 "JointStates"]
    assert "not a little-endian CDR message" in parts[2].reason
    flat = [row for p in parts for row in (_as_generic(p) if isinstance(p, JointStates) else [None])]
    generic = _rosbags(bag)
    assert len(flat) == len(generic) == len(datas)
    for mine, theirs in zip(flat, generic, strict=False):  # NaN == NaN as the same bits
        assert (mine is None) == (theirs is None) and repr(mine) == repr(theirs)


@pytest.mark.parametrize("varying", [False, True])
def test_imu_accelerations_equal_rosbags_and_unknown_ones_are_nan(tmp_path: Path, varying: bool) -> None:
    """linear_acceleration.z of sensor_msgs/Imu, in bulk and one by one (frames of varying length)."""
    bag = tmp_path / "b"
    rng = np.random.default_rng(1)
    with BagWriter(bag) as writer:
        imu = writer.add_topic(TopicInfo("/fl/unsprung/imu", "sensor_msgs/msg/Imu"))
        for k in range(500):
            sec, nanosec = divmod(1_700_000_000_000_000_000 + k * 1_000_000, 1_000_000_000)
            frame = b"fl_unsprung" + (b"x" * (k % 3) if varying else b"")
            data = bytearray(encode_imu_accel_z(sec, nanosec, frame, float(rng.normal(9.81, 0.1)), 4.8e-4))
            if k == 7:  # linear_acceleration_covariance[0] = -1: the acceleration is marked unknown
                at = data.rindex(np.float64(4.8e-4).tobytes()) - 8 * 8
                data[at:at + 8] = np.float64(-1.0).tobytes()
            writer.write(imu, k, bytes(data))
    contents = open_bag(bag)
    col = read_columns(contents, ["/fl/unsprung/imu"])["/fl/unsprung/imu"]
    store = get_typestore(Stores.ROS2_JAZZY)
    generic = [store.deserialize_cdr(m.data, m.type) for m in contents.messages()]
    assert col.count == 500
    assert list(col.stamps_ns) == [g.header.stamp.sec * 10**9 + g.header.stamp.nanosec for g in generic]
    assert generic[7].linear_acceleration_covariance[0] == -1.0 and np.isnan(col.fields["accel_z"][7])
    keep = np.arange(500) != 7
    assert np.array_equal(col.fields["accel_z"][keep], [g.linear_acceleration.z for g in np.array(generic)[keep]])
