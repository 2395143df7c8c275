"""rz vehicle's options and files: refused before any node starts, the parameter file it writes, its launch file.

The refusals go through the command's entry point in this process; one drive of half a second
runs the nodes to write the file the load balance reads.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from cli_here import rz_here
from graph_helpers import ros_env
from vehicle_file import PARAMS, SPRUNG, UNSPRUNG, G

from rz_bringup.discovery import discovery_environment
from rz_bringup.launch_yaml import parse_launch
from rz_bringup.packages import find_package_share
from rz_bringup.vehicle import DEFAULT_RANGE, DEFAULT_SPLIT_S, record_topics
from rz_model.config import load_parameters
from rz_model.monitoring.load_balance import CORNERS as BALANCE_CORNERS
from rz_model.monitoring.load_balance import LoadBalance

pytestmark = pytest.mark.node


def test_four_corners_of_their_own_masses_give_the_load_balance_their_own_shares(tmp_path: Path) -> None:
    # The load balance (/vehicle) reads only /**: rz vehicle writes there the split of the corners' own R_z,s.
    params = tmp_path / "four.yaml"
    params.write_text(PARAMS.replace("/fl/**:", "/rl/**:\n  ros__parameters:\n    corner:\n"
                                     f"      sprung_mass: {SPRUNG['rr']}\n/fl/**:"))
    done = subprocess.run([str(Path(sys.executable).parent / "rz"), "vehicle", "--params", str(params), "--quiet",
                           "--duration", "0.5"], cwd=tmp_path, env=ros_env(), capture_output=True, text=True,
                          timeout=180)
    assert "rz vehicle: 3 nodes" in done.stdout, done.stdout + done.stderr  # observer, monitor, load balance
    (run,) = tmp_path.glob(".rz_vehicle_*.run")
    check = LoadBalance.from_parameters(load_parameters(run / "params.yaml", "vehicle"))
    static = [(SPRUNG["fl"] if c[0] == "f" else SPRUNG["rr"]) + UNSPRUNG for c in BALANCE_CORNERS]
    assert check.shares == pytest.approx([m * G for m in static], rel=1e-9)


def test_the_vehicle_discovers_its_subnet_unless_the_user_says_otherwise() -> None:
    assert discovery_environment({}, DEFAULT_RANGE).environment == {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}
    one_computer = discovery_environment({"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}, DEFAULT_RANGE)
    assert (one_computer.range, one_computer.environment) == ("LOCALHOST", {})


def test_vehicle_launch_file_runs_without_a_simulator_and_records_on_request(tmp_path: Path) -> None:
    params = tmp_path / "p.yaml"
    params.write_text(PARAMS)
    launch = find_package_share("rz_bringup") / "launch" / "vehicle.launch.yaml"
    specs = parse_launch(launch, {"params_file": str(params), "corners": "fl,rr"}, find_package_share)
    assert [(s.pkg, s.executable, s.args) for s in specs] == [
        ("rz_monitor", "monitor", ("--corners", "fl,rr")), ("rz_observer", "observer", ("--corners", "fl,rr"))]
    recording = parse_launch(launch, {"params_file": str(params), "record": "true", "bag": "/tmp/b"},
                             find_package_share)
    recorder = recording[-1]
    assert (recorder.pkg, recorder.executable) == ("rz_bag", "recorder")
    assert recorder.params["max_bag_duration"] == DEFAULT_SPLIT_S == 600.0  # a day's drive is split by default
    assert recorder.params["output"] == "/tmp/b" and recorder.params["scenario_file"] == str(params)
    assert "sim_publisher" not in {s.pkg for s in recording}
    # ros2 launch without record_topics records what rz vehicle does for the default topics.
    assert sorted(recorder.params["topics"]) == sorted(record_topics({c: {} for c in ("fl", "fr", "rl", "rr")}))


def _vehicle(*args: str) -> tuple[int, str, str]:
    """``rz vehicle ARGS`` in this process, for what is refused before any node starts: (status, stdout, stderr)."""
    done = rz_here("vehicle", *args)
    return done.returncode, done.stdout, done.stderr


def test_a_bad_vehicle_file_or_option_is_refused_before_any_node_starts(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("/**:\n  ros__parameters:\n    rate_hz: 500.0\n/rr/**:\n  ros__parameters:\n"
                   "    corner: {sprung_mass: 0.0}\n")
    code, out, err = _vehicle("--params", str(bad), "--corners", "fl,rr", "--record", str(tmp_path / "b"))
    assert code == 2 and "corner.sprung_mass must be in (0, 1e+06], got 0.0" in err
    assert "nodes" not in out and not (tmp_path / "b").exists() and not (tmp_path / ".b.run").exists()
    good = tmp_path / "good.yaml"
    good.write_text(PARAMS)
    for args, message in ((["--corners", "fl,xx"], "--corners must be a comma-separated subset of fl,fr,rl,rr"),
                          (["--record", str(tmp_path)], "--record must be a directory that does not exist yet"),
                          (["--max-bag-duration", "-1"], "--max-bag-duration must be 0 (no splitting)"),
                          (["--travel-topic", "{corner} travel"], "travel_topic must be a ROS topic name")):
        code, _, err = _vehicle("--params", str(good), *args)
        assert code == 2 and message in err, (args, err)


def test_vehicle_streams_take_one_topic_and_only_a_corners_own_masses_and_mode() -> None:
    from rz_bringup.vehicle import vehicle_section
    from rz_model.errors import ParameterError

    shared = {"rate_hz": 500.0, "soil.name": "dry_sand"}
    corners = {"fl": {**shared, "joint_name": "fl_shock"},
               "rr": {**shared, "joint_name": "rr_shock", "corner.sprung_mass": 1000.0, "suspension.mode": "active"}}
    topic, section = vehicle_section(corners, shared)
    assert topic == "/joint_states"
    assert section == {"corners": ["fl", "rr"], "travel_topic": "/joint_states",
                       "joint_names": ["fl_shock", "rr_shock"], "rr.corner.sprung_mass": 1000.0,
                       "rr.suspension.mode": "active"}
    with pytest.raises(ParameterError, match=r"/rr/\*\*: estimator.name must be shared by every corner"):
        vehicle_section({**corners, "rr": {**corners["rr"], "estimator.name": "kalman"}}, shared)
    with pytest.raises(ParameterError, match="travel_topic must be one JointState topic for every corner"):
        vehicle_section({**corners, "fl": {**corners["fl"], "travel_topic": "/driver/fl"}}, shared)
