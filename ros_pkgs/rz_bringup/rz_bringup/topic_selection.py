"""Which topics of a bag ``rz analyze`` reads: the graph's names by default, or a user's own.

The analysis needs, per corner, the suspension travel (JointState: position and, for
semi-active and active suspensions, the damper force as effort), and can use the ground-truth
R_z (WrenchStamped, for the error figures) and the peak friction mu_px (Vector3Stamped x, the
monitor's input). :data:`ROLES` names these roles and their topics in the graph
(``/<corner>/suspension/travel``, ...). A vehicle's own bag names them otherwise, and its
JointState may carry several joints: ``rz analyze --corner fl --topic travel=/vehicle/fl/travel
--joint fl_shock`` (:class:`TopicSelection`) says which is which.
"""

from __future__ import annotations

import argparse
import re
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from rz_bag.errors import BagReadError
from rz_model.errors import ParameterError

if TYPE_CHECKING:
    from collections.abc import Iterable, Mapping

    from rz_bag.reader import BagContents

__all__ = ["CORNER", "DEFAULT_CORNER", "ROLES", "TopicSelection", "chosen_topics", "topic_option"]

CORNER = "{corner}"
"""Placeholder for the corner name in the topics and the joint of a :class:`TopicSelection`."""
ROLES: dict[str, tuple[str, str]] = {
    "travel": ("/{corner}/suspension/travel", "sensor_msgs/msg/JointState"),
    "truth": ("/{corner}/ground_truth/normal_reaction", "geometry_msgs/msg/WrenchStamped"),
    "friction": ("/{corner}/peak_friction", "geometry_msgs/msg/Vector3Stamped"),
    "imu": ("/{corner}/unsprung/imu", "sensor_msgs/msg/Imu"),
    "body_imu": ("/{corner}/body/imu", "sensor_msgs/msg/Imu"),
}
"""Each role the analysis reads: its default topic (the graph's, docs/topics.md "Topics") and the type it must have."""
DEFAULT_CORNER = "fl"


@dataclass(frozen=True)
class TopicSelection:
    """Which topics of a bag the analysis reads, for which corners.

    Attributes:
        topics: Role (``travel``, ``truth``, ``friction``, ``imu``, ``body_imu``) -> topic; roles not given keep their
            default (:data:`ROLES`). ``{corner}`` in a name stands for the corner.
        corner: Analyse only this corner. Without it, the corners are those whose travel topic is
            in the bag, if the travel topic has ``{corner}`` in it; else the one corner is ``fl``.
        joint: The JointState entry that holds the travel (``{corner}`` allowed, as the live
            observer's ``joint_name``); None: the scenario's ``joint_name``, else ``<corner>_suspension``,
            as the live observer.
    """

    topics: Mapping[str, str] = field(default_factory=dict)
    corner: str | None = None
    joint: str | None = None

    def __post_init__(self) -> None:
        for role, name in self.topics.items():
            if role not in ROLES:
                raise ParameterError("topic role", role[:40], f"one of {', '.join(ROLES)}")
            if not name.startswith("/") or "{" in name.replace(CORNER, "") or "}" in name.replace(CORNER, ""):
                raise ParameterError(f"{role} topic", name[:200], f"an absolute topic name; '{CORNER}' "
                                     "stands for the corner")
        if self.corner is not None and not re.fullmatch(r"[A-Za-z0-9_]+", self.corner):
            raise ParameterError("corner", self.corner[:40], "a name of letters, digits and _")

    def topic(self, role: str, corner: str) -> str:
        """The topic of ``role`` for ``corner``."""
        return self.topics.get(role, ROLES[role][0]).replace(CORNER, corner)

    def joint_of(self, corner: str) -> str | None:
        """The JointState entry to read for ``corner`` (None: not chosen; the observer's default applies)."""
        return None if self.joint is None else self.joint.replace(CORNER, corner)

    def corners(self, names: Iterable[str]) -> list[str]:
        """The corners to analyse in a bag with topics ``names``."""
        if self.corner is not None:
            return [self.corner]
        travel = self.topics.get("travel", ROLES["travel"][0])
        if CORNER not in travel:
            return [DEFAULT_CORNER]
        first, *rest = (re.escape(part) for part in travel.split(CORNER))
        pattern = re.compile(first + "".join(("(?P<corner>[^/]+)" if i == 0 else "(?P=corner)") + part
                                             for i, part in enumerate(rest)))
        return sorted({m["corner"] for n in names if (m := pattern.fullmatch(n))})

    def explicit(self) -> bool:
        """Whether the corner was chosen, not found: then its travel topic must be in the bag."""
        return self.corner is not None or CORNER not in self.topics.get("travel", ROLES["travel"][0])


def chosen_topics(contents: BagContents, selection: TopicSelection) -> dict[str, dict[str, str]]:
    """Per corner, role -> topic, for the topics in the bag; checks names and types.

    Raises:
        BagReadError: A chosen corner has no travel topic, or a chosen topic has the wrong type.
    """
    types = {t.name: t.type for t in contents.info.topics}
    chosen: dict[str, dict[str, str]] = {}
    for corner in selection.corners(types):
        chosen[corner] = {}
        for role, (_, expected) in ROLES.items():
            name = selection.topic(role, corner)
            if name not in types:
                if role == "travel" and selection.explicit():
                    raise BagReadError(f"bag {contents.directory} has no topic {name} (travel of corner {corner}); "
                                       f"it has {', '.join(sorted(types)[:30]) or 'none'}")
                continue
            if types[name] != expected:
                raise BagReadError(f"topic {name} ({role}) is {types[name][:80]}; a {role} topic must be {expected}")
            chosen[corner][role] = name
    return chosen


def topic_option(text: str) -> tuple[str, str]:
    """Parse ``ROLE=TOPIC`` (the ``--topic`` option of ``rz analyze``)."""
    role, sep, name = text.partition("=")
    if not sep or role.strip() not in ROLES or not name.strip():
        raise argparse.ArgumentTypeError(f"must be ROLE=TOPIC with ROLE one of {', '.join(ROLES)}, got {text!r}")
    return role.strip(), name.strip()
