"""Bulk decoding of the graph's fixed-layout topics into numpy columns.

One hour at 1 kHz is 3.6 M messages per topic; decoding them one by one in
Python costs more than reading them.  Every message of a graph topic has the
same length and layout (fixed joint names and frame), so the payloads are
stacked into one byte matrix and each field is read as a strided view at the
offset found in the first message.  A topic whose messages differ in length
falls back to the per-message decoder.  Tests prove both equal to rosbags'.

The byte matrices are gathered chunk by chunk only from files of the fast path
(:mod:`rz_bag.reader`); every chunk is checked against its CRC first, and a
chunk that fails (or does not decompress) is skipped and reported as a
:class:`~rz_bag.reader.DamagedChunk`, never decoded.  Files of the general path
(rosbags), truncated files and anything unexpected are read message by message.

A JointState may carry several joints: ``joints`` names the entry per topic
(rz analyze ``--joint``); without a name the message must carry exactly one.

:func:`read_joint_states` keeps what an observer needs to judge each travel message as the
live node does: the names and the array lengths of every message (in blocks of consecutive
messages that share them) and the messages that are not a JointState at all.
"""

from __future__ import annotations

import struct
from collections import defaultdict
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from rz_bag.errors import BagReadError
from rz_bag.joint_blocks import JointStates, Undecodable, grouped_joint_states, uniform_joint_states
from rz_bag.reader import BagContents, DamagedChunk, damaged_chunk
from rz_bag.storage import DAMAGE, BoundedFile, checked_summary, read_chunk, verified
from rz_cdr.codec import (
    decode_joint_state,
    decode_vector3_stamped,
    decode_wrench_z,
    joint_state_layout,
    stamped_double_offset,
)
from rz_cdr.matrix import doubles, header_stamps, joint_state_spans

if TYPE_CHECKING:
    from collections.abc import Mapping
    from pathlib import Path

__all__ = ["Columns", "JointStates", "Undecodable", "chunk_matrices", "read_columns", "read_drive",
           "read_joint_state_topics", "read_joint_states"]

_JOINT_STATE = "sensor_msgs/msg/JointState"
_WRENCH = "geometry_msgs/msg/WrenchStamped"
_VECTOR3 = "geometry_msgs/msg/Vector3Stamped"
_IMU = "sensor_msgs/msg/Imu"
_COLUMNS = {_JOINT_STATE: ("position", "effort"), _WRENCH: ("force_z",), _VECTOR3: ("x", "y", "z"),
            _IMU: ("accel_z",)}
_FIRST_DOUBLE = {_WRENCH: 2, _VECTOR3: 0, _IMU: 27}  # float64s after the header before the first column
_IMU_ACCEL_COVARIANCE = 28  # linear_acceleration_covariance[0]: -1 marks the acceleration unknown


@dataclass(frozen=True)
class Columns:
    """One topic as columns: header stamps [ns] and named float64 fields (NaN where absent)."""

    topic: str
    type: str
    stamps_ns: np.ndarray
    fields: dict[str, np.ndarray]

    @property
    def count(self) -> int:
        """Number of messages."""
        return int(self.stamps_ns.size)


def _doubles(matrix: np.ndarray, offset: int) -> np.ndarray:
    return doubles(matrix, offset)[:, 0]


def _joint_index(topic: str, names: tuple[str, ...] | list[str], positions: int, joint: str | None) -> int | None:
    """Which entry of a JointState to read: ``joint`` by name, else the only one; None if it is absent.

    Raises:
        BagReadError: No joint is named and the message carries more than one.
    """
    if joint is None:
        if positions > 1:
            shown = ", ".join(repr(n[:40]) for n in names[:5]) + (", ..." if len(names) > 5 else "")
            raise BagReadError(f"{topic} carries {positions} joints ({shown}); name the one with the travel "
                               "(rz analyze --joint NAME)")
        return 0 if positions == 1 else None
    if joint in names and names.index(joint) < positions:
        return names.index(joint)
    return None


def _no_joint(topic: str, joint: str, names: tuple[str, ...] | list[str]) -> BagReadError:
    shown = ", ".join(repr(n[:40]) for n in names[:5]) + (", ..." if len(names) > 5 else "")
    return BagReadError(f"{topic} has no joint {joint!r} with a position (its joints: {shown or 'none'})")


def _bulk(topic: str, type_name: str, datas: list[bytes], matrix: np.ndarray | None = None,
          joint: str | None = None) -> tuple[np.ndarray, dict[str, np.ndarray]] | None:
    first = datas[0]
    length = len(first)
    if matrix is None:
        if any(len(d) != length for d in datas):
            return None
        matrix = np.frombuffer(b"".join(datas), dtype=np.uint8).reshape(len(datas), length)
    count = matrix.shape[0]
    if type_name == _JOINT_STATE:
        layout = joint_state_layout(first)
        # The frame, the names and the three counts (the stamp and the values aside) fix the layout: all equal.
        if not all((matrix[:, f] == matrix[0, f]).all() for f in joint_state_spans(layout)):
            return None
        i = _joint_index(topic, layout.names, layout.counts[0], joint)
        if i is None and joint is not None:
            raise _no_joint(topic, joint, layout.names)
        nan = np.full(count, np.nan)
        position = _doubles(matrix, layout.position + 8 * i) if i is not None else nan
        effort = _doubles(matrix, layout.effort + 8 * i) if i is not None and i < layout.counts[2] else nan
        return header_stamps(matrix), {"position": position, "effort": effort}
    names = _COLUMNS[type_name]
    fields = {n: _doubles(matrix, stamped_double_offset(first, i + _FIRST_DOUBLE[type_name]))
              for i, n in enumerate(names)}
    if type_name == _IMU:  # an acceleration marked unknown is no value, as decode_imu_accel_z refuses it
        unknown = _doubles(matrix, stamped_double_offset(first, _IMU_ACCEL_COVARIANCE)) == -1.0
        fields["accel_z"] = np.where(unknown, np.nan, fields["accel_z"])
    return header_stamps(matrix), fields


def _one_by_one(topic: str, type_name: str, datas: list[bytes], joint: str | None = None
                ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    stamps = np.empty(len(datas), dtype=np.int64)
    fields = {n: np.full(len(datas), np.nan) for n in _COLUMNS[type_name]}
    found, names = False, list[str]()
    for i, data in enumerate(datas):
        if type_name == _JOINT_STATE:
            sec, nanosec, names, position, _, effort = decode_joint_state(data)
            k = _joint_index(topic, names, len(position), joint)
            if k is not None:
                found = True
                fields["position"][i] = position[k]
                fields["effort"][i] = effort[k] if k < len(effort) else np.nan
        elif type_name == _WRENCH:
            sec, nanosec, fields["force_z"][i] = decode_wrench_z(data)
        elif type_name == _IMU:  # linear_acceleration.z, NaN where marked unknown (covariance[0] = -1)
            (covariance,) = struct.unpack_from("<d", data, stamped_double_offset(data, _IMU_ACCEL_COVARIANCE))
            (accel,) = struct.unpack_from("<d", data, stamped_double_offset(data, _FIRST_DOUBLE[_IMU]))
            sec, nanosec = struct.unpack_from("<iI", data, 4)
            fields["accel_z"][i] = np.nan if covariance == -1.0 else accel
        else:
            sec, nanosec, fields["x"][i], fields["y"][i], fields["z"][i] = decode_vector3_stamped(data)
        stamps[i] = sec * 1_000_000_000 + nanosec
    if type_name == _JOINT_STATE and joint is not None and not found and datas:
        raise _no_joint(topic, joint, names)
    return stamps, fields


def _chunk_columns(file: Path, topics: frozenset[str], damaged: list[DamagedChunk],
                   log_times: dict[str, list[np.ndarray]] | None = None
                   ) -> dict[str, tuple[str, list[np.ndarray]]] | None:
    """Per topic, its message payloads as byte matrices, gathered chunk by chunk with the MCAP message indexes.

    Each chunk's MessageIndex gives every message's offset in the decompressed records; when
    all of a topic's messages in a chunk have the same length (the graph's always do), numpy
    gathers them in one step.  A chunk that does not decompress or fails its CRC is added to
    ``damaged`` and skipped.  Returns None where this does not apply (no usable summary, an
    unknown compression, varying lengths, a chunk without message index, anything else
    malformed); the caller then reads message by message, which reports damage properly.
    With ``log_times``, each block's log times [ns] are appended there, per topic, beside it.
    """
    with BoundedFile(file) as stream:
        try:
            return _gather(file, stream, topics, damaged, log_times)
        except DAMAGE:
            return None


def _gather(file: Path, stream: BoundedFile, topics: frozenset[str], damaged: list[DamagedChunk],
            log_times: dict[str, list[np.ndarray]] | None) -> dict[str, tuple[str, list[np.ndarray]]] | None:
    summary = checked_summary(stream)
    if summary is None or not summary.chunk_indexes:
        return None
    wanted = {cid: ch.topic for cid, ch in summary.channels.items() if ch.topic in topics}
    types = {cid: summary.schemas[ch.schema_id].name for cid, ch in summary.channels.items() if cid in wanted}
    parts: dict[str, tuple[str, list[np.ndarray]]] = {t: (types[c], []) for c, t in wanted.items()}
    # In the order rz_bag.reader visits them (by start time, then by place in the file).
    for index in sorted(summary.chunk_indexes, key=lambda i: (i.message_start_time, i.chunk_start_offset)):
        if index.compression not in ("zstd", "") or not index.message_index_offsets:
            return None
        if not set(index.message_index_offsets) & set(wanted):
            continue
        try:
            chunk = np.frombuffer(verified(read_chunk(stream, index)), dtype=np.uint8)
        except DAMAGE as err:
            damaged.append(damaged_chunk(file, index, err))
            continue
        for cid, offset in index.message_index_offsets.items():
            if cid not in wanted:
                continue
            stream.seek(offset)
            head = stream.read(15)
            (pairs_len,) = struct.unpack_from("<I", head, 11)
            if pairs_len % 16:
                return None
            pairs = np.frombuffer(stream.read(pairs_len), dtype="<u8").reshape(-1, 2)
            at = pairs[:, 1].astype(np.int64)
            if not at.size:
                continue
            if at.min() < 0 or at.max() + 31 > chunk.size:
                return None  # an offset outside the chunk
            lengths = chunk[(at + 1)[:, None] + np.arange(8)].copy().view("<u8")[:, 0]
            if not (lengths == lengths[0]).all() or not 22 <= int(lengths[0]) <= chunk.size:
                return None
            size = int(lengths[0]) - 22  # channel, sequence, log and publish times precede the data
            if at.max() + 31 + size > chunk.size:
                return None
            parts[wanted[cid]][1].append(chunk[(at + 31)[:, None] + np.arange(size)])
            if log_times is not None:  # after the opcode, length, channel id and sequence
                log_times.setdefault(wanted[cid], []).append(chunk[(at + 15)[:, None] + np.arange(8)].copy().view("<u8")
                                                             [:, 0].astype(np.int64))
    return parts


def _from_matrix(topic: str, type_name: str, matrix: np.ndarray, joint: str | None
                 ) -> tuple[np.ndarray, dict[str, np.ndarray]] | None:
    return _bulk(topic, type_name, [bytes(matrix[0])], matrix=matrix, joint=joint)


def _raw_messages(contents: BagContents, topics: frozenset[str], damaged: list[DamagedChunk] | None
                  ) -> Iterable[tuple[str, str, bytes]]:
    """(topic, type, data) in log-time order, through :mod:`rz_bag.reader` (bounded, damage-reporting)."""
    for msg in contents.messages(topics, damaged=damaged):
        yield msg.topic, msg.type, msg.data


def _all_chunk_columns(contents: BagContents, topics: frozenset[str], damaged: list[DamagedChunk],
                       log_times: dict[str, list[np.ndarray]] | None = None
                       ) -> dict[str, tuple[str, list[np.ndarray]]] | None:
    """:func:`_chunk_columns` over every file of the bag, in file order (a split bag's files follow in time)."""
    merged: dict[str, tuple[str, list[np.ndarray]]] = {}
    for file in contents.files:
        parts = _chunk_columns(file, topics, damaged, log_times)
        if parts is None:
            return None
        for topic, (type_name, blocks) in parts.items():
            seen = merged.setdefault(topic, (type_name, []))
            if seen[0] != type_name:
                return None
            seen[1].extend(blocks)
    return merged


def _fast_parts(contents: BagContents, wanted: frozenset[str], damaged: list[DamagedChunk] | None
                ) -> tuple[dict[str, tuple[str, list[np.ndarray]]] | None, list[DamagedChunk]]:
    """The fast path's byte matrices of ``wanted`` and the damaged chunks met, or (None, []) off the fast path.

    Raises:
        BagReadError: A chunk is damaged and ``damaged`` is None (the caller did not ask to skip).
    """
    if contents.truncations or contents.sequential or contents.general:
        return None, []
    found: list[DamagedChunk] = []
    parts = _all_chunk_columns(contents, wanted, found)
    if parts is not None and found and damaged is None:
        first = found[0]
        raise BagReadError(f"damaged chunk at byte {first.offset} of {first.file}: {first.reason}; "
                           "`rz analyze` skips it and says so")
    return parts, found


def chunk_matrices(contents: BagContents, topics: Iterable[str]
                   ) -> dict[str, tuple[str, np.ndarray, np.ndarray]] | None:
    """Per topic of ``topics`` whose messages all have one length: its type, its payloads as one byte matrix (a row per
    message, in the order :meth:`BagContents.messages` yields them) and their log times [ns].

    None where the fast path does not apply (see :func:`_chunk_columns`) or a chunk is damaged: the caller then reads
    message by message, which reports the damage. A topic of several lengths is left out.
    """
    if contents.truncations or contents.sequential or contents.general:
        return None
    found: list[DamagedChunk] = []
    logs: dict[str, list[np.ndarray]] = {}
    parts = _all_chunk_columns(contents, frozenset(topics), found, logs)
    if parts is None or found:
        return None
    out = {}
    for topic, (type_name, blocks) in parts.items():
        if blocks and len({b.shape[1] for b in blocks}) == 1:
            out[topic] = (type_name, np.concatenate(blocks) if len(blocks) > 1 else blocks[0],
                          np.concatenate(logs[topic]))
    return out


def read_columns(contents: BagContents, topics: Iterable[str], *, joints: Mapping[str, str] | None = None,
                 damaged: list[DamagedChunk] | None = None) -> dict[str, Columns]:
    """Read ``topics`` (JointState, WrenchStamped, Vector3Stamped or Imu) of a bag into columns.

    Args:
        contents: The opened bag.
        topics: Topics to read; those of other types are left out.
        joints: Per JointState topic, the joint to read (position, effort); a topic not
            listed must carry exactly one joint. A message without the joint gives NaN.
        damaged: If given, damaged chunks (CRC mismatch, not decompressible) are listed here
            and skipped; else the first one raises.

    Raises:
        BagReadError: The bag or a message in it cannot be read, a JointState carries several
            joints and none is named, or the named joint is in none of its messages.
    """
    wanted = frozenset(topics)
    parts, found = _fast_parts(contents, wanted, damaged)
    return _columns(contents, wanted, joints or {}, parts, found, damaged)


def _columns(contents: BagContents, wanted: frozenset[str], joints: Mapping[str, str],
             parts: dict[str, tuple[str, list[np.ndarray]]] | None, found: list[DamagedChunk],
             damaged: list[DamagedChunk] | None) -> dict[str, Columns]:
    """:func:`read_columns` from a fast pass already made (``parts``, None off the fast path)."""
    if parts is not None:
        out = {}
        for topic, (type_name, blocks) in parts.items():
            if topic not in wanted or type_name not in _COLUMNS or not blocks:
                continue
            try:
                matrix = np.concatenate(blocks) if len(blocks) > 1 else blocks[0]
                decoded = _from_matrix(topic, type_name, matrix, joints.get(topic))
            except DAMAGE:  # malformed payloads: the general path says which
                decoded = None
            if decoded is None:
                break
            out[topic] = Columns(topic, type_name, *decoded)
        else:
            if damaged is not None:
                damaged.extend(found)
            return out
    raw: dict[str, list[bytes]] = defaultdict(list)
    types: dict[str, str] = {}
    for topic, type_name, data in _raw_messages(contents, wanted, damaged):
        if type_name in _COLUMNS:
            raw[topic].append(data)
            types[topic] = type_name
    out = {}
    for topic, datas in raw.items():
        joint = joints.get(topic)
        try:
            decoded = _bulk(topic, types[topic], datas, joint=joint) or _one_by_one(topic, types[topic], datas, joint)
        except (*DAMAGE, ArithmeticError) as err:  # CdrError is a ValueError
            raise BagReadError(f"cannot decode {topic} [{types[topic]}] in {contents.directory}: {err}") from err
        out[topic] = Columns(topic, types[topic], *decoded)
    return out


def read_joint_states(contents: BagContents, topic: str, *, damaged: list[DamagedChunk] | None = None
                      ) -> list[JointStates | Undecodable]:
    """Every message of a JointState topic, in order, as an observer judges them.

    A topic whose messages differ only in their stamps and values (a corner's travel, or a
    vehicle's ``/joint_states`` with its joints in a fixed order) comes back as one block,
    gathered in bulk as :func:`read_columns` does; any other topic is decoded message by
    message.  A message that does not decode is an :class:`Undecodable` in its place,
    not an error: the live observer refuses such a message and goes on, and so does analysis.

    Args:
        contents: The opened bag.
        topic: The JointState topic.
        damaged: If given, damaged chunks are listed here and skipped; else the first one raises.

    Raises:
        BagReadError: The bag itself cannot be read.
    """
    return read_joint_state_topics(contents, [topic], damaged=damaged)[topic]


def read_joint_state_topics(contents: BagContents, topics: Iterable[str], *,
                            damaged: list[DamagedChunk] | None = None) -> dict[str, list[JointStates | Undecodable]]:
    """:func:`read_joint_states` of several topics in one pass over the bag (one per corner's travel)."""
    wanted = frozenset(topics)
    parts, found = _fast_parts(contents, wanted, damaged)
    return _joint_states(contents, wanted, parts, found, damaged)


def read_drive(contents: BagContents, columns: Iterable[str], travel: Iterable[str], *,
               damaged: list[DamagedChunk] | None = None
               ) -> tuple[dict[str, Columns], dict[str, list[JointStates | Undecodable]]]:
    """:func:`read_columns` of ``columns`` and :func:`read_joint_state_topics` of ``travel``, in one pass."""
    column_topics, travel_topics = frozenset(columns), frozenset(travel)
    parts, found = _fast_parts(contents, column_topics | travel_topics, damaged)
    cols = _columns(contents, column_topics, {}, parts, found, damaged)
    seen = list(damaged) if damaged is not None else None
    states = _joint_states(contents, travel_topics, parts, found, seen)
    if damaged is not None and seen is not None:
        damaged.extend(d for d in seen[len(damaged):] if d not in damaged)
    return cols, states


def _joint_states(contents: BagContents, wanted: frozenset[str], parts: dict[str, tuple[str, list[np.ndarray]]] | None,
                  found: list[DamagedChunk], damaged: list[DamagedChunk] | None
                  ) -> dict[str, list[JointStates | Undecodable]]:
    """:func:`read_joint_state_topics` from a fast pass already made (``parts``, None off the fast path)."""
    out: dict[str, list[JointStates | Undecodable]] = {}
    if parts is not None:
        for topic in wanted:
            type_name, blocks = parts.get(topic, (_JOINT_STATE, []))
            if type_name != _JOINT_STATE or not blocks:
                out[topic] = []
                continue
            if len({b.shape[1] for b in blocks}) > 1:  # the message size changed between chunks: one by one
                continue
            uniform = uniform_joint_states(np.concatenate(blocks) if len(blocks) > 1 else blocks[0])
            if uniform is not None:
                out[topic] = [uniform]
        if damaged is not None:
            damaged.extend(found)
    rest = wanted - out.keys()
    if rest:
        raw: dict[str, list[bytes]] = defaultdict(list)
        # Damage the fast pass met is listed already; a second read of it is not listed again.
        again = damaged if parts is None else ([] if damaged is not None else None)
        for topic, type_name, data in _raw_messages(contents, frozenset(rest), again):
            if type_name == _JOINT_STATE:
                raw[topic].append(data)
        for topic in rest:
            datas = raw.get(topic, [])
            uniform = None
            if datas and all(len(d) == len(datas[0]) for d in datas):
                uniform = uniform_joint_states(np.frombuffer(b"".join(datas), dtype=np.uint8).reshape(len(datas), -1))
            out[topic] = [uniform] if uniform is not None else (grouped_joint_states(datas) if datas else [])
    return out
