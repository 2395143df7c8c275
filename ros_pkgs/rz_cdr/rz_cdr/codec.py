"""Fast CDR encoding and decoding of the graph's fixed-layout messages.

The live nodes handle 1 kHz streams per corner; building rclpy message
objects costs more than the physics.  These functions read and write the
serialized bytes directly (little-endian plain CDR with its 4-byte
encapsulation header, OMG DDS-XTypes XCDR1: each primitive is aligned to its
size, counted from the first byte after the header), for:

* ``sensor_msgs/msg/JointState`` (encoded with one joint, decoded with any number; a
  :class:`JointStateDecoder` reads a stream whose messages keep one layout at fixed offsets);
* ``geometry_msgs/msg/WrenchStamped``;
* ``geometry_msgs/msg/Vector3Stamped``;
* ``sensor_msgs/msg/Imu`` with only ``linear_acceleration`` known (orientation and angular
  velocity marked unknown, covariance[0] = -1, as the message documents).

``tests/rz_cdr/test_codec.py`` proves them equal to rclpy's serializers, both ways.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from typing import NamedTuple

__all__ = [
    "CdrError",
    "JointStateDecoder",
    "JointStateLayout",
    "decode_imu_accel_z",
    "decode_joint_state",
    "decode_vector3_stamped",
    "decode_wrench_z",
    "encode_imu_accel_z",
    "encode_joint_state",
    "encode_vector3_stamped",
    "encode_wrench_stamped",
    "joint_state_encoder",
    "joint_state_layout",
    "stamped_double_offset",
    "wrench_stamped_encoder",
]

_HEADER = b"\x00\x01\x00\x00"  # CDR_LE, no options
_U32 = struct.Struct("<I")
_STAMP = struct.Struct("<iI")
_F64 = struct.Struct("<d")


class CdrError(ValueError):
    """Bytes that are not the expected message."""


def _pad(n: int, align: int) -> int:
    return (-n) % align


def _string(text: bytes, offset: int) -> bytes:
    """A CDR string at payload ``offset`` (already 4-aligned): length with NUL, bytes, NUL."""
    return _U32.pack(len(text) + 1) + text + b"\x00"


def _header(sec: int, nanosec: int, frame_id: bytes) -> bytes:
    return _STAMP.pack(sec, nanosec) + _string(frame_id, 8)


def encode_joint_state(sec: int, nanosec: int, frame_id: bytes, name: bytes, position: float,
                       effort: float | None = None) -> bytes:
    """One-joint JointState: position set, velocity empty, effort set or empty."""
    out = bytearray(_header(sec, nanosec, frame_id))
    out += b"\x00" * _pad(len(out), 4)
    out += _U32.pack(1)
    out += _string(name, len(out))
    out += b"\x00" * _pad(len(out), 4)
    out += _U32.pack(1)
    out += b"\x00" * _pad(len(out), 8)
    out += _F64.pack(position)
    out += _U32.pack(0)  # velocity: empty (offset is 4-aligned after a double)
    if effort is None:
        out += _U32.pack(0)
    else:
        out += _U32.pack(1)
        out += b"\x00" * _pad(len(out), 8)
        out += _F64.pack(effort)
    return _HEADER + bytes(out)


def encode_wrench_stamped(sec: int, nanosec: int, frame_id: bytes, force_z: float) -> bytes:
    """WrenchStamped with only force.z set."""
    out = bytearray(_header(sec, nanosec, frame_id))
    out += b"\x00" * _pad(len(out), 8)
    out += struct.pack("<6d", 0.0, 0.0, force_z, 0.0, 0.0, 0.0)
    return _HEADER + bytes(out)


def _fixed_layout(template: bytes, doubles: list[int]) -> struct.Struct:
    """A Struct that writes ``template`` with the stamp (payload offset 0) and the float64s at ``doubles`` replaced.

    Every other byte (header, frame id, names, counts, padding) is a byte-string field before, between
    and after them (possibly empty), packed from the template's own bytes.
    """
    fields, at = ["<"], 0
    for offset, code in [(4, "iI"), *((o, "d") for o in doubles)]:
        fields += [f"{offset - at}s", code]
        at = offset + 8
    fields.append(f"{len(template) - at}s")
    return struct.Struct("".join(fields))


def wrench_stamped_encoder(frame_id: bytes) -> Callable[[int, int, float], bytes]:
    """:func:`encode_wrench_stamped` for one frame id: one precompiled pack per message, the same bytes."""
    template = encode_wrench_stamped(0, 0, frame_id, 0.0)
    force_z = stamped_double_offset(template, 2)
    layout = _fixed_layout(template, [force_z])
    head, tail = template[:4], template[force_z + 8:]
    middle = template[12:force_z]
    pack = layout.pack
    return lambda sec, nanosec, value: pack(head, sec, nanosec, middle, value, tail)


def joint_state_encoder(frame_id: bytes, name: bytes) -> Callable[[int, int, float, float | None], bytes]:
    """:func:`encode_joint_state` for one frame id and joint name: a precompiled pack per message, the same bytes."""
    packs = {}
    for with_effort in (False, True):
        template = encode_joint_state(0, 0, frame_id, name, 0.0, 0.0 if with_effort else None)
        layout = joint_state_layout(template)
        offsets = [layout.position, *([layout.effort] if with_effort else [])]
        pieces = [template[:4], template[12:offsets[0]]]
        if with_effort:
            pieces.append(template[offsets[0] + 8:offsets[1]])
        pieces.append(template[offsets[-1] + 8:])
        packs[with_effort] = (_fixed_layout(template, offsets).pack, pieces)
    (plain, (h0, m0, t0)), (forced, (h1, m1, g1, t1)) = packs[False], packs[True]

    def encode(sec: int, nanosec: int, position: float, effort: float | None = None) -> bytes:
        if effort is None:
            return plain(h0, sec, nanosec, m0, position, t0)
        return forced(h1, sec, nanosec, m1, position, g1, effort, t1)

    return encode


def encode_vector3_stamped(sec: int, nanosec: int, frame_id: bytes, x: float, y: float, z: float) -> bytes:
    """Vector3Stamped."""
    out = bytearray(_header(sec, nanosec, frame_id))
    out += b"\x00" * _pad(len(out), 8)
    out += struct.pack("<3d", x, y, z)
    return _HEADER + bytes(out)


_IMU_BODY = struct.Struct("<4d9d3d9d3d9d")  # orientation, its covariance, angular velocity, ..., acceleration, ...
_UNKNOWN = (-1.0,) + (0.0,) * 8  # sensor_msgs/Imu: covariance[0] = -1 marks the estimate as unknown


def encode_imu_accel_z(sec: int, nanosec: int, frame_id: bytes, accel_z: float, variance: float) -> bytes:
    """Imu with linear_acceleration = (0, 0, accel_z), its covariance diag(variance), the rest unknown.

    The orientation is the identity quaternion (a valid value) flagged unknown like the angular velocity.
    """
    out = bytearray(_header(sec, nanosec, frame_id))
    out += b"\x00" * _pad(len(out), 8)
    out += _IMU_BODY.pack(0.0, 0.0, 0.0, 1.0, *_UNKNOWN, 0.0, 0.0, 0.0, *_UNKNOWN, 0.0, 0.0, accel_z,
                          variance, 0.0, 0.0, 0.0, variance, 0.0, 0.0, 0.0, variance)
    return _HEADER + bytes(out)


def decode_imu_accel_z(data: bytes) -> tuple[int, int, float, float]:
    """(sec, nanosec, linear_acceleration.z, its variance) of a serialized Imu.

    Raises:
        CdrError: Not an Imu, or its linear acceleration is marked unknown (covariance[0] = -1).
    """
    _check(data, 12)
    payload = memoryview(data)[4:]
    sec, nanosec, end = _skip_header(payload)
    end += _pad(end, 8)
    if end + _IMU_BODY.size > len(payload):
        raise CdrError("Imu is shorter than its fields")
    fields = _IMU_BODY.unpack_from(payload, end)
    accel_cov = fields[28:37]
    if accel_cov[0] == -1.0:
        raise CdrError("Imu linear_acceleration is marked unknown (covariance[0] = -1)")
    return sec, nanosec, fields[27], accel_cov[8]


def _check(data: bytes, minimum: int) -> None:
    if len(data) < 4 + minimum or data[0:2] != b"\x00\x01":
        raise CdrError(f"not a little-endian CDR message of at least {minimum} bytes: {bytes(data[:8])!r}")


def _skip_header(payload: memoryview) -> tuple[int, int, int]:
    sec, nanosec = _STAMP.unpack_from(payload, 0)
    (length,) = _U32.unpack_from(payload, 8)
    end = 12 + length
    if end > len(payload):
        raise CdrError(f"frame_id length {length} runs past the message")
    return sec, nanosec, end


def decode_wrench_z(data: bytes) -> tuple[int, int, float]:
    """(sec, nanosec, force.z) of a serialized WrenchStamped."""
    _check(data, 12)
    payload = memoryview(data)[4:]
    sec, nanosec, end = _skip_header(payload)
    end += _pad(end, 8)
    if end + 48 > len(payload):
        raise CdrError("WrenchStamped is shorter than its wrench")
    return sec, nanosec, _F64.unpack_from(payload, end + 16)[0]


def decode_vector3_stamped(data: bytes) -> tuple[int, int, float, float, float]:
    """(sec, nanosec, x, y, z) of a serialized Vector3Stamped."""
    _check(data, 12)
    payload = memoryview(data)[4:]
    sec, nanosec, end = _skip_header(payload)
    end += _pad(end, 8)
    if end + 24 > len(payload):
        raise CdrError("Vector3Stamped is shorter than its vector")
    x, y, z = struct.unpack_from("<3d", payload, end)
    return sec, nanosec, x, y, z


def _doubles(payload: memoryview, offset: int) -> tuple[list[float], int]:
    offset += _pad(offset, 4)
    (count,) = _U32.unpack_from(payload, offset)
    offset += 4
    if count:
        offset += _pad(offset, 8)
    end = offset + 8 * count
    if end > len(payload):
        raise CdrError(f"float64 sequence of {count} runs past the message")
    return list(struct.unpack_from(f"<{count}d", payload, offset)), end


def decode_joint_state(data: bytes) -> tuple[int, int, list[str], list[float], list[float], list[float]]:
    """(sec, nanosec, names, positions, velocities, efforts) of a serialized JointState."""
    _check(data, 12)
    payload = memoryview(data)[4:]
    try:
        sec, nanosec, offset = _skip_header(payload)
        offset += _pad(offset, 4)
        (count,) = _U32.unpack_from(payload, offset)
        offset += 4
        if count > len(payload):
            raise CdrError(f"name sequence of {count} cannot fit in {len(payload)} bytes")
        names = []
        for _ in range(count):
            offset += _pad(offset, 4)
            (length,) = _U32.unpack_from(payload, offset)
            start = offset + 4
            offset = start + length
            if offset > len(payload):
                raise CdrError(f"name string of length {length} runs past the message")
            if length == 0:
                raise CdrError("name string of length 0 is malformed (no NUL terminator)")
            names.append(bytes(payload[start:offset - 1]).decode("utf-8"))
        position, offset = _doubles(payload, offset)
        velocity, offset = _doubles(payload, offset)
        effort, offset = _doubles(payload, offset)
    except struct.error as err:
        raise CdrError(f"JointState truncated: {err}") from None
    except UnicodeDecodeError as err:
        raise CdrError(f"JointState name is not UTF-8: {err}") from None
    return sec, nanosec, names, position, velocity, effort


class JointStateLayout(NamedTuple):
    """Where the arrays of a serialized JointState lie.

    Offsets count from the start of ``data`` (encapsulation header included). Every message
    of a topic with the same bytes from the frame id to the position count, and the same
    velocity and effort counts, shares them: the basis of bulk decoding.

    Attributes:
        length: Bytes in the message.
        names: The joint names.
        counts: Elements of position, velocity and effort.
        count_offsets: Byte offsets of those three uint32 counts.
        position: Byte offset of position[0] (meaningful if ``counts[0]``).
        effort: Byte offset of effort[0] (meaningful if ``counts[2]``).
        velocity: Byte offset of velocity[0] (meaningful if ``counts[1]``).
    """

    length: int
    names: tuple[str, ...]
    counts: tuple[int, int, int]
    count_offsets: tuple[int, int, int]
    position: int
    effort: int
    velocity: int


def joint_state_layout(data: bytes) -> JointStateLayout:
    """The :class:`JointStateLayout` of one serialized JointState.

    Raises:
        CdrError: The bytes are not a JointState.
    """
    names = tuple(decode_joint_state(data)[2])  # checks every length against the message
    payload = memoryview(data)[4:]
    _, _, offset = _skip_header(payload)
    offset += _pad(offset, 4)
    offset += 4
    for _ in names:
        offset += _pad(offset, 4)
        (length,) = _U32.unpack_from(payload, offset)
        offset += 4 + length
    counts, count_offsets, starts = [], [], []
    for _ in range(3):  # position, velocity, effort
        offset += _pad(offset, 4)
        (n,) = _U32.unpack_from(payload, offset)
        count_offsets.append(4 + offset)
        offset += 4
        if n:
            offset += _pad(offset, 8)
        counts.append(n)
        starts.append(4 + offset)
        offset += 8 * n
    return JointStateLayout(len(data), names, (counts[0], counts[1], counts[2]),
                            (count_offsets[0], count_offsets[1], count_offsets[2]), starts[0], starts[2],
                            starts[1])


def stamped_double_offset(data: bytes, index: int) -> int:
    """Byte offset of the ``index``-th float64 after the header of a WrenchStamped or Vector3Stamped.

    Raises:
        CdrError: If the message ends before that float64.
    """
    _check(data, 12)
    _, _, end = _skip_header(memoryview(data)[4:])
    offset = 4 + end + _pad(end, 8) + 8 * index
    if offset + 8 > len(data):
        raise CdrError(f"a message of {len(data)} bytes ends before float64 {index} after its header")
    return offset


class JointStateDecoder:
    """:func:`decode_joint_state` for a stream, reading a message of the last one's layout at fixed offsets.

    A sensor driver's messages usually differ only in the stamp and the values.  A message of
    the same length whose encapsulation header, bytes from the frame id to the position count, and
    velocity and effort counts equal the last fully decoded one's is read with three precompiled unpacks;
    any other is decoded in full (and its layout becomes the reference).  Same results as
    :func:`decode_joint_state` for every input, valid or not.
    """

    def __init__(self) -> None:
        self._length = -1
        self._shape = self._head = b""
        self._shape_end = 0
        self._names: tuple[str, ...] = ()
        self._counts: list[tuple[int, bytes]] = []
        self._arrays: list[tuple[struct.Struct, int]] = []
        self.fast_reads = 0  # messages read at the reference layout's offsets

    def __call__(self, data: bytes) -> tuple[int, int, list[str], list[float], list[float], list[float]]:
        if (len(data) == self._length and data[12:self._shape_end] == self._shape and data[:4] == self._head
                and all(data[o:o + 4] == c for o, c in self._counts)):
            sec, nanosec = _STAMP.unpack_from(data, 4)
            self.fast_reads += 1
            (pos, p_at), (vel, v_at), (eff, e_at) = self._arrays
            return (sec, nanosec, list(self._names), list(pos.unpack_from(data, p_at)),
                    list(vel.unpack_from(data, v_at)), list(eff.unpack_from(data, e_at)))
        decoded = decode_joint_state(data)  # raises CdrError for anything that is not a JointState
        layout = joint_state_layout(data)
        self._length = layout.length
        self._shape_end = layout.count_offsets[0] + 4
        self._shape = bytes(data[12:self._shape_end])
        self._head = bytes(data[:4])
        self._names = layout.names
        self._counts = [(o, bytes(data[o:o + 4])) for o in layout.count_offsets[1:]]
        self._arrays = [(struct.Struct(f"<{n}d"), at)
                        for n, at in zip(layout.counts, (layout.position, layout.velocity, layout.effort), strict=True)]
        return decoded
