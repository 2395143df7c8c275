"""CDR of the vehicle-level messages: ``rz_interfaces/msg/WheelLoads``, ``WheelMargins``, ``WheelFriction``, and a
``sensor_msgs/JointState`` carrying every corner's joint.

As in :mod:`rz_cdr.codec`: little-endian CDR with its 4-byte encapsulation header, each primitive
aligned to its size from the start of the payload, a sequence as a uint32 count followed by its
elements (a float64 sequence aligned to 8 only when it has elements). Everything that does not
change from sample to sample (the frame id, the corner names, the counts) is serialized once per
encoder; a sample packs only its stamp and numbers. Byte-equality with rclpy's own serialization
is tested (``tests/rz_cdr/test_vehicle_codec.py``).
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Sequence
from typing import Protocol

import numpy as np

from rz_cdr.codec import CdrError

__all__ = ["WHEEL_ARRAYS", "JointStatesEncode", "WheelLoadsDecoder", "array_layout", "decode_wheel_friction",
           "decode_wheel_loads", "decode_wheel_margins", "joint_states_encoder", "wheel_friction_encoder",
           "wheel_loads_encoder", "wheel_margins_encoder"]

_HEADER = b"\x00\x01\x00\x00"  # CDR_LE, no options
_U32 = struct.Struct("<I")
_STAMP = struct.Struct("<iI")


class _Writer:
    """Builds the constant parts of a message around the slots of its numbers."""

    def __init__(self) -> None:
        self.parts: list[bytes] = []
        self.size = 0  # payload offset

    def raw(self, data: bytes) -> None:
        self.parts.append(data)
        self.size += len(data)

    def align(self, n: int) -> None:
        self.raw(b"\x00" * ((-self.size) % n))

    def string(self, text: str) -> None:
        data = text.encode("utf-8")
        self.align(4)
        self.raw(_U32.pack(len(data) + 1) + data + b"\x00")

    def strings(self, texts: Sequence[str]) -> None:
        self.align(4)
        self.raw(_U32.pack(len(texts)))
        for text in texts:
            self.string(text)

    def count(self, n: int, element: int) -> None:
        """A sequence's count, then the alignment of its first element (none when it is empty)."""
        self.align(4)
        self.raw(_U32.pack(n))
        if n:
            self.align(element)

    def take(self) -> bytes:
        out = b"".join(self.parts)
        self.parts = []
        return out


def _header_tail(w: _Writer, frame_id: str) -> None:
    w.size = 8  # after the stamp
    w.string(frame_id)


def wheel_loads_encoder(frame_id: str, corners: Sequence[str]
                        ) -> Callable[[int, int, np.ndarray, np.ndarray, np.ndarray], bytes]:
    """``encode(sec, nanosec, r_z, sigma, state)``: a WheelLoads for these corners (arrays of len(corners))."""
    n = len(corners)
    w = _Writer()
    _header_tail(w, frame_id)
    w.strings(corners)
    w.count(n, 8)
    before_r = w.take()
    w.size += 8 * n
    w.count(n, 8)
    before_sigma = w.take()
    w.size += 8 * n
    w.count(n, 1)
    before_state = w.take()
    pack = struct.Struct(f"<iI{len(before_r)}s{n}d{len(before_sigma)}s{n}d{len(before_state)}s{n}B").pack

    def encode(sec: int, nanosec: int, r_z: np.ndarray, sigma: np.ndarray, state: np.ndarray) -> bytes:
        return _HEADER + pack(sec, nanosec, before_r, *r_z.tolist(), before_sigma, *sigma.tolist(), before_state,
                              *state.tolist())

    return encode


def wheel_margins_encoder(frame_id: str, corners: Sequence[str]
                          ) -> Callable[[int, int, np.ndarray, np.ndarray, np.ndarray], bytes]:
    """``encode(sec, nanosec, valid, margins, limits)``: a WheelMargins; ``margins`` and ``limits`` are (3, N)
    (bearing, traction, steering), ``valid`` is N booleans."""
    n = len(corners)
    w = _Writer()
    _header_tail(w, frame_id)
    w.strings(corners)
    w.count(n, 1)
    pieces = [w.take()]
    w.size += n
    for _ in range(6):
        w.count(n, 8)
        pieces.append(w.take())
        w.size += 8 * n
    fmt = f"<iI{len(pieces[0])}s{n}B" + "".join(f"{len(p)}s{n}d" for p in pieces[1:])
    pack = struct.Struct(fmt).pack

    def encode(sec: int, nanosec: int, valid: np.ndarray, margins: np.ndarray, limits: np.ndarray) -> bytes:
        values: list[object] = [sec, nanosec, pieces[0], *[1 if v else 0 for v in valid.tolist()]]
        for piece, row in zip(pieces[1:], [*margins, *limits], strict=True):
            values.append(piece)
            values.extend(row.tolist())
        return _HEADER + pack(*values)

    return encode


def wheel_friction_encoder(frame_id: str, corners: Sequence[str]
                           ) -> Callable[[int, int, np.ndarray, np.ndarray, np.ndarray], bytes]:
    """``encode(sec, nanosec, minimum, mean, maximum)``: a WheelFriction (arrays of len(corners))."""
    n = len(corners)
    w = _Writer()
    _header_tail(w, frame_id)
    w.strings(corners)
    pieces = []
    for _ in range(3):
        w.count(n, 8)
        pieces.append(w.take())
        w.size += 8 * n
    pack = struct.Struct("<iI" + "".join(f"{len(p)}s{n}d" for p in pieces)).pack

    def encode(sec: int, nanosec: int, minimum: np.ndarray, mean: np.ndarray, maximum: np.ndarray) -> bytes:
        return _HEADER + pack(sec, nanosec, pieces[0], *minimum.tolist(), pieces[1], *mean.tolist(), pieces[2],
                              *maximum.tolist())

    return encode


class JointStatesEncode(Protocol):
    """The encoder :func:`joint_states_encoder` returns."""

    def __call__(self, sec: int, nanosec: int, position: Sequence[float], effort: Sequence[float] | None = None,
                 velocity: Sequence[float] | None = None) -> bytes: ...


def joint_states_encoder(frame_id: str, names: Sequence[str], with_effort: bool, with_velocity: bool = False
                         ) -> JointStatesEncode:
    """``encode(sec, nanosec, position, effort, velocity=None)``: a JointState of these joints, with an effort and
    a velocity per joint if asked (else those sequences are empty)."""
    n = len(names)
    w = _Writer()
    _header_tail(w, frame_id)
    w.strings(names)
    w.count(n, 8)
    before_position = w.take()
    w.size += 8 * n
    v = n if with_velocity else 0
    w.count(v, 8)
    before_velocity = w.take()
    w.size += 8 * v
    m = n if with_effort else 0
    w.count(m, 8)
    before_effort = w.take()
    pack = struct.Struct(f"<iI{len(before_position)}s{n}d{len(before_velocity)}s{v}d{len(before_effort)}s{m}d").pack

    def encode(sec: int, nanosec: int, position: Sequence[float], effort: Sequence[float] | None = None,
               velocity: Sequence[float] | None = None) -> bytes:
        return _HEADER + pack(sec, nanosec, before_position, *position, before_velocity,
                              *(velocity if with_velocity and velocity is not None else ()), before_effort,
                              *(effort if with_effort and effort is not None else ()))

    return encode


class _Reader:
    def __init__(self, data: bytes) -> None:
        if len(data) < 12 or data[:2] != b"\x00\x01":
            raise CdrError(f"not a little-endian CDR message ({len(data)} bytes)")
        self.payload = memoryview(data)[4:]
        self.offset = 8
        self.spans: list[tuple[int, int]] = []  # payload bytes that are lengths, counts and characters
        self.sec, self.nanosec = _STAMP.unpack_from(self.payload, 0)
        if self.nanosec >= 1_000_000_000:
            raise CdrError(f"stamp nanosec {self.nanosec} >= 1e9")

    def align(self, n: int) -> None:
        self.offset += (-self.offset) % n

    def u32(self) -> int:
        self.align(4)
        (value,) = _U32.unpack_from(self.payload, self.offset)
        self.spans.append((self.offset, self.offset + 4))
        self.offset += 4
        return int(value)

    def string(self) -> str:
        length = self.u32()
        end = self.offset + length
        if length == 0 or end > len(self.payload):
            raise CdrError(f"string of length {length} at {self.offset} is malformed")
        text = bytes(self.payload[self.offset:end - 1]).decode("utf-8")
        self.spans.append((self.offset, end))
        self.offset = end
        return text

    def strings(self) -> list[str]:
        count = self.u32()
        if count > len(self.payload):
            raise CdrError(f"string sequence of {count} cannot fit in {len(self.payload)} bytes")
        return [self.string() for _ in range(count)]

    def array(self, dtype: str, size: int, expected: int) -> np.ndarray:
        count = self.u32()
        if count != expected:
            raise CdrError(f"sequence of {count} for {expected} corners")
        if count:
            self.align(size)
        end = self.offset + size * count
        if end > len(self.payload):
            raise CdrError(f"sequence of {count} runs past the message")
        out = np.frombuffer(self.payload, dtype=dtype, count=count, offset=self.offset).copy()
        self.offset = end
        return out


def _decode(data: bytes, type_name: str, read: Callable[[_Reader, int], tuple[np.ndarray, ...]]
            ) -> tuple[int, int, list[str], np.ndarray, np.ndarray, np.ndarray]:
    """Header and corner names, then ``read(reader, corners)``'s arrays; CdrError for anything malformed."""
    r = _Reader(data)
    try:
        r.string()  # frame_id
        corners = r.strings()
        a, b, c = read(r, len(corners))
        return r.sec, r.nanosec, corners, a, b, c
    except (struct.error, UnicodeDecodeError) as err:
        raise CdrError(f"{type_name} malformed: {err}") from None


#: Per vehicle message type, its per-corner arrays after the corner names, in order, as (name, numpy dtype).
WHEEL_ARRAYS: dict[str, tuple[tuple[str, str], ...]] = {
    "rz_interfaces/msg/WheelLoads": (("normal_reaction", "<f8"), ("sigma", "<f8"), ("state", "u1")),
    "rz_interfaces/msg/WheelFriction": (("minimum", "<f8"), ("mean", "<f8"), ("maximum", "<f8")),
    "rz_interfaces/msg/WheelMargins": (("valid", "u1"), ("bearing_margin", "<f8"), ("traction_margin", "<f8"),
                                       ("steering_margin", "<f8"), ("bearing_capacity", "<f8"),
                                       ("traction_limit", "<f8"), ("steering_limit", "<f8"))}


_JOINT_ARRAYS = (("position", "<f8"), ("velocity", "<f8"), ("effort", "<f8"))


def array_layout(data: bytes, type_name: str) -> tuple[list[str], list[tuple[int, int]], list[tuple[int, int]]]:
    """The layout of one serialized JointState or message of a :data:`WHEEL_ARRAYS` type, for bulk decoding.

    Returns:
        The names (joints, or corners); per array in order (position, velocity, effort; or the type's), the byte offset
        in ``data`` (encapsulation header included) of its first element and its length; and the spans of ``data``
        that hold the frame id, the names and every count. Every message of a topic with the same bytes there has
        this layout (padding, the stamp and the elements may differ).

    Raises:
        CdrError: The bytes are not such a message.
    """
    r = _Reader(data)
    arrays = []
    try:
        r.string()  # frame_id
        names = r.strings()
        for _, dtype in _JOINT_ARRAYS if type_name == "sensor_msgs/msg/JointState" else WHEEL_ARRAYS[type_name]:
            size = np.dtype(dtype).itemsize
            count = r.u32()
            r.offset -= 4  # read again, as array() does
            r.spans.pop()
            r.array(dtype, size, count)
            arrays.append((4 + r.offset - size * count, count))
    except (struct.error, UnicodeDecodeError) as err:
        raise CdrError(f"{type_name} malformed: {err}") from None
    if type_name != "sensor_msgs/msg/JointState" and any(n != len(names) for _, n in arrays):
        raise CdrError(f"{type_name}: arrays of {[n for _, n in arrays]} for {len(names)} corners")
    return names, arrays, [(4 + a, 4 + b) for a, b in r.spans]


def decode_wheel_loads(data: bytes) -> tuple[int, int, list[str], np.ndarray, np.ndarray, np.ndarray]:
    """(sec, nanosec, corners, r_z, sigma, state) of a serialized WheelLoads."""
    return _decode(data, "WheelLoads", lambda r, n: (r.array("<f8", 8, n), r.array("<f8", 8, n),
                                                     r.array("u1", 1, n)))


class WheelLoadsDecoder:
    """:func:`decode_wheel_loads` for a stream, reading a message of the last one's layout at fixed offsets.

    An observer's WheelLoads differ only in the stamp and the numbers. A message of the same length whose
    encapsulation header, bytes from the frame id to the first array, and the two later counts (with
    their padding) equal the last fully decoded one's is read with three precompiled unpacks (about a
    twentieth of a full decode here); any other is decoded in full, and its layout becomes the reference.
    Same results as :func:`decode_wheel_loads` for every input, valid or not.
    """

    def __init__(self) -> None:
        self._length = -1
        self._checks: tuple[tuple[int, int, bytes], ...] = ()
        self._corners: tuple[str, ...] = ()
        self._arrays: tuple[tuple[struct.Struct, int], ...] = ()
        self.fast_reads = 0  # messages read at the reference layout's offsets

    def __call__(self, data: bytes) -> tuple[int, int, list[str], np.ndarray, np.ndarray, np.ndarray]:
        if len(data) == self._length and all(data[a:b] == ref for a, b, ref in self._checks):
            sec, nanosec = _STAMP.unpack_from(data, 4)
            if nanosec < 1_000_000_000:
                self.fast_reads += 1
                (r_z, r_at), (sigma, s_at), (state, t_at) = self._arrays
                return (sec, nanosec, list(self._corners), np.array(r_z.unpack_from(data, r_at)),
                        np.array(sigma.unpack_from(data, s_at)), np.array(state.unpack_from(data, t_at), np.uint8))
        decoded = decode_wheel_loads(data)  # raises CdrError for anything that is not a WheelLoads
        corners, arrays, _ = array_layout(data, "rz_interfaces/msg/WheelLoads")
        (r_at, n), (s_at, _), (t_at, _) = arrays
        # What fixes the layout: the header, everything from the frame id to the first element, and the bytes
        # between the arrays (a count and its padding).
        self._checks = ((0, 4, bytes(data[:4])), (12, r_at, bytes(data[12:r_at])),
                        (r_at + 8 * n, s_at, bytes(data[r_at + 8 * n:s_at])),
                        (s_at + 8 * n, t_at, bytes(data[s_at + 8 * n:t_at])))
        self._length = len(data)
        self._corners = tuple(corners)
        self._arrays = ((struct.Struct(f"<{n}d"), r_at), (struct.Struct(f"<{n}d"), s_at),
                        (struct.Struct(f"<{n}B"), t_at))
        return decoded


def decode_wheel_margins(data: bytes) -> tuple[int, int, list[str], np.ndarray, np.ndarray, np.ndarray]:
    """(sec, nanosec, corners, valid, margins (3, N), limits (3, N)) of a serialized WheelMargins."""
    def read(r: _Reader, n: int) -> tuple[np.ndarray, ...]:
        valid = r.array("u1", 1, n).astype(bool)
        rows = [r.array("<f8", 8, n) for _ in range(6)]
        return valid, np.array(rows[:3]), np.array(rows[3:])

    return _decode(data, "WheelMargins", read)


def decode_wheel_friction(data: bytes) -> tuple[int, int, list[str], np.ndarray, np.ndarray, np.ndarray]:
    """(sec, nanosec, corners, minimum, mean, maximum) of a serialized WheelFriction."""
    return _decode(data, "WheelFriction", lambda r, n: tuple(r.array("<f8", 8, n) for _ in range(3)))
