"""What a consumer of /diagnostics relies on, checked on fresh two-corner graphs read back with rosbags.

* The shipped aggregator configurations parse (``diagnostic_aggregator.yaml`` for the per-corner
  streams, ``diagnostic_aggregator_vehicle.yaml`` for the vehicle streams), and every status each
  graph publishes lands in exactly one of its configuration's analyzers, in its own corner's group. The matcher follows
  diagnostic_aggregator's documented GenericAnalyzer rules (``regex``: whole-name regular
  expression; ``expected`` and ``name``: exact name; ``startswith`` and ``find_and_remove_prefix``:
  name prefix; ``contains``: substring; a string or a list of strings each); it is not the
  aggregator's code, which is C++ and not installed here.
* Every value of every status is a bare number (PlotJuggler and Foxglove plot only those): it
  parses as a finite float, and its key carries its unit in brackets unless it is a count.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any, NamedTuple

import pytest
import yaml
from graph_helpers import COMPOSED, lockstep_graph
from rosbags.highlevel import AnyReader

from rz_bringup.packages import find_package_share

CONFIGS = Path(__file__).resolve().parents[2] / "ros_pkgs" / "rz_bringup" / "config"
CONFIG = {"corner": CONFIGS / "diagnostic_aggregator.yaml", "vehicle": CONFIGS / "diagnostic_aggregator_vehicle.yaml"}
MATCHERS = ("regex", "expected", "name", "startswith", "find_and_remove_prefix", "contains")
UNIT_KEY = re.compile(r"^\S.* \[[^\]]+\]$")  # "<quantity> [<unit>]"

pytestmark = pytest.mark.graph


class Status(NamedTuple):
    name: str
    hardware_id: str
    level: int
    values: tuple[tuple[str, str], ...]


class Leaf(NamedTuple):
    path: str  # "rz/fl/bearing": the analyzer's place in the aggregated tree
    rules: dict[str, list[str]]


def _strings(value: Any) -> list[str]:
    return [value] if isinstance(value, str) else [str(v) for v in value]


def _leaves(entries: dict[str, Any], base: str) -> Iterator[Leaf]:
    for key, entry in entries.items():
        if not isinstance(entry, dict):
            continue  # the group's own path, and other scalars
        assert "type" in entry and "path" in entry, f"{base}/{key} needs a type and a path"
        here = f"{base}/{entry['path']}"
        if entry["type"] == "diagnostic_aggregator/AnalyzerGroup":
            yield from _leaves(entry["analyzers"], here)
        else:
            assert entry["type"] == "diagnostic_aggregator/GenericAnalyzer", entry["type"]
            rules = {m: _strings(entry[m]) for m in MATCHERS if m in entry}
            assert rules, f"{here} has no way of matching a status"
            yield Leaf(here, rules)


def matches(leaf: Leaf, name: str) -> bool:
    """GenericAnalyzer::match as documented: any rule of any kind that fits the status name."""
    r = leaf.rules
    return (any(re.fullmatch(p, name) for p in r.get("regex", []))
            or name in r.get("expected", []) or name in r.get("name", [])
            or any(name.startswith(p) for p in r.get("startswith", []) + r.get("find_and_remove_prefix", []))
            or any(p in name for p in r.get("contains", [])))


@pytest.fixture(scope="module", params=["corner", "vehicle"])
def streams(request: pytest.FixtureRequest) -> str:
    return str(request.param)


def _config_leaves(streams: str) -> list[Leaf]:
    doc = yaml.safe_load(CONFIG[streams].read_text(encoding="utf-8"))
    params = doc["analyzers"]["ros__parameters"]  # the aggregator node is named "analyzers"
    assert (find_package_share("rz_bringup") / "config" / CONFIG[streams].name).is_file(), "not installed"
    return list(_leaves(params, str(params["path"])))


@pytest.fixture(scope="module")
def leaves(streams: str) -> list[Leaf]:
    return _config_leaves(streams)


@pytest.fixture(scope="module")
def statuses(tmp_path_factory: pytest.TempPathFactory, streams: str) -> list[Status]:
    """Every status of a 3 s two-corner graph, with fully qualified names as the aggregator needs."""
    work = tmp_path_factory.mktemp("contract")
    params = work / "fqn.yaml"
    params.write_text("/**:\n  ros__parameters:\n    diagnostic_updater:\n      use_fqn: true\n")
    done = lockstep_graph(*COMPOSED, "--corners", "fl,fr", "--duration", "3", "--bag", str(work / "bag"),
                          "--params", str(params), "--streams", streams)
    assert done.returncode == 0, done.stdout + done.stderr
    out: list[Status] = []
    with AnyReader([work / "bag"]) as reader:
        connections = [c for c in reader.connections if c.topic == "/diagnostics"]
        for connection, _, raw in reader.messages(connections=connections):
            for s in reader.deserialize(raw, connection.msgtype).status:
                out.append(Status(s.name, s.hardware_id, int(s.level),
                                  tuple((kv.key, kv.value) for kv in s.values)))
    return out


@pytest.mark.parametrize(("layout", "balance"), [("corner", "/vehicle: load balance"),
                                                  ("vehicle", "/vehicle/monitor: load balance")])
def test_the_aggregator_yaml_groups_each_corner_the_recorder_and_the_vehicle(layout: str, balance: str) -> None:
    leaves = _config_leaves(layout)
    groups = {leaf.path.split("/")[1] for leaf in leaves}
    assert groups == {"fl", "fr", "rl", "rr", "recorder", "vehicle"}
    assert [leaf.path for leaf in leaves if matches(leaf, balance)] == ["rz/vehicle"]
    for corner in ("fl", "fr", "rl", "rr"):
        assert {leaf.path for leaf in leaves if leaf.path.startswith(f"rz/{corner}/")} == {
            f"rz/{corner}/{part}" for part in ("observer input", "bearing", "traction", "steering")}


def test_every_published_status_matches_exactly_one_analyzer_of_its_corner(
        leaves: list[Leaf], statuses: list[Status], streams: str) -> None:
    published = {(s.name, s.hardware_id) for s in statuses}
    assert len({name for name, _ in published}) == len(published)  # no name repeats: the aggregator keys on it
    roles = {name.split(": ")[0] for name, _ in published}
    nodes = ({"/fl/observer", "/fr/observer", "/fl/monitor", "/fr/monitor"} if streams == "corner"
             else {"/vehicle/observer", "/vehicle/monitor"})
    assert roles == {*nodes, "/recorder"}, roles
    for name, hardware_id in sorted(published):
        hits = [leaf.path for leaf in leaves if matches(leaf, name)]
        assert len(hits) == 1, f"{name!r} matches {hits}"
        assert hits[0].split("/")[1] == (hardware_id or "recorder"), (name, hardware_id, hits)
        if not hardware_id:
            assert name == "/recorder: bag"
        elif streams == "corner":
            assert name.startswith(f"/{hardware_id}/")
        else:
            assert name.split(": ", 1)[1].startswith(f"{hardware_id} ")


def test_the_matcher_follows_the_documented_rules() -> None:
    leaf = Leaf("x", {"regex": ["/fl/.*: b.*"], "startswith": ["/fr/"], "contains": ["steer"], "name": ["/a: b"]})
    assert matches(leaf, "/fl/monitor: bearing capacity") and not matches(leaf, "x/fl/monitor: bearing")  # whole name
    assert matches(leaf, "/fr/observer: travel input") and not matches(leaf, "/rr/fr/observer: x")  # prefix only
    assert matches(leaf, "/rl/monitor: steering") and matches(leaf, "/a: b") and not matches(leaf, "/a: bc")


def test_every_value_of_every_status_is_a_bare_number_with_its_unit_in_the_key(statuses: list[Status]) -> None:
    keys: set[str] = set()
    assert any(s.values for s in statuses)
    for s in statuses:
        for key, value in s.values:
            number = float(value)  # raises on anything but a number
            assert math.isfinite(number), (s.name, key, value)
            # A count is an integer and needs no unit; anything else says its unit: "R_z [N]", "mu_px [-]".
            assert UNIT_KEY.match(key) or re.fullmatch(r"-?\d+", value), (s.name, key, value)
            keys.add(key)
    assert {"R_z [N]", "W_s [N]", "bearing_margin [N]", "mu_px [-]", "messages", "accepted"} <= keys, sorted(keys)
