"""Parameters from ROS 2 ``ros__parameters`` YAML files, as ``--params-file`` takes them.

A file maps node names (or the ``/**`` wildcard) to ``ros__parameters``; nested
maps become dotted names, as rclpy declares them::

    /**:
      ros__parameters:
        soil:
          name: dry_sand
        suspension:
          mode: active
        speed: 11.111

The groups ``corner``, ``tire``, ``suspension``, ``soil``, ``traction`` and
``terrain`` fill the dataclasses of the same name; ``soil.name`` picks a soil
from the library and the other ``soil.*`` keys override its values.  Keys
outside these groups belong to the nodes and are passed through.

Files are read as rcl reads them (:mod:`rz_model.parameters.param_yaml`): ``5e-05`` is a number, as
it is to the nodes.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, TypeVar

from rz_model.errors import ParameterError
from rz_model.parameters.param_yaml import load_parameter_yaml
from rz_model.parameters.params import CornerParams, SoilParams, SuspensionParams, TireParams, TractionParams
from rz_model.physics.scenario import Scenario
from rz_model.physics.terrain import TerrainParams
from rz_model.soil.soils import soil_by_name

__all__ = ["CORNER_OVERRIDES", "GROUPS", "build_for_corner", "build_group", "corner_values", "flatten",
           "load_parameters", "nest", "parameter_sections", "parse_parameters", "scenario_from_parameters",
           "scenario_to_parameters"]

GROUPS: dict[str, type] = {
    "corner": CornerParams,
    "tire": TireParams,
    "suspension": SuspensionParams,
    "soil": SoilParams,
    "traction": TractionParams,
    "terrain": TerrainParams,
}
_SCALARS = ("speed", "rate_hz")
T = TypeVar("T")
G = TypeVar("G")  # a parameter group's dataclass
#: The groups a vehicle-level node takes per corner: ``<corner>.<group>.<field>`` over the shared ``<group>.<field>``.
CORNER_OVERRIDES: tuple[str, ...] = ("corner", "suspension")


def flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Turn nested maps into dotted names: ``{"soil": {"n": 1}}`` -> ``{"soil.n": 1}``."""
    out: dict[str, Any] = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten(value, name + "."))
        else:
            out[name] = value
    return out


def nest(flat: Mapping[str, Any]) -> dict[str, Any]:
    """The inverse of :func:`flatten`: ``{"soil.n": 1}`` -> ``{"soil": {"n": 1}}``."""
    tree: dict[str, Any] = {}
    for name, value in flat.items():
        node = tree
        *parents, leaf = name.split(".")
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = value
    return tree


def load_parameters(path: str | Path, node_name: str | None = None, corner: str | None = None) -> dict[str, Any]:
    """Read a ``ros__parameters`` file and return the dotted parameters that apply to ``node_name``.

    Wildcard sections (``/**``) apply first; with ``corner``, a corner's section (``/<corner>/**``,
    as a vehicle's file has, see ``rz check-params``) next; a section naming the node (with or
    without a leading slash or namespace) overrides them, as in rcl.

    Raises:
        ParameterError: If the file is not a ROS 2 parameter file.
    """
    return parse_parameters(Path(path).read_text(encoding="utf-8"), str(path), node_name, corner)


def parameter_sections(text: str, source: str, name: str = "params_file") -> dict[str, dict[str, Any]]:
    """Every section of a ``ros__parameters`` file, by its key, as dotted parameters (rcl's number rules).

    Args:
        text: The file's text.
        source: Names the file in errors.
        name: The option or parameter the file came through, named in errors.

    Raises:
        ParameterError: If the text is not a YAML map of sections, or a section has no ``ros__parameters``.
    """
    doc = load_parameter_yaml(text, source)
    if not isinstance(doc, Mapping):
        raise ParameterError(name, source, "a YAML map of node names to ros__parameters")
    sections: dict[str, dict[str, Any]] = {}
    for section, body in doc.items():
        if not isinstance(body, Mapping) or "ros__parameters" not in body:
            raise ParameterError(name, f"{source}: section {section!r}", "a map with a ros__parameters key")
        sections[str(section)] = flatten(body["ros__parameters"] or {})
    return sections


def parse_parameters(text: str, source: str, node_name: str | None = None,
                     corner: str | None = None) -> dict[str, Any]:
    """:func:`load_parameters` for a file's text (``source`` names it in errors).

    Raises:
        ParameterError: If the text is not a ROS 2 parameter file.
    """
    merged: dict[str, Any] = {}
    of_corner: dict[str, Any] = {}
    specific: dict[str, Any] = {}
    for name, params in parameter_sections(text, source).items():
        if name in ("/**", "**"):
            merged.update(params)
        elif corner is not None and name.lstrip("/") == f"{corner}/**":
            of_corner.update(params)
        elif node_name is not None and name.lstrip("/").split("/")[-1] == node_name:
            specific.update(params)
    merged.update(of_corner)
    merged.update(specific)
    return merged


def _build(cls: type, prefix: str, values: Mapping[str, Any], base: Any = None) -> Any:
    known = {f.name for f in dataclasses.fields(cls)}
    fields = {}
    for key, value in values.items():
        if key not in known:
            raise ParameterError(f"{prefix}.{key}", value, "a known parameter: " + ", ".join(sorted(known)))
        fields[key] = value
    return dataclasses.replace(base, **fields) if base is not None else cls(**fields)


def scenario_from_parameters(params: Mapping[str, Any], base: Scenario | None = None) -> Scenario:
    """Build a :class:`Scenario` from dotted parameters, starting from ``base`` (default: the paper's)."""
    base = Scenario() if base is None else base
    grouped: dict[str, dict[str, Any]] = {g: {} for g in GROUPS}
    scalars: dict[str, Any] = {}
    for name, value in params.items():
        group, _, field = name.partition(".")
        if group in GROUPS and field:
            grouped[group][field] = value
        elif name in _SCALARS:
            scalars[name] = value
    soil_values = dict(grouped["soil"])
    soil_base = base.soil
    if "name" in soil_values:
        soil_base = soil_by_name(str(soil_values.pop("name")))
    replaced = {g: _build(GROUPS[g], g, v, getattr(base, g) if g != "soil" else soil_base)
                for g, v in grouped.items() if v or g == "soil"}
    for name, value in scalars.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(name, value, "a number")
        replaced[name] = float(value)
    return dataclasses.replace(base, **replaced)


def scenario_to_parameters(scenario: Scenario) -> dict[str, Any]:
    """The dotted parameters that rebuild ``scenario`` (enums as their string values)."""
    out: dict[str, Any] = {}
    for group in GROUPS:
        for f in dataclasses.fields(getattr(scenario, group)):
            value = getattr(getattr(scenario, group), f.name)
            out[f"{group}.{f.name}"] = value.value if hasattr(value, "value") else value
    out["speed"] = scenario.speed
    out["rate_hz"] = scenario.rate_hz
    return out


def build_group(cls: type[G], prefix: str, values: Mapping[str, Any], others: tuple[str, ...] = ()) -> G:
    """The dataclass ``cls`` from the dotted parameters under ``prefix``; a field not given keeps its default.

    Strict: every key under ``prefix`` must be a field of ``cls`` or one of ``others`` (keys of the
    group that the caller reads itself, such as ``lockstep.upstream``), so a misspelt parameter is
    refused with its name and the keys allowed, never silently left at its default. Each value is
    then checked by ``cls`` itself (its range and cross-field rules).

    Raises:
        ParameterError: An unknown key, or a value out of its range.
        TypeError: ``cls`` is not a dataclass.
    """
    if not dataclasses.is_dataclass(cls):
        raise TypeError(f"build_group needs a dataclass, got {cls!r}")
    names = [f.name for f in dataclasses.fields(cls)]
    head = f"{prefix}."
    for key, value in values.items():
        if key.startswith(head) and key[len(head):] not in names and key[len(head):] not in others:
            raise ParameterError(key, value, f"one of the {prefix} parameters ({', '.join(sorted([*names, *others]))})")
    fields = {name: values[head + name] for name in names if head + name in values}
    return cls(**fields)


def corner_values(values: Mapping[str, Any], corner: str, groups: tuple[str, ...] = CORNER_OVERRIDES
                  ) -> dict[str, Any]:
    """One corner's parameters from a vehicle node's: ``<corner>.<group>.<field>`` where set (not None), else shared.

    A vehicle's corners differ (front and rear masses, an active rear axle): a node serving them
    all takes the shared ``corner.sprung_mass`` and, for ``rl``, ``rl.corner.sprung_mass`` in its place.
    """
    out = dict(values)
    prefix = f"{corner}."
    for name, value in values.items():
        if value is not None and name.startswith(prefix) and name[len(prefix):].partition(".")[0] in groups:
            out[name[len(prefix):]] = value
    return out


def build_for_corner(values: Mapping[str, Any], corner: str, build: Callable[[dict[str, Any]], T]) -> T:
    """``build(corner_values(values, corner))``; a refused override is named as given (``rl.corner.sprung_mass``)."""
    try:
        return build(corner_values(values, corner))
    except ParameterError as err:
        if values.get(f"{corner}.{err.name}") is not None:
            raise ParameterError(f"{corner}.{err.name}", err.value, err.allowed) from None
        raise
