"""rz_cdr's codec against rclpy's own serializers, in both directions.

What is compared, for every function of :mod:`rz_cdr.codec`:

* decoding: our decoders read rclpy's ``serialize_message`` output to the message's exact
  values (floats bit for bit, so -0.0, inf and NaN count);
* encoding: rclpy's ``deserialize_message`` reads our bytes back to the message we meant;
* bytes: rclpy (Fast CDR) leaves alignment padding uninitialised and may append up to 8
  bytes of trailing padding, so its bytes are not comparable as a whole.  We let rclpy's own
  deserializer say which bytes carry data: a byte whose flip leaves the deserialized message
  unchanged carries none.  Our bytes must equal rclpy's at every data byte, be zero at every
  ignored one, and rclpy's may be longer only by ignored trailing bytes (at most 8).
* rosbags' serializer, which zeroes its padding, must give exactly our bytes.
* truncation: every strict prefix of a message is refused with :class:`CdrError`.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pytest
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from hypothesis import given, settings
from hypothesis import strategies as st
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import Stores, get_typestore
from sensor_msgs.msg import Imu, JointState

from rz_cdr.codec import (
    CdrError,
    JointStateDecoder,
    decode_imu_accel_z,
    decode_joint_state,
    decode_vector3_stamped,
    decode_wrench_z,
    encode_imu_accel_z,
    encode_joint_state,
    encode_vector3_stamped,
    encode_wrench_stamped,
    joint_state_encoder,
    joint_state_layout,
    stamped_double_offset,
    wrench_stamped_encoder,
)

pytestmark = pytest.mark.offline

STORE = get_typestore(Stores.ROS2_JAZZY)
INT32_MIN, INT32_MAX, UINT32_MAX = -(2**31), 2**31 - 1, 2**32 - 1
# Stamps: zero, negative, the int32/uint32 extremes, a 2023 wall clock.
STAMPS = [(0, 0), (-1, 1), (INT32_MIN, 0), (INT32_MAX, UINT32_MAX), (1_700_000_000, 999_999_999)]
# Frame ids and joint names: empty, every length mod 8, non-ASCII UTF-8 (2, 3 and 4 bytes a character), long.
TEXTS = ["", "a", "fl", "abc", "wxyz", "fl_su", "rear_l", "contact", "fl_susp", "räder/vorn-links",
         "колесо", "轮子_前左", "🛞 wheel", "n" * 10_000, "ü" * 5_000]


def cases(text: str, *columns: Sequence[Any]) -> list[tuple[Any, ...]]:
    """Rows of value combinations; one row for a long text (its byte-by-byte check costs ~0.3 s a row)."""
    rows = list(zip(*columns, strict=False))  # the shortest column sets the row count
    return rows if len(text) < 100 else rows[3:4]
# Doubles: signed zeros, extremes, subnormal, infinities and NaN.
DOUBLES = [0.0, -0.0, 0.0123, -13751.0, 5e-324, 1.7976931348623157e308, math.inf, -math.inf, math.nan]


def bits(values: Sequence[float]) -> list[bytes]:
    """Floats as their IEEE bytes, so -0.0 differs from 0.0 and NaN equals NaN."""
    return [struct.pack("<d", v) for v in values]


def canon(msg: Any) -> tuple[Any, ...]:
    """A message's values as a comparable tuple (floats by bits)."""
    head = (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id)
    if isinstance(msg, JointState):
        return (*head, list(msg.name), bits(msg.position), bits(msg.velocity), bits(msg.effort))
    if isinstance(msg, WrenchStamped):
        f, t = msg.wrench.force, msg.wrench.torque
        return (*head, bits([f.x, f.y, f.z, t.x, t.y, t.z]))
    if isinstance(msg, Imu):
        o, w, a = msg.orientation, msg.angular_velocity, msg.linear_acceleration
        return (*head, bits([o.x, o.y, o.z, o.w, *msg.orientation_covariance, w.x, w.y, w.z,
                             *msg.angular_velocity_covariance, a.x, a.y, a.z, *msg.linear_acceleration_covariance]))
    v = msg.vector
    return (*head, bits([v.x, v.y, v.z]))


def stamped(msg: Any, sec: int, nanosec: int, frame_id: str) -> Any:
    msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id = sec, nanosec, frame_id
    return msg


def joint_state(sec: int, nanosec: int, frame_id: str, names: Sequence[str], position: Sequence[float] = (),
                velocity: Sequence[float] = (), effort: Sequence[float] = ()) -> JointState:
    return stamped(JointState(name=list(names), position=list(position), velocity=list(velocity),
                              effort=list(effort)), sec, nanosec, frame_id)


def wrench(sec: int, nanosec: int, frame_id: str, values: Sequence[float]) -> WrenchStamped:
    msg = stamped(WrenchStamped(), sec, nanosec, frame_id)
    f, t = msg.wrench.force, msg.wrench.torque
    f.x, f.y, f.z, t.x, t.y, t.z = values
    return msg


def vector(sec: int, nanosec: int, frame_id: str, values: Sequence[float]) -> Vector3Stamped:
    msg = stamped(Vector3Stamped(), sec, nanosec, frame_id)
    msg.vector.x, msg.vector.y, msg.vector.z = values
    return msg


def ignored_bytes(data: bytes, cls: type, ours: bytes) -> set[int]:
    """Positions of the bytes rclpy's deserializer does not read as data (padding).

    Tried: every zero byte, every byte past ``ours`` and every byte where ``ours`` differs. A nonzero byte that
    ``ours`` matches needs no verdict: it passes the data comparison either way, so leaving it out (it costs one
    deserialization per byte of a 10 kB string) loses nothing but the check that our padding is zero there."""
    reference = canon(deserialize_message(data, cls))
    ignored = set()
    for i in (i for i, b in enumerate(data) if b == 0 or i >= len(ours) or ours[i] != b):
        flipped = bytearray(data)
        flipped[i] ^= 0xFF
        try:
            back = deserialize_message(bytes(flipped), cls)
        except Exception:
            continue
        if canon(back) == reference:
            ignored.add(i)
    return ignored


def assert_same_bytes(ours: bytes, msg: Any, type_name: str) -> None:
    """``ours`` equals rclpy's bytes of ``msg`` at every data byte, zero elsewhere; and rosbags' bytes exactly."""
    theirs = serialize_message(msg)
    ignored = ignored_bytes(theirs, type(msg), ours)
    assert 0 <= len(theirs) - len(ours) <= 8, (len(theirs), len(ours))
    assert set(range(len(ours), len(theirs))) <= ignored  # rclpy's extra tail is padding
    data = [i for i in range(len(ours)) if i not in ignored]
    assert bytes(ours[i] for i in data) == bytes(theirs[i] for i in data)
    assert all(ours[i] == 0 for i in ignored if i < len(ours))
    assert len(ours) - len(data) < 8 * 4 + 2  # only a few padding bytes: the comparison covers the message
    assert canon(deserialize_message(ours, type(msg))) == canon(msg)
    assert bytes(STORE.serialize_cdr(rosbags_message(msg, type_name), type_name)) == ours


def rosbags_message(msg: Any, type_name: str) -> Any:
    types = STORE.types
    header = types["std_msgs/msg/Header"](
        stamp=types["builtin_interfaces/msg/Time"](sec=msg.header.stamp.sec, nanosec=msg.header.stamp.nanosec),
        frame_id=msg.header.frame_id)
    if isinstance(msg, JointState):
        return types[type_name](header=header, name=list(msg.name), position=np.array(msg.position, dtype=float),
                                velocity=np.array(msg.velocity, dtype=float), effort=np.array(msg.effort, dtype=float))
    v3 = types["geometry_msgs/msg/Vector3"]
    if isinstance(msg, WrenchStamped):
        f, t = msg.wrench.force, msg.wrench.torque
        return types[type_name](header=header, wrench=types["geometry_msgs/msg/Wrench"](
            force=v3(x=f.x, y=f.y, z=f.z), torque=v3(x=t.x, y=t.y, z=t.z)))
    if isinstance(msg, Imu):
        o, w, a = msg.orientation, msg.angular_velocity, msg.linear_acceleration
        return types[type_name](
            header=header, orientation=types["geometry_msgs/msg/Quaternion"](x=o.x, y=o.y, z=o.z, w=o.w),
            orientation_covariance=np.array(msg.orientation_covariance, dtype=float),
            angular_velocity=v3(x=w.x, y=w.y, z=w.z),
            angular_velocity_covariance=np.array(msg.angular_velocity_covariance, dtype=float),
            linear_acceleration=v3(x=a.x, y=a.y, z=a.z),
            linear_acceleration_covariance=np.array(msg.linear_acceleration_covariance, dtype=float))
    return types[type_name](header=header, vector=v3(x=msg.vector.x, y=msg.vector.y, z=msg.vector.z))


def assert_prefixes_refused(data: bytes, *decoders: Callable[[bytes], object]) -> None:
    """Every strict prefix of ``data`` (ours: no trailing padding) raises CdrError with a reason."""
    for k in range(len(data)):
        for decode in decoders:
            with pytest.raises(CdrError, match=r"truncated|runs past|shorter|ends before|at least|cannot fit"):
                decode(data[:k])


# --- JointState -----------------------------------------------------------------------------------------


@pytest.mark.parametrize("frame_id", TEXTS)
@pytest.mark.parametrize("name", ["", "fl_suspension", "колесо", "n" * 10_000])
def test_encode_joint_state_is_rclpys_message(frame_id: str, name: str) -> None:
    efforts = [None, 4567.0, -0.0, None, math.nan]
    for (sec, nanosec), position, effort in cases(frame_id + name, STAMPS, DOUBLES, efforts):
        ours = encode_joint_state(sec, nanosec, frame_id.encode(), name.encode(), position, effort)
        msg = joint_state(sec, nanosec, frame_id, [name], [position], [], [] if effort is None else [effort])
        assert_same_bytes(ours, msg, "sensor_msgs/msg/JointState")


def test_encode_joint_state_at_every_alignment() -> None:
    for frame_len in range(9):
        for name_len in range(9):
            for effort in ([], [2.5]):
                ours = encode_joint_state(3, 4, b"f" * frame_len, b"j" * name_len, -1.25, *effort)
                msg = joint_state(3, 4, "f" * frame_len, ["j" * name_len], [-1.25], [], effort)
                assert_same_bytes(ours, msg, "sensor_msgs/msg/JointState")


JOINT_STATES = [
    joint_state(0, 0, "", []),  # everything empty
    joint_state(-5, 7, "fl", ["a", "bb", "ccc"], [1.0, -2.0, 3.5], [0.1, 0.2, 0.3], [10.0, 20.0, 30.0]),
    joint_state(1, 2, "räder", ["vorn_links", "vorn_rechts"]),  # names, no values
    joint_state(1, 2, "", [], [1.5, -0.0]),  # values, no names
    joint_state(INT32_MIN, UINT32_MAX, "x", ["v"], [], [math.inf], []),  # velocity only
    joint_state(INT32_MAX, 0, "🛞", ["e"], [], [], [-math.inf, math.nan]),  # effort only
    joint_state(9, 9, "n" * 10_000, ["колесо_" + str(i) for i in range(100)], DOUBLES * 11, [], DOUBLES),
    joint_state(9, 9, "", ["ü" * 5_000, "", "轮子"], [5e-324], [1.7976931348623157e308], [0.0, 1.0]),
]


@pytest.mark.parametrize("msg", JOINT_STATES, ids=range(len(JOINT_STATES)))
def test_decode_joint_state_reads_rclpys_bytes(msg: JointState) -> None:
    data = serialize_message(msg)
    sec, nanosec, names, position, velocity, effort = decode_joint_state(data)
    assert (sec, nanosec, names) == (msg.header.stamp.sec, msg.header.stamp.nanosec, list(msg.name))
    assert (bits(position), bits(velocity), bits(effort)) == (bits(msg.position), bits(msg.velocity),
                                                                bits(msg.effort))


@settings(max_examples=150, deadline=None)
@given(
    stamp=st.tuples(st.integers(INT32_MIN, INT32_MAX), st.integers(0, UINT32_MAX)),
    frame_id=st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=40),
    names=st.lists(st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=20),
                   max_size=6),
    arrays=st.tuples(*[st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=6)] * 3),
)
def test_decode_joint_state_property(stamp: tuple[int, int], frame_id: str, names: list[str],
                                     arrays: tuple[list[float], list[float], list[float]]) -> None:
    msg = joint_state(*stamp, frame_id, names, *arrays)
    sec, nanosec, got_names, *values = decode_joint_state(serialize_message(msg))
    assert (sec, nanosec, got_names) == (*stamp, names)
    assert [bits(v) for v in values] == [bits(a) for a in arrays]


@settings(max_examples=100, deadline=None)
@given(
    stamp=st.tuples(st.integers(INT32_MIN, INT32_MAX), st.integers(0, UINT32_MAX)),
    frame_id=st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=30),
    name=st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=30),
    position=st.floats(allow_nan=True, allow_infinity=True),
    effort=st.none() | st.floats(allow_nan=True, allow_infinity=True),
)
def test_encode_joint_state_property(stamp: tuple[int, int], frame_id: str, name: str, position: float,
                                     effort: float | None) -> None:
    ours = encode_joint_state(*stamp, frame_id.encode(), name.encode(), position, effort)
    msg = joint_state(*stamp, frame_id, [name], [position], [], [] if effort is None else [effort])
    assert_same_bytes(ours, msg, "sensor_msgs/msg/JointState")


@settings(max_examples=150, deadline=None)
@given(
    stamp=st.tuples(st.integers(INT32_MIN, INT32_MAX), st.integers(0, UINT32_MAX)),
    frame_id=st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=30),
    name=st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=30),
    values=st.lists(st.tuples(st.floats(allow_nan=True, allow_infinity=True),
                              st.none() | st.floats(allow_nan=True, allow_infinity=True)), min_size=1, max_size=4),
)
def test_the_precompiled_encoders_write_the_same_bytes(stamp: tuple[int, int], frame_id: str, name: str,
                                                       values: list[tuple[float, float | None]]) -> None:
    """A stream's encoders (the simulator's and the observer's hot path) against the checked encoders above."""
    travel = joint_state_encoder(frame_id.encode(), name.encode())
    wrench = wrench_stamped_encoder(frame_id.encode())
    for position, effort in values:
        assert travel(*stamp, position, effort) == encode_joint_state(*stamp, frame_id.encode(), name.encode(),
                                                                      position, effort)
        assert wrench(*stamp, position) == encode_wrench_stamped(*stamp, frame_id.encode(), position)


@pytest.mark.parametrize("frame_id", ["", "fl", "räder/vorn-links", "n" * 10_000])
@pytest.mark.parametrize("names", [["fl_suspension"], ["a", "bb"], []])
@pytest.mark.parametrize(("velocity", "effort"), [([], []), ([], [7.5]), ([0.5], [7.5]), ([0.5], [])])
def test_joint_state_layout_points_at_rclpys_position_and_effort(frame_id: str, names: list[str],
                                                                 velocity: list[float], effort: list[float]) -> None:
    data = serialize_message(joint_state(1, 2, frame_id, names, [-0.03125], velocity, effort))
    layout = joint_state_layout(data)
    assert layout.length == len(data) and layout.names == tuple(names)
    assert layout.counts == (1, len(velocity), len(effort))
    assert [struct.unpack_from("<I", data, at)[0] for at in layout.count_offsets] == list(layout.counts)
    assert struct.unpack_from("<d", data, layout.position) == (-0.03125,)
    if effort:
        assert struct.unpack_from("<d", data, layout.effort) == (7.5,)


def test_a_stream_decoder_gives_what_decode_joint_state_gives_message_by_message() -> None:
    """Same layouts repeated with new stamps and values, layout changes, truncations, a flipped header."""
    stream: list[bytes] = []
    for msg in JOINT_STATES:
        data = serialize_message(msg)
        stream += [data, data]
        msg.header.stamp.sec, msg.header.stamp.nanosec = 77, 88
        msg.position = [v + 1.0 for v in msg.position]
        msg.effort = [-v for v in msg.effort]
        same_layout = serialize_message(msg)
        stream += [same_layout, same_layout[:-9], b"\x00\x00" + same_layout[2:], same_layout]
    stream += [encode_joint_state(k, 5, b"fl", b"fl_suspension", 1e-3 * k, None if k % 3 else 2.0 * k)
               for k in range(40)]
    decoder = JointStateDecoder()
    for data in stream:
        try:
            expected: Any = decode_joint_state(data)
        except CdrError as err:
            expected = type(err)
        try:
            got: Any = decoder(data)
        except CdrError as err:
            got = type(err)
        assert got == expected if isinstance(expected, type) else (
            got[:3] == expected[:3] and [bits(v) for v in got[3:]] == [bits(v) for v in expected[3:]])
    assert decoder.fast_reads > len(JOINT_STATES)  # the fixed-offset path did serve the repeated layouts


@pytest.mark.parametrize("position", [[], [1.0, 2.0], [1.0, 2.0, -3.5]])
def test_joint_state_layout_of_any_number_of_joints(position: list[float]) -> None:
    names = [f"j{i}" for i in range(len(position))]
    effort = [-p for p in position]
    data = serialize_message(joint_state(1, 2, "base", names, position, [], effort))
    layout = joint_state_layout(data)
    assert layout.names == tuple(names) and layout.counts == (len(position), 0, len(position))
    assert [struct.unpack_from("<d", data, layout.position + 8 * i)[0] for i in range(len(position))] == position
    assert [struct.unpack_from("<d", data, layout.effort + 8 * i)[0] for i in range(len(position))] == effort


# --- WrenchStamped and Vector3Stamped -------------------------------------------------------------------


@pytest.mark.parametrize("frame_id", TEXTS)
def test_wrench_stamped_both_ways(frame_id: str) -> None:
    for (sec, nanosec), force_z in cases(frame_id, STAMPS * 2, DOUBLES):
        ours = encode_wrench_stamped(sec, nanosec, frame_id.encode(), force_z)
        assert_same_bytes(ours, wrench(sec, nanosec, frame_id, [0.0, 0.0, force_z, 0.0, 0.0, 0.0]),
                          "geometry_msgs/msg/WrenchStamped")
        six = [1.5, -2.5, force_z, 1e-300, -0.0, 13751.0]
        data = serialize_message(wrench(sec, nanosec, frame_id, six))
        assert bits(decode_wrench_z(data)[2:]) == bits([force_z]) and decode_wrench_z(data)[:2] == (sec, nanosec)
        assert bits([struct.unpack_from("<d", data, stamped_double_offset(data, i))[0] for i in range(6)]) == bits(six)


@pytest.mark.parametrize("frame_id", TEXTS)
def test_vector3_stamped_both_ways(frame_id: str) -> None:
    for (sec, nanosec), x in cases(frame_id, STAMPS * 2, DOUBLES):
        xyz = [x, -0.0, 0.271]
        ours = encode_vector3_stamped(sec, nanosec, frame_id.encode(), *xyz)
        msg = vector(sec, nanosec, frame_id, xyz)
        assert_same_bytes(ours, msg, "geometry_msgs/msg/Vector3Stamped")
        data = serialize_message(msg)
        got = decode_vector3_stamped(data)
        assert got[:2] == (sec, nanosec) and bits(got[2:]) == bits(xyz)
        assert bits([struct.unpack_from("<d", data, stamped_double_offset(data, i))[0] for i in range(3)]) == bits(xyz)


# --- Imu -----------------------------------------------------------------------------------------------------


def imu(sec: int, nanosec: int, frame_id: str, accel_z: float, variance: float) -> Imu:
    msg = Imu()
    msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id = sec, nanosec, frame_id
    msg.orientation.w = 1.0
    msg.orientation_covariance[0] = -1.0  # unknown, as sensor_msgs/Imu documents
    msg.angular_velocity_covariance[0] = -1.0
    msg.linear_acceleration.z = accel_z
    for i in (0, 4, 8):
        msg.linear_acceleration_covariance[i] = variance
    return msg


@pytest.mark.parametrize("frame_id", TEXTS)
def test_imu_both_ways(frame_id: str) -> None:
    for (sec, nanosec), accel_z in cases(frame_id, STAMPS * 2, DOUBLES):
        ours = encode_imu_accel_z(sec, nanosec, frame_id.encode(), accel_z, 4.8e-4)
        msg = imu(sec, nanosec, frame_id, accel_z, 4.8e-4)
        assert_same_bytes(ours, msg, "sensor_msgs/msg/Imu")
        got = decode_imu_accel_z(serialize_message(msg))
        assert got[:2] == (sec, nanosec) and bits(got[2:]) == bits([accel_z, 4.8e-4])


def test_imu_with_unknown_acceleration_is_refused() -> None:
    msg = imu(1, 2, "fl_unsprung", 9.81, 0.0)
    msg.linear_acceleration_covariance[0] = -1.0
    with pytest.raises(CdrError, match="marked unknown"):
        decode_imu_accel_z(serialize_message(msg))
    assert_prefixes_refused(encode_imu_accel_z(1, 2, b"fl_unsprung", 9.81, 1e-4), decode_imu_accel_z)


# --- damaged bytes ----------------------------------------------------------------------------------------


def test_every_truncation_is_a_cdr_error() -> None:
    for frame_id in (b"", b"fl", b"contact", "räder".encode()):
        for effort in (None, 3.0):
            data = encode_joint_state(1, 2, frame_id, b"fl_suspension", 0.5, effort)
            assert_prefixes_refused(data, decode_joint_state, joint_state_layout)
        data = encode_wrench_stamped(1, 2, frame_id, 3.0)
        assert_prefixes_refused(data, decode_wrench_z, lambda d: stamped_double_offset(d, 5))
        data = encode_vector3_stamped(1, 2, frame_id, 1.0, 2.0, 3.0)
        assert_prefixes_refused(data, decode_vector3_stamped, lambda d: stamped_double_offset(d, 2))


def test_rclpys_bytes_decode_once_the_data_is_there() -> None:
    """rclpy's trailing padding is not needed; the prefixes that cut data are refused."""
    msg = joint_state(1, 2, "fl", ["fl_suspension"], [0.5], [], [3.0])
    data = serialize_message(msg)
    end = len(encode_joint_state(1, 2, b"fl", b"fl_suspension", 0.5, 3.0))
    for k in range(len(data) + 1):
        if k < end:
            with pytest.raises(CdrError):
                decode_joint_state(data[:k])
        else:
            assert decode_joint_state(data[:k]) == (1, 2, ["fl_suspension"], [0.5], [], [3.0])


@pytest.mark.parametrize(
    ("data", "reason"),
    [
        (b"", "at least"),
        (b"\x00\x00\x00\x00" + bytes(64), "little-endian"),  # big-endian CDR
        (encode_joint_state(1, 2, b"", b"\xff\xfe", 0.5), "not UTF-8"),
        (encode_joint_state(1, 2, b"", b"a", 0.5)[:20] + struct.pack("<I", 2**31) + bytes(40), "cannot fit"),
        (encode_joint_state(1, 2, b"", b"a", 0.5)[:24] + struct.pack("<I", 0) + bytes(40), "malformed"),
        (encode_joint_state(1, 2, b"", b"a", 0.5)[:12] + struct.pack("<I", 10**6) + bytes(40), "runs past"),
    ],
    ids=["empty", "big-endian", "non-utf8-name", "huge-name-count", "zero-length-name", "huge-frame-id"],
)
def test_malformed_joint_state_is_a_cdr_error(data: bytes, reason: str) -> None:
    with pytest.raises(CdrError, match=reason):
        decode_joint_state(data)
