"""ROS parameters declared from the model's validated dataclasses.

Each dataclass field becomes a parameter ``<group>.<field>`` with a
``ParameterDescriptor`` giving its description, unit and allowed range (a
``FloatingPointRange`` that rclpy enforces; open ends and cross-field rules are
checked by the dataclass itself).  Values are read back by building the
dataclass, so a bad value fails with the model's message, naming the
parameter, the value and the allowed range.  At runtime, a change is accepted
only if the rebuilt parameter set validates; otherwise it is rejected with that
reason and the old value stays.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable, Iterable, Mapping
from enum import Enum
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.exceptions import (
    InvalidParameterTypeException,
    InvalidParameterValueException,
    ParameterUninitializedException,
)
from rclpy.node import Node
from rclpy.parameter import Parameter

from rz_model.config import GROUPS
from rz_model.errors import ModelError, ParameterError
from rz_model.monitoring.load_balance import CORNERS
from rz_model.parameters.params import Range
from rz_model.physics.dynamics import RATE_RANGE
from rz_model.physics.scenario import Scenario
from rz_model.soil.soils import soil_by_name

__all__ = ["declare_corner_overrides", "declare_corners", "declare_dataclass", "declare_scenario",
           "declare_settings", "declare_value",
           "read_parameters", "watch_parameters"]


def _plain(value: Any) -> Any:
    return value.value if isinstance(value, Enum) else value


def _declare(node: Node, name: str, value: Any, description: str, rng: Range | None = None,
             read_only: bool = False) -> None:
    descriptor = ParameterDescriptor(description=description, dynamic_typing=True, read_only=read_only)
    if rng is not None and isinstance(value, float) and math.isfinite(rng.low) and math.isfinite(rng.high):
        descriptor.floating_point_range = [FloatingPointRange(from_value=rng.low, to_value=rng.high, step=0.0)]
    try:
        declared = node.declare_parameter(name, value, descriptor).value
    except (InvalidParameterValueException, InvalidParameterTypeException) as exc:
        raise ParameterError(name, _override_of(exc), str(rng) if rng is not None else "a valid value") from None
    if rng is not None and not isinstance(declared, bool) and isinstance(declared, (int, float)) \
            and not rng.contains(float(declared)):
        raise ParameterError(name, declared, str(rng))


def _override_of(exc: Exception) -> object:
    # rclpy only carries the rejected value inside its message text.
    found = re.search(r"value \((.*)\) for parameter|to '(.*)' of type", str(exc))
    text = next((g for g in found.groups() if g is not None), "?") if found else "?"
    try:
        return float(text)
    except ValueError:
        return text


def declare_value(node: Node, name: str, default: Any, description: str,
                  value_range: tuple[float, float] | None = None, read_only: bool = True) -> Any:
    """Declare one plain parameter and return its value; rclpy enforces ``value_range`` (an integer range for an
    integer default, a floating-point one otherwise) and refuses a value outside it with the parameter's name.

    ``default`` may be a ``Parameter.Type`` for a parameter that has no default (it then reads as None if unset).
    """
    descriptor = ParameterDescriptor(description=description, read_only=read_only)
    if value_range is not None:
        low, high = value_range
        if isinstance(default, int) and not isinstance(default, bool):
            descriptor.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=1)]
        else:
            descriptor.floating_point_range = [
                FloatingPointRange(from_value=float(low), to_value=float(high), step=0.0)]
    return node.declare_parameter(name, default, descriptor).value


def declare_corners(node: Node, description: str) -> list[str]:
    """Declare a vehicle-level node's ``corners`` (read-only; by default the four of
    :data:`rz_model.monitoring.load_balance.CORNERS`) and return them.

    Raises:
        ParameterError: The list is empty or names a corner twice.
    """
    corners = [str(c) for c in declare_value(node, "corners", list(CORNERS), description)]
    if not corners or len(set(corners)) != len(corners):
        raise ParameterError("corners", corners, "distinct corner names, at least one")
    return corners


def declare_settings(node: Node, settings: Iterable[tuple[str, Any, str, Range | None]],
                     read_only: bool = False) -> None:
    """Declare a node's own parameters: ``(name, default, description, allowed range or None)``."""
    for name, value, description, rng in settings:
        _declare(node, name, value, description + (f", {rng}" if rng else ""), rng, read_only)


def declare_dataclass(node: Node, instance: Any, prefix: str, skip: Iterable[str] = (),
                      read_only: bool = False) -> None:
    """Declare one parameter per field of ``instance`` under ``prefix``, defaulting to its values."""
    skipped = set(skip)
    for f in dataclasses.fields(instance):
        if f.name in skipped:
            continue
        value = _plain(getattr(instance, f.name))
        doc = f.metadata.get("doc", f.name)
        unit = f.metadata.get("unit", "")
        rng = f.metadata.get("range")
        description = f"{doc}" + (f" [{unit}]" if unit else "") + (f", {rng}" if rng else "")
        _declare(node, f"{prefix}.{f.name}", value, description, rng, read_only)


def declare_corner_overrides(node: Node, corners: Iterable[str], groups: Iterable[str],
                             read_only: bool = False) -> None:
    """Declare ``<corner>.<group>.<field>`` for a vehicle-level node, unset: where given, it replaces the shared value.

    Unset parameters read as None (:func:`read_parameters`), which
    :func:`rz_model.config.corner_values` skips; a given one is validated with its corner's group.
    """
    for corner in corners:
        for group in groups:
            for f in dataclasses.fields(GROUPS[group]):
                descriptor = ParameterDescriptor(
                    description=f"{corner} only: replaces {group}.{f.name} ({f.metadata.get('doc', f.name)})",
                    dynamic_typing=True, read_only=read_only)
                node.declare_parameter(f"{corner}.{group}.{f.name}", None, descriptor)


def declare_scenario(node: Node, groups: Iterable[str] = tuple(GROUPS), base: Scenario | None = None,
                     read_only: bool = False) -> None:
    """Declare the scenario groups a node needs, plus ``speed`` and ``rate_hz``.

    ``soil.name`` is declared first, and the other ``soil.*`` parameters default
    to that library soil, so ``-p soil.name:=dry_sand`` selects the whole soil.
    """
    base = Scenario() if base is None else base
    for group in groups:
        instance = getattr(base, group)
        if group == "soil":
            _declare(node, "soil.name", instance.name, "soil from the library (snake_case name)", None, read_only)
            instance = soil_by_name(str(node.get_parameter("soil.name").value))
            declare_dataclass(node, instance, "soil", skip=("name",), read_only=read_only)
        else:
            declare_dataclass(node, instance, group, read_only=read_only)
    _declare(node, "speed", base.speed, "vehicle speed [m/s], in (0, 60]", Range(0.0, 60.0, low_open=True), read_only)
    _declare(node, "rate_hz", base.rate_hz, f"sample rate [Hz], {RATE_RANGE}", RATE_RANGE, read_only)


def read_parameters(node: Node, names: Iterable[str] | None = None) -> dict[str, Any]:
    """Current values of the node's parameters (all, or ``names``)."""
    chosen = names if names is not None else list(node._parameters)
    values = {}
    for name in chosen:
        try:
            values[name] = node.get_parameter(name).value
        except ParameterUninitializedException:  # declared by type only, not set: absent
            values[name] = None
    return values


def watch_parameters(node: Node, rebuild: Callable[[Mapping[str, Any]], Any], apply: Callable[[Any], None]) -> None:
    """Validate runtime changes by rebuilding; apply the rebuilt object once accepted.

    Args:
        node: The node.
        rebuild: Builds the node's configuration from all current values with the
            change applied; raises :class:`~rz_model.errors.ModelError` if invalid.
        apply: Called with the rebuilt configuration after the change is in force.
    """
    pending: dict[str, Any] = {}

    def validate(params: list[Parameter]) -> SetParametersResult:
        values = read_parameters(node)
        changed = {p.name: p.value for p in params}
        if "soil.name" in changed and changed["soil.name"] != values.get("soil.name"):
            try:
                soil = soil_by_name(str(changed["soil.name"]))
            except ParameterError as err:
                return SetParametersResult(successful=False, reason=str(err))
            for f in dataclasses.fields(soil):
                if f.name != "name" and f"soil.{f.name}" not in changed:
                    changed[f"soil.{f.name}"] = getattr(soil, f.name)
        values.update(changed)
        try:
            pending["config"] = rebuild(values)
            pending["soil"] = {k: v for k, v in changed.items() if k.startswith("soil.") and k not in
                               {p.name for p in params}}
        except (ModelError, ValueError, TypeError) as err:
            return SetParametersResult(successful=False, reason=str(err))
        return SetParametersResult(successful=True)

    def applied(params: list[Parameter]) -> None:
        follow = pending.pop("soil", {})
        if follow:  # a new soil name brings its values along
            node.set_parameters([Parameter(k, value=v) for k, v in follow.items()])
            return
        if "config" in pending:
            apply(pending.pop("config"))

    node.add_on_set_parameters_callback(validate)
    node.add_post_set_parameters_callback(applied)
