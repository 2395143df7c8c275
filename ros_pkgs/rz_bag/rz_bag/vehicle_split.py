"""A vehicle-stream message as the per-corner topics it stands for, so that every reader of bags takes both layouts.

``rz graph --streams vehicle`` records one message per stream and sample for the whole vehicle
(docs/topics.md "Topics", with the migration table). :func:`corner_rows` turns one of them into the
(per-corner topic, per-corner type, value row) triples the per-corner layout would have recorded,
with the same rows :mod:`rz_bag.series` gives that layout:

========================================== =================================================
vehicle topic (type)                        per-corner topics, rows
========================================== =================================================
``/joint_states`` (JointState)              ``/<c>/suspension/travel``: [L, F_sd if any]
``/vehicle/ground_truth/normal_reaction``   ``/<c>/ground_truth/normal_reaction``: [R_z]
``/vehicle/ground_truth/state`` (JointState) ``/<c>/ground_truth/state``: 3 positions, velocities, efforts
``/vehicle/peak_friction`` (WheelFriction)  ``/<c>/peak_friction``: [min, mean, max]
``/vehicle/normal_reaction`` (WheelLoads)   ``/<c>/normal_reaction``: [R_z] where VALID;
                                            ``/<c>/normal_reaction_sigma``: [sigma] where HAS_SIGMA
``/vehicle/margins`` (WheelMargins)         ``/<c>/margins`` and ``/<c>/limits`` where valid
========================================== =================================================

Joints are matched by name (``<c>_suspension``; ``<c>_sprung``, ``<c>_unsprung``, ``<c>_ground``), so
a vehicle's own ``/joint_states`` with other joints splits the same way.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rz_cdr.codec import CdrError
from rz_cdr.matrix import doubles
from rz_cdr.vehicle import WHEEL_ARRAYS, array_layout

__all__ = ["VEHICLE_TYPES", "corner_columns", "corner_rows", "is_vehicle_topic"]

_WRENCH, _VECTOR, _JOINTS = "geometry_msgs/msg/WrenchStamped", "geometry_msgs/msg/Vector3Stamped", \
    "sensor_msgs/msg/JointState"
_VALID, _HAS_SIGMA = 1, 32  # rz_interfaces/msg/WheelLoads state bits
#: The vehicle-stream types, by topic (``/joint_states`` is split only for its suspension joints).
VEHICLE_TYPES = {"/joint_states": _JOINTS, "/vehicle/ground_truth/state": _JOINTS,
                 "/vehicle/ground_truth/normal_reaction": "rz_interfaces/msg/WheelLoads",
                 "/vehicle/normal_reaction": "rz_interfaces/msg/WheelLoads",
                 "/vehicle/peak_friction": "rz_interfaces/msg/WheelFriction",
                 "/vehicle/margins": "rz_interfaces/msg/WheelMargins"}


def is_vehicle_topic(topic: str, type_name: str) -> bool:
    """Whether ``topic`` is a vehicle stream that :func:`corner_rows` splits."""
    return VEHICLE_TYPES.get(topic) == type_name


def corner_rows(topic: str, msg: Any) -> list[tuple[str, str, list[float]]]:
    """The per-corner (topic, type, row) triples of one decoded vehicle-stream message."""
    if topic == "/joint_states":
        names = list(msg.name)
        effort = list(msg.effort)
        out = []
        for i, name in enumerate(names):
            if name.endswith("_suspension") and i < len(msg.position):
                row = [float(msg.position[i])] + ([float(effort[i])] if i < len(effort) else [])
                out.append((f"/{name[:-len('_suspension')]}/suspension/travel", _JOINTS, row))
        return out
    if topic == "/vehicle/ground_truth/state":
        by_corner: dict[str, list[int]] = {}
        for i, name in enumerate(msg.name):
            corner, _, part = str(name).rpartition("_")
            if part in ("sprung", "unsprung", "ground"):
                by_corner.setdefault(corner, []).append(i)
        return [(f"/{c}/ground_truth/state", _JOINTS,
                 [float(msg.position[i]) for i in idx] + [float(msg.velocity[i]) for i in idx]
                 + [float(msg.effort[i]) for i in idx]) for c, idx in by_corner.items()]
    corners = [str(c) for c in msg.corner]
    if topic == "/vehicle/ground_truth/normal_reaction":
        return [(f"/{c}/ground_truth/normal_reaction", _WRENCH, [float(msg.normal_reaction[i])])
                for i, c in enumerate(corners)]
    if topic == "/vehicle/normal_reaction":
        out = []
        for i, c in enumerate(corners):
            state = int(msg.state[i])
            if state & _HAS_SIGMA:
                out.append((f"/{c}/normal_reaction_sigma", _WRENCH, [float(msg.sigma[i])]))
            if state & _VALID:
                out.append((f"/{c}/normal_reaction", _WRENCH, [float(msg.normal_reaction[i])]))
        return out
    if topic == "/vehicle/peak_friction":
        return [(f"/{c}/peak_friction", _VECTOR, [float(msg.minimum[i]), float(msg.mean[i]), float(msg.maximum[i])])
                for i, c in enumerate(corners)]
    if topic == "/vehicle/margins":
        out = []
        for i, c in enumerate(corners):
            if msg.valid[i]:
                out.append((f"/{c}/margins", _VECTOR, [float(msg.bearing_margin[i]), float(msg.traction_margin[i]),
                                                       float(msg.steering_margin[i])]))
                out.append((f"/{c}/limits", _VECTOR, [float(msg.bearing_capacity[i]), float(msg.traction_limit[i]),
                                                      float(msg.steering_limit[i])]))
        return out
    return []


def corner_columns(topic: str, type_name: str, matrix: np.ndarray
                   ) -> list[tuple[str, str, np.ndarray | None, np.ndarray]] | None:
    """:func:`corner_rows` of every message of a vehicle-stream topic at once, from its payloads as a byte matrix (a row
    per message): (per-corner topic, type, the messages that give it a row (a mask; None: all), the rows).

    None unless every message has the first one's encapsulation, frame, names and counts (so the same layout; the
    padding may differ, as rclpy leaves it), the first one decodes, and no per-corner topic comes twice: the caller
    then splits message by message.
    """
    try:
        names, arrays, spans = array_layout(bytes(matrix[0]), type_name)
    except CdrError:
        return None
    fixed = np.zeros(matrix.shape[1], dtype=bool)
    for a, b in [(0, 4), *spans]:
        fixed[a:b] = True
    if not (matrix[:, fixed] == matrix[0, fixed]).all():
        return None
    kinds = ("position", "velocity", "effort") if type_name == _JOINTS else [n for n, _ in WHEEL_ARRAYS[type_name]]
    starts = {kind: at for kind, (at, _) in zip(kinds, arrays, strict=True)}
    counts = {kind: n for kind, (_, n) in zip(kinds, arrays, strict=True)}

    def f8(array: str, i: int) -> np.ndarray:
        return doubles(matrix, starts[array] + 8 * i)[:, 0]

    def u1(array: str, i: int) -> np.ndarray:
        return matrix[:, starts[array] + i]

    out: list[tuple[str, str, np.ndarray | None, np.ndarray]] = []
    if topic == "/joint_states":
        for i, name in enumerate(names):
            if name.endswith("_suspension") and i < counts["position"]:
                columns = [f8("position", i)] + ([f8("effort", i)] if i < counts["effort"] else [])
                corner = name[:-len("_suspension")]
                out.append((f"/{corner}/suspension/travel", _JOINTS, None, np.column_stack(columns)))
    elif topic == "/vehicle/ground_truth/state":
        by_corner: dict[str, list[int]] = {}
        for i, name in enumerate(names):
            corner, _, part = name.rpartition("_")
            if part in ("sprung", "unsprung", "ground"):
                by_corner.setdefault(corner, []).append(i)
        if any(i >= min(counts.values()) for idx in by_corner.values() for i in idx):
            return None  # an array shorter than the names: message by message, which says so
        for corner, idx in by_corner.items():
            columns = [f8(array, i) for array in ("position", "velocity", "effort") for i in idx]
            out.append((f"/{corner}/ground_truth/state", _JOINTS, None, np.column_stack(columns)))
    elif topic == "/vehicle/ground_truth/normal_reaction":
        out = [(f"/{c}/ground_truth/normal_reaction", _WRENCH, None, f8("normal_reaction", i)[:, None])
               for i, c in enumerate(names)]
    elif topic == "/vehicle/normal_reaction":
        for i, c in enumerate(names):
            state = u1("state", i)
            for bit, name, array in ((_HAS_SIGMA, "normal_reaction_sigma", "sigma"),
                                     (_VALID, "normal_reaction", "normal_reaction")):
                if (keep := (state & bit) != 0).any():
                    out.append((f"/{c}/{name}", _WRENCH, keep, f8(array, i)[keep][:, None]))
    elif topic == "/vehicle/peak_friction":
        out = [(f"/{c}/peak_friction", _VECTOR, None,
                np.column_stack([f8(a, i) for a in ("minimum", "mean", "maximum")])) for i, c in enumerate(names)]
    elif topic == "/vehicle/margins":
        for i, c in enumerate(names):
            if (keep := u1("valid", i) != 0).any():
                for name, three in (("margins", ("bearing_margin", "traction_margin", "steering_margin")),
                                    ("limits", ("bearing_capacity", "traction_limit", "steering_limit"))):
                    out.append((f"/{c}/{name}", _VECTOR, keep, np.column_stack([f8(a, i)[keep] for a in three])))
    if len({t for t, *_ in out}) != len(out):
        return None
    return out
