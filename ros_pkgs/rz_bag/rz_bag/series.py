"""Recorded topics as numpy time series: stamps and the numbers each message type carries.

The graph's messages have fixed meanings (docs/topics.md "Topics"), so each type maps to a
small row of floats: JointState -> position, then velocity, then effort;
WrenchStamped -> force.z; Vector3Stamped -> x, y, z; any other type with a header -> its stamp alone.
DiagnosticArray is kept as (stamp, name, level, message) tuples; a type without a header is left out.
Topics of the first three types whose messages share one layout (the graph's always do) are read as byte
matrices, several times faster than message by message (:func:`rz_bag.columns.chunk_matrices`), with the
same result. A vehicle-stream topic (``rz graph --streams vehicle``) becomes the per-corner series it
stands for (:mod:`rz_bag.vehicle_split`).
"""

from __future__ import annotations

import os
from collections import defaultdict
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from rz_bag.columns import chunk_matrices
from rz_bag.reader import BagContents, decode, open_bag
from rz_bag.storage import DAMAGE, BoundedFile, checked_summary
from rz_bag.vehicle_split import corner_columns, corner_rows, is_vehicle_topic
from rz_cdr.codec import (
    CdrError,
    decode_joint_state,
    decode_vector3_stamped,
    decode_wrench_z,
    joint_state_layout,
    stamped_double_offset,
)
from rz_cdr.matrix import doubles, header_stamps, joint_state_spans

__all__ = ["DiagnosticEvent", "Series", "load_series"]


@dataclass(frozen=True)
class Series:
    """One topic: header stamps [ns] and a row of values per message, in arrival order."""

    topic: str
    type: str
    stamps_ns: np.ndarray
    values: np.ndarray
    log_times_ns: np.ndarray

    @property
    def count(self) -> int:
        """Number of messages."""
        return int(self.stamps_ns.size)


@dataclass(frozen=True)
class DiagnosticEvent:
    """One status of one /diagnostics message."""

    stamp_ns: int
    name: str
    hardware_id: str
    level: int
    message: str
    values: dict[str, str]


_ROW_TYPES = ("sensor_msgs/msg/JointState", "geometry_msgs/msg/WrenchStamped", "geometry_msgs/msg/Vector3Stamped")


def _stamp(header: Any) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def _row(type_name: str, msg: Any) -> list[float]:
    if type_name == "sensor_msgs/msg/JointState":
        return [*msg.position, *msg.velocity, *msg.effort]
    if type_name == "geometry_msgs/msg/WrenchStamped":
        return [msg.wrench.force.z]
    if type_name == "geometry_msgs/msg/Vector3Stamped":
        return [msg.vector.x, msg.vector.y, msg.vector.z]
    return []


def _fast_row(type_name: str, data: bytes) -> tuple[int, list[float]] | None:
    """(stamp [ns], row) of a per-corner message by rz_cdr's decoders, which read only what the row needs (several
    times faster than a whole rosbags message); None for other types, or bytes they refuse (rosbags then decides)."""
    try:
        if type_name == "sensor_msgs/msg/JointState":
            sec, nanosec, _names, position, velocity, effort = decode_joint_state(data)
            row = [*position, *velocity, *effort]
        elif type_name == "geometry_msgs/msg/WrenchStamped":
            sec, nanosec, force_z = decode_wrench_z(data)
            row = [force_z]
        elif type_name == "geometry_msgs/msg/Vector3Stamped":
            sec, nanosec, x, y, z = decode_vector3_stamped(data)
            row = [x, y, z]
        else:
            return None
    except CdrError:
        return None
    return sec * 1_000_000_000 + nanosec, row


def _matrix_values(type_name: str, matrix: np.ndarray) -> np.ndarray | None:
    """The rows :func:`_fast_row` gives, for every message of one byte matrix at once; None unless every message shares
    the first one's encapsulation, frame and (a JointState) names and counts, and the first one decodes."""
    first = bytes(matrix[0])
    fixed = [slice(0, 4)]
    try:
        if type_name == "sensor_msgs/msg/JointState":
            layout = joint_state_layout(first)
            fixed += joint_state_spans(layout)
            blocks = [(start, n) for start, n in zip((layout.position, layout.velocity, layout.effort), layout.counts,
                                                     strict=True) if n]
        elif type_name in ("geometry_msgs/msg/WrenchStamped", "geometry_msgs/msg/Vector3Stamped"):
            wrench = type_name == "geometry_msgs/msg/WrenchStamped"
            (decode_wrench_z if wrench else decode_vector3_stamped)(first)
            start = stamped_double_offset(first, 2 if wrench else 0)
            fixed.append(slice(12, start))
            blocks = [(start, 1 if wrench else 3)]
        else:
            return None
    except CdrError:
        return None
    if not all((matrix[:, f] == matrix[0, f]).all() for f in fixed):
        return None
    columns = [doubles(matrix, start, n) for start, n in blocks]
    return np.hstack(columns) if columns else np.empty((matrix.shape[0], 0))


def _bulk_series(contents: BagContents, topics: Iterable[str] | None) -> tuple[dict[str, Series], set[str]]:
    """The topics of :func:`_fast_row`'s types and the vehicle streams read as byte matrices (several times faster than
    message by message), where the bag allows it: the series, exactly as message by message, and the topics read."""
    wanted = None if topics is None else set(topics)
    candidates = [t.name for t in contents.info.topics if (wanted is None or t.name in wanted)
                  and (t.type in _ROW_TYPES or is_vehicle_topic(t.name, t.type))]
    matrices = chunk_matrices(contents, candidates) if candidates else None
    out: dict[str, Series] = {}
    read: set[str] = set()
    for topic, (type_name, matrix, log_times) in (matrices or {}).items():
        if (np.diff(log_times) < 0).any():  # out of log-time order: message by message, as the reader orders them
            continue
        stamps = header_stamps(matrix)
        if is_vehicle_topic(topic, type_name):
            split = corner_columns(topic, type_name, matrix)
            if split is None or any(t in out for t, *_ in split):
                continue
            for corner_topic, corner_type, keep, values in split:
                out[corner_topic] = Series(corner_topic, corner_type, stamps if keep is None else stamps[keep], values,
                                           log_times if keep is None else log_times[keep])
        elif type_name in _ROW_TYPES and (rows := _matrix_values(type_name, matrix)) is not None and topic not in out:
            out[topic] = Series(topic, type_name, stamps, rows, log_times)
        else:
            continue
        read.add(topic)
    return out, read


def _file_topics(contents: BagContents) -> set[str] | None:
    """Every topic a channel of the bag's files names, from their summaries (None if one has none)."""
    topics: set[str] = set()
    for file in contents.files:
        with BoundedFile(file) as stream:
            try:
                summary = checked_summary(stream)
            except DAMAGE:
                return None
        if summary is None:
            return None
        topics |= {ch.topic for ch in summary.channels.values()}
    return topics


def load_series(bag: str | os.PathLike[str] | BagContents, topics: Iterable[str] | None = None, *,
                by_message: bool = False
                ) -> tuple[dict[str, Series], list[DiagnosticEvent]]:
    """Read ``topics`` (default: all) of a bag into :class:`Series` (by topic, in name order), and the diagnostics
    events.

    ``by_message`` reads every message one by one (the oracle of the byte-matrix path, which gives the same).
    """
    contents = bag if isinstance(bag, BagContents) else open_bag(bag)
    asked = None if topics is None else list(topics)
    bulk, read = ({}, set()) if by_message else _bulk_series(contents, asked)
    rest = (_file_topics(contents) if asked is None else set(asked)) if read else None
    if rest is None:
        bulk = {}
    else:  # the rest message by message: every other topic the bag's files hold, or the rest of those asked for
        topics = sorted(rest - read)
    stamps: dict[str, list[int]] = defaultdict(list)
    logs: dict[str, list[int]] = defaultdict(list)
    rows: dict[str, list[list[float]]] = defaultdict(list)
    types: dict[str, str] = {}
    events: list[DiagnosticEvent] = []
    for raw in contents.messages(topics):
        vehicle = is_vehicle_topic(raw.topic, raw.type)
        fast = None if vehicle else _fast_row(raw.type, raw.data)
        if fast is None:
            msg: Any = decode(raw.type, raw.data)  # a rosbags message of raw.type, its class built at run time
            if raw.type == "diagnostic_msgs/msg/DiagnosticArray":
                stamp = _stamp(msg.header)
                events.extend(DiagnosticEvent(stamp, s.name, s.hardware_id, int(s.level), s.message,
                                              {kv.key: kv.value for kv in s.values}) for s in msg.status)
                continue
            if vehicle:  # the per-corner topics it stands for (rz_bag.vehicle_split)
                stamp = _stamp(msg.header)
                for topic, type_name, row in corner_rows(raw.topic, msg):
                    types[topic] = type_name
                    stamps[topic].append(stamp)
                    logs[topic].append(raw.log_time_ns)
                    rows[topic].append(row)
                continue
            if not hasattr(msg, "header"):  # no stamp to put it on the time axis (a String, a TFMessage): left out
                continue
            fast = _stamp(msg.header), _row(raw.type, msg)
        types[raw.topic] = raw.type
        stamps[raw.topic].append(fast[0])
        logs[raw.topic].append(raw.log_time_ns)
        rows[raw.topic].append(fast[1])
    if types.keys() & bulk.keys():  # a per-corner topic both recorded and split from a vehicle stream: in log order
        return load_series(contents, asked, by_message=True)
    series = bulk
    for topic, type_name in types.items():
        widths = {len(r) for r in rows[topic]}
        if len(widths) == 1:  # the graph's topics: one layout throughout
            values = np.array(rows[topic], dtype=np.float64).reshape(len(rows[topic]), widths.pop())
        else:  # rows of several lengths, NaN-padded to the longest
            values = np.full((len(rows[topic]), max(widths, default=0)), np.nan)
            for i, r in enumerate(rows[topic]):
                values[i, : len(r)] = r
        series[topic] = Series(topic, type_name, np.asarray(stamps[topic], dtype=np.int64), values,
                               np.asarray(logs[topic], dtype=np.int64))
    return {t: series[t] for t in sorted(series)}, events
