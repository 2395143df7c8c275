"""A vehicle's parameter file: the shared ``/**`` section and one ``/<corner>/**`` section per corner.

``rz vehicle``, ``vehicle.launch.yaml`` and ``rz check-params`` read the same file::

    /**:                       # every corner
      ros__parameters:
        rate_hz: 500.0
        corner: {sprung_mass: 420.0, ...}
    /rl/**:                    # this corner only; overrides /**
      ros__parameters:
        travel_topic: /vehicle/rear_left/travel
        joint_name: rear_left_shock

rcl applies the sections to a node in the order they are written, so ``/**`` comes first.
:func:`check_corner` validates one corner with the rules the nodes apply (the file read as rcl
reads it, then the observer's and the monitor's pipelines built from it), and also refuses a
misspelt name inside a parameter group, which a node would silently leave at its default.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from rclpy.exceptions import InvalidTopicNameException
from rclpy.validate_topic_name import validate_topic_name

from rz_bringup.node_parameters import declared_parameters
from rz_model.config import GROUPS, build_group, parameter_sections, scenario_from_parameters, scenario_to_parameters
from rz_model.errors import ParameterError
from rz_model.estimation.fusion import FusionParams
from rz_model.estimation.input_guard import InputLimits
from rz_model.estimation.observer import EstimatorParams
from rz_model.monitoring.alarms import AlarmParams
from rz_model.monitoring.load_balance import CORNERS, BalanceParams
from rz_model.physics.dynamics import RATE_RANGE
from rz_model.physics.scenario import Scenario
from rz_model.pipelines.monitor_pipeline import PEAK_FRICTION_RANGE, MonitorPipeline
from rz_model.pipelines.observer_pipeline import ObserverPipeline

__all__ = ["CORNERS", "check_corner", "corner_section", "corner_values", "corners_of", "placeholders",
           "read_vehicle_file", "travel_topic"]

_SHARED = ("/**", "**")
_NODE_GROUPS: dict[str, type] = {**GROUPS, "alarm": AlarmParams, "estimator": EstimatorParams, "input": InputLimits,
                                 "balance": BalanceParams, "fusion": FusionParams}


def corner_section(corner: str) -> str:
    """The file section of one corner: ``/fl/**``."""
    return f"/{corner}/**"


def read_vehicle_file(path: Path) -> dict[str, dict[str, Any]]:
    """The file's sections, each as dotted parameters: ``{"/**": {...}, "/fl/**": {...}}``.

    Raises:
        ParameterError: The file is unreadable, not a ROS 2 parameter file, or has a section
            other than ``/**`` and ``/<corner>/**``.
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as err:
        raise ParameterError("params_file", str(path), f"a readable file ({err.strerror or err})") from None
    allowed = ("/**", *(corner_section(c) for c in CORNERS))
    sections: dict[str, dict[str, Any]] = {}
    for name, section in parameter_sections(text, str(path)).items():
        key = "/**" if name in _SHARED else name
        if key not in allowed:
            raise ParameterError(f"{path}: section", name, f"one of {', '.join(allowed)}")
        sections[key] = section
    return sections


def corner_values(sections: Mapping[str, Mapping[str, Any]], corner: str) -> dict[str, Any]:
    """The dotted parameters a node of ``corner`` gets: ``/**``, then ``/<corner>/**`` over it."""
    return {**sections.get("/**", {}), **sections.get(corner_section(corner), {})}


def travel_topic(values: Mapping[str, Any], corner: str) -> str:
    """The absolute travel topic the observer of ``corner`` subscribes to (``travel_topic``, relative to ``/<corner>``).

    Raises:
        ParameterError: ``travel_topic`` is not a ROS topic name, or uses ``~``.
    """
    topic = str(values.get("travel_topic", "suspension/travel"))
    try:
        validate_topic_name(topic)
    except InvalidTopicNameException:
        raise ParameterError("travel_topic", topic, "a ROS topic name, absolute or relative to /<corner>") from None
    if topic.startswith("~"):
        raise ParameterError("travel_topic", topic, "a topic name without '~', absolute or relative to /<corner>")
    return topic if topic.startswith("/") else f"/{corner}/{topic}"


def _check_names(values: Mapping[str, Any]) -> None:
    """Every name must be one that a corner node declares: a node would silently ignore a misspelt one."""
    declared = declared_parameters()
    for name, value in values.items():
        group, _, field = name.partition(".")
        cls = _NODE_GROUPS.get(group)
        if cls is not None and field:
            known = sorted(f.name for f in dataclasses.fields(cls))
            if field not in known:
                raise ParameterError(name, value, f"a known parameter of {group}: {', '.join(known)}")
        if name not in declared:
            top = sorted({n.partition(".")[0] for n in declared if n != "start_type_description_service"})
            raise ParameterError(name, value, "a parameter of the observer, monitor or load balance (no node reads "
                                 f"it); names and groups: {', '.join(top)}")


def check_corner(values: Mapping[str, Any], corner: str) -> Scenario:
    """Validate one corner's parameters as its observer and monitor do; return its scenario.

    Raises:
        ParameterError: A value breaks a rule, named with the value and what is allowed.
    """
    _check_names(values)
    # The ranges the nodes declare for their own settings (rz_ros.parameters, the monitor node).
    for name, rng, default in (("rate_hz", RATE_RANGE, 1000.0), ("peak_friction_default", PEAK_FRICTION_RANGE, 0.0)):
        value = values.get(name, default)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not rng.contains(float(value)):
            raise ParameterError(name, value, str(rng))
    scenario = scenario_from_parameters(values)
    full = {**values, **scenario_to_parameters(scenario)}  # every parameter, its default where not given
    joint = values.get("joint_name", f"{corner}_suspension")
    if not isinstance(joint, str) or not joint:
        raise ParameterError("joint_name", joint, "a non-empty string: the JointState entry carrying the travel")
    travel_topic(values, corner)
    ObserverPipeline.from_parameters(full, joint)
    MonitorPipeline.from_parameters(full)
    build_group(BalanceParams, "balance", values)  # the load balance's own rules (it reads /**)
    return scenario


def corners_of(text: str, option: str = "--corners") -> tuple[str, ...]:
    """``fl,fr`` -> ``("fl", "fr")``; refuses an unknown or repeated corner."""
    corners = tuple(c.strip() for c in text.split(",") if c.strip())
    if not corners or any(c not in CORNERS for c in corners) or len(set(corners)) != len(corners):
        raise ParameterError(option, text, "a comma-separated subset of fl,fr,rl,rr, each once")
    return corners


def placeholders(template: str | None, corners: Iterable[str]) -> dict[str, str]:
    """``{corner}`` in an option, filled in per corner; an empty dict when the option is not given."""
    if template is None:
        return {}
    return {c: template.replace("{corner}", c) for c in corners}
