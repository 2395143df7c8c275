"""Topic names, relative to the corner's namespace (``/<corner>/...``)."""

from __future__ import annotations

__all__ = [
    "BODY_IMU", "CLOCK", "DIAGNOSTICS", "FRICTION", "JOINT_STATES",
    "LIMITS", "MARGINS", "NORMAL_REACTION", "NORMAL_REACTION_SIGMA", "TRAVEL",
    "TRUE_NORMAL_REACTION", "TRUE_STATE", "UNSPRUNG_IMU", "corner_from_namespace",
]

TRAVEL = "suspension/travel"
TRUE_NORMAL_REACTION = "ground_truth/normal_reaction"
TRUE_STATE = "ground_truth/state"
UNSPRUNG_IMU = "unsprung/imu"
BODY_IMU = "body/imu"
FRICTION = "peak_friction"
NORMAL_REACTION = "normal_reaction"
NORMAL_REACTION_SIGMA = "normal_reaction_sigma"
MARGINS = "margins"
LIMITS = "limits"
DIAGNOSTICS = "/diagnostics"
#: A vehicle's joint states, every joint in one JointState (ros2_control's joint_state_broadcaster).
JOINT_STATES = "/joint_states"
CLOCK = "/clock"


def corner_from_namespace(namespace: str, default: str = "fl") -> str:
    """The corner name is the last namespace component (``/fl`` -> ``fl``)."""
    parts = [p for p in namespace.split("/") if p]
    return parts[-1] if parts else default
