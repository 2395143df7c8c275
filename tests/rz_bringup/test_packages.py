"""Package lookup and the command line of a node."""

from __future__ import annotations

import sys
import types
from pathlib import Path

import pytest
import yaml

from rz_bringup import packages
from rz_bringup.launch_yaml import LaunchError, NodeSpec
from rz_bringup.packages import EXECUTABLES, command_for, find_package_share, param_yaml

pytestmark = pytest.mark.offline

REPO = Path(__file__).resolve().parents[2]


def test_command_for_full_spec_is_launch_ros_shaped() -> None:
    spec = NodeSpec(
        pkg="rz_observer", executable="observer", name="observer", namespace="/fl",
        args=("--verbose", "two words"), params_files=(Path("/cfg/a.yaml"), Path("/cfg/b.yaml")),
        params={"rate_hz": 50.0, "mode": "active", "enabled": True, "topics": ["/a", "/b"], "window": 8},
    )
    assert command_for(spec) == [
        sys.executable, "-m", "rz_observer.observer_node", "--verbose", "two words",
        "--ros-args",
        "-r", "__node:=observer", "-r", "__ns:=/fl",
        "--params-file", "/cfg/a.yaml", "--params-file", "/cfg/b.yaml",
        "-p", "rate_hz:=50.0", "-p", 'mode:="active"', "-p", "enabled:=true", "-p", 'topics:=["/a", "/b"]',
        "-p", "window:=8",
    ]


def test_command_for_omits_unset_name_and_namespace() -> None:
    assert command_for(NodeSpec("sim_publisher", "corner_sim")) == [
        sys.executable, "-m", "sim_publisher.corner_sim", "--ros-args"]
    assert command_for(NodeSpec("rz_bag", "recorder", namespace="/fl")) == [
        sys.executable, "-m", "rz_bag.recorder_node", "--ros-args", "-r", "__ns:=/fl"]


def test_executables_table() -> None:
    assert EXECUTABLES == {
        ("sim_publisher", "corner_sim"): "sim_publisher.corner_sim",
        ("rz_observer", "observer"): "rz_observer.observer_node",
        ("rz_observer", "vehicle_observer"): "rz_observer.vehicle_observer_node",
        ("rz_monitor", "vehicle_monitor"): "rz_monitor.vehicle_monitor_node",
        ("rz_monitor", "monitor"): "rz_monitor.monitor_node",
        ("rz_monitor", "load_balance"): "rz_monitor.load_balance_node",
        ("rz_bag", "recorder"): "rz_bag.recorder_node",
        ("rz_bridge", "bridge"): "rz_bridge.bridge_node",
        ("rz_bringup", "composed"): "rz_bringup.composed",
    }
    assert command_for(NodeSpec("rz_monitor", "monitor"))[2] == "rz_monitor.monitor_node"


def test_unknown_executable_lists_the_known_ones() -> None:
    with pytest.raises(LaunchError) as err:
        command_for(NodeSpec("turtlesim", "turtlesim_node"))
    assert str(err.value) == (
        "no runnable module for pkg 'turtlesim' exec 'turtlesim_node'; known: rz_bag/recorder, rz_bridge/bridge, "
        "rz_bringup/composed, rz_monitor/load_balance, rz_monitor/monitor, rz_monitor/vehicle_monitor, "
        "rz_observer/observer, rz_observer/vehicle_observer, sim_publisher/corner_sim")


@pytest.mark.parametrize(
    ("value", "text"),
    [
        (True, "true"), (False, "false"), (7, "7"), (-3, "-3"), (50.0, "50.0"), (2.5, "2.5"),
        (1e-05, "1.0e-05"), (1e16, "1.0e+16"), (float("inf"), ".inf"), (float("-inf"), "-.inf"),
        ("active", '"active"'), ("true", '"true"'), ("5", '"5"'), ("", '""'), ("a: b", '"a: b"'),
        ('say "hi"\n', '"say \\"hi\\"\\n"'), ("héllo", '"héllo"'),
        ([1, 2], "[1, 2]"), ([1.0, 2.5], "[1.0, 2.5]"), ([True, False], "[true, false]"),
        (["a", "yes"], '["a", "yes"]'),
    ],
)
def test_param_yaml_keeps_the_type(value: object, text: str) -> None:
    assert param_yaml(value) == text  # type: ignore[arg-type]
    back = yaml.safe_load(text)
    assert back == value
    assert type(back) is type(value)
    if isinstance(value, list):
        assert [type(item) for item in back] == [type(item) for item in value]


def test_param_yaml_nan_and_rejects_other_types() -> None:
    assert param_yaml(float("nan")) == ".nan"
    with pytest.raises(LaunchError, match=r"^parameter value \{'a': 1\} is not a bool, int, float, str"):
        param_yaml({"a": 1})  # type: ignore[arg-type]
    with pytest.raises(LaunchError, match="is not a bool"):
        param_yaml([[1]])  # type: ignore[list-item]


def test_find_package_share_falls_back_to_the_source_tree_without_ament(monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "ament_index_python.packages", None)  # import raises ImportError
    assert find_package_share("rz_bringup") == REPO / "ros_pkgs" / "rz_bringup"
    assert find_package_share("sim_publisher") == REPO / "sim_publisher"
    assert (find_package_share("rz_bringup") / "package.xml").is_file()


def test_find_package_share_falls_back_when_the_index_is_empty(monkeypatch) -> None:
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)  # the real ament_index raises OSError
    assert find_package_share("rz_model") == REPO / "ros_pkgs" / "rz_model"
    assert find_package_share("sim_publisher") == REPO / "sim_publisher"


def fake_ament(monkeypatch, lookup) -> None:
    module = types.ModuleType("ament_index_python.packages")
    module.get_package_share_directory = lookup  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "ament_index_python.packages", module)


def test_find_package_share_prefers_the_ament_index(monkeypatch, tmp_path: Path) -> None:
    fake_ament(monkeypatch, lambda pkg: str(tmp_path / "install" / "share" / pkg))
    assert find_package_share("rz_bringup") == tmp_path / "install" / "share" / "rz_bringup"


def test_find_package_share_falls_back_for_a_package_unknown_to_the_index(monkeypatch) -> None:
    def unknown(pkg: str) -> str:
        raise KeyError(f"package {pkg!r} not found")  # PackageNotFoundError is a KeyError

    fake_ament(monkeypatch, unknown)
    assert find_package_share("sim_publisher") == REPO / "sim_publisher"


def test_find_package_share_unknown_and_invalid_names(monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "ament_index_python.packages", None)
    with pytest.raises(LaunchError) as err:
        find_package_share("no_such_pkg")
    assert str(err.value).startswith("package 'no_such_pkg' not found: ament_index_python is not importable (")
    assert str(err.value).endswith(f"and not in the source tree (looked in {REPO / 'ros_pkgs' / 'no_such_pkg'})")
    for name in ("../etc", "Bad", "", "tests/x"):
        with pytest.raises(LaunchError, match=r"^invalid package name"):
            find_package_share(name)


def test_repo_root_is_the_repository() -> None:
    assert packages.REPO_ROOT == REPO
    assert (packages.REPO_ROOT / "pyproject.toml").is_file()
