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

__all__ = ["VEHICLE_TYPES", "corner_rows", "is_vehicle_topic"]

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
