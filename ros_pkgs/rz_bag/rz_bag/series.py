"""Recorded topics as numpy time series: stamps and the numbers each message type carries.

The graph's messages have fixed meanings (docs/topics.md "Topics"), so each type maps to a
small row of floats: JointState -> position, then velocity, then effort;
WrenchStamped -> force.z; Vector3Stamped -> x, y, z.  DiagnosticArray is kept as
(stamp, name, level, message) tuples.  A vehicle-stream topic (``rz graph --streams vehicle``)
becomes the per-corner series it stands for (:mod:`rz_bag.vehicle_split`).
"""

from __future__ import annotations

import os
from collections import defaultdict
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from rz_bag.reader import BagContents, decode, open_bag
from rz_bag.vehicle_split import corner_rows, is_vehicle_topic
from rz_cdr.codec import CdrError, decode_joint_state, decode_vector3_stamped, decode_wrench_z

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


def load_series(bag: str | os.PathLike[str] | BagContents, topics: Iterable[str] | None = None
                ) -> tuple[dict[str, Series], list[DiagnosticEvent]]:
    """Read ``topics`` (default: all) of a bag into :class:`Series`, and the diagnostics events."""
    contents = bag if isinstance(bag, BagContents) else open_bag(bag)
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
            fast = _stamp(msg.header), _row(raw.type, msg)
        types[raw.topic] = raw.type
        stamps[raw.topic].append(fast[0])
        logs[raw.topic].append(raw.log_time_ns)
        rows[raw.topic].append(fast[1])
    series = {}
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
    return series, events
