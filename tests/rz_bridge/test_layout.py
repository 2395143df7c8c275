"""The shipped Foxglove layout: valid JSON whose every plotted path names a graph topic and a
numeric field of that topic's message type, with one tab per corner and a Diagnostics panel."""

from __future__ import annotations

import importlib
import json
from pathlib import Path
from typing import Any

import pytest

pytestmark = pytest.mark.offline

LAYOUT = Path(__file__).resolve().parents[2] / "ros_pkgs" / "rz_bridge" / "layouts" / "rz_corners.json"
CORNERS = ("fl", "fr", "rl", "rr")
TYPES = {  # the graph's topics (docs/topics.md "Topics")
    "normal_reaction": "geometry_msgs/WrenchStamped", "ground_truth/normal_reaction": "geometry_msgs/WrenchStamped",
    "limits": "geometry_msgs/Vector3Stamped", "margins": "geometry_msgs/Vector3Stamped",
    "peak_friction": "geometry_msgs/Vector3Stamped",
}


def _field_type(type_name: str, path: list[str]) -> str:
    package, name = type_name.split("/")
    cls: Any = getattr(importlib.import_module(f"{package}.msg"), name)
    for i, field in enumerate(path):
        fields = cls.get_fields_and_field_types()
        assert field in fields, f"{type_name} has no field {'.'.join(path[: i + 1])}"
        kind = fields[field]
        if "/" not in kind:
            return str(kind)
        package, name = kind.split("/")
        cls = getattr(importlib.import_module(f"{package}.msg"), name)
    return "message"


def test_every_plotted_path_is_a_numeric_field_of_a_graph_topic() -> None:
    layout = json.loads(LAYOUT.read_text())
    panels = layout["configById"]
    plotted = [p["value"] for pid, cfg in panels.items() if pid.startswith("Plot!") for p in cfg["paths"]]
    assert len(plotted) >= 4 * 12
    for value in plotted:
        topic, *field = value.split(".")
        corner, _, relative = topic.lstrip("/").partition("/")
        assert corner in CORNERS and relative in TYPES, value
        assert _field_type(TYPES[relative], field) == "double", value


def test_each_corner_has_its_tab_with_rz_limits_margins_mu_and_diagnostics() -> None:
    layout = json.loads(LAYOUT.read_text())
    panels = layout["configById"]
    tabs = panels[layout["layout"]]["tabs"]
    assert [t["title"] for t in tabs] == list(CORNERS)
    for tab in tabs:
        c = tab["title"]
        ids: list[str] = []
        stack = [tab["layout"]]
        while stack:
            node = stack.pop()
            if isinstance(node, str):
                ids.append(node)
            else:
                stack += [node["first"], node["second"]]
        paths = {p["value"] for i in ids if i.startswith("Plot!") for p in panels[i]["paths"]}
        assert {f"/{c}/normal_reaction.wrench.force.z", f"/{c}/ground_truth/normal_reaction.wrench.force.z",
                f"/{c}/limits.vector.x", f"/{c}/limits.vector.y", f"/{c}/limits.vector.z",
                f"/{c}/margins.vector.x", f"/{c}/margins.vector.y", f"/{c}/margins.vector.z",
                f"/{c}/peak_friction.vector.y"} <= paths
        diagnostics = [panels[i] for i in ids if i.startswith("DiagnosticSummary!")]
        assert diagnostics == [{"topicToRender": "/diagnostics", "minLevel": 0, "pinnedIds": [],
                                "hardwareIdFilter": c, "sortByLevel": True}]


VEHICLE_LAYOUT = LAYOUT.with_name("rz_vehicle.json")
VEHICLE_TYPES = {"/vehicle/normal_reaction": "rz_interfaces/WheelLoads",
                 "/vehicle/ground_truth/normal_reaction": "rz_interfaces/WheelLoads",
                 "/vehicle/margins": "rz_interfaces/WheelMargins",
                 "/vehicle/peak_friction": "rz_interfaces/WheelFriction"}


def test_the_vehicle_layout_plots_the_same_panels_from_the_vehicle_streams() -> None:
    """rz_vehicle.json: the corner layout's panels, each path an element of a float64 array of a vehicle
    topic, at the corner's index in the graph's corner order (fl, fr, rl, rr)."""
    corner_layout, layout = json.loads(LAYOUT.read_text()), json.loads(VEHICLE_LAYOUT.read_text())
    assert set(layout["configById"]) == set(corner_layout["configById"])
    assert layout["layout"] == corner_layout["layout"]
    for pid, cfg in layout["configById"].items():
        if not pid.startswith("Plot!"):
            continue
        corner = pid.rsplit("_", 1)[1]
        for path in cfg["paths"]:
            topic, _, rest = path["value"].partition(".")
            field, _, index = rest.partition("[")
            assert topic in VEHICLE_TYPES and index == f"{CORNERS.index(corner)}]", path["value"]
            assert _field_type(VEHICLE_TYPES[topic], [field]) == "sequence<double>", path["value"]
