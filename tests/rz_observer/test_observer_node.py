"""Node start-up: defaults, and invalid parameters refused with name, value and range."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from graph_helpers import ros_env

pytestmark = pytest.mark.node


@pytest.mark.parametrize(
    ("module", "override", "message"),
    [
        ("rz_observer.observer_node", "corner.sprung_mass:=-1.0", "corner.sprung_mass must be in (0, 1e+06], got -1.0"),
        ("rz_monitor.monitor_node", "soil.n:=2.5", "soil.n must be in (0, 2], got 2.5"),
        ("rz_monitor.monitor_node", "soil.friction_angle_deg:=55.0", "soil.friction_angle_deg must be in [0, 50)"),
        ("rz_monitor.monitor_node", "tire.width:=0.0", "tire.width must be in (0, 2], got 0.0"),
        ("rz_monitor.monitor_node", "soil.name:=moon_dust", "soil.name must be one of"),
        ("rz_observer.observer_node", "suspension.mode:=magic", "suspension.mode must be one of passive"),
        ("sim_publisher.corner_sim", "terrain.terrain_class:=Z", "terrain.terrain_class must be one of A"),
    ],
)
def test_bad_parameter_exits_with_a_one_line_error(module: str, override: str, message: str) -> None:
    done = subprocess.run([sys.executable, "-m", module, "--ros-args", "-p", override], env=ros_env(),
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and message in lines[0], done.stderr


def test_rz_node_reads_a_params_file_and_refuses_its_bad_value(tmp_path: Path) -> None:
    params = tmp_path / "bad.yaml"
    params.write_text("/**:\n  ros__parameters:\n    soil:\n      n: -0.8\n")
    done = subprocess.run([str(Path(sys.executable).parent / "rz"), "node", "monitor",
                           "--ros-args", "-r", "__ns:=/rr", "--params-file", str(params)],
                          env=ros_env(), capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert "soil.n must be in (0, 2], got -0.8" in done.stderr
