"""colcon builds every package as ros.ament_python, with its share/ files and lib/<pkg>/ executables."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.offline

ROOT = Path(__file__).parents[2]
BIN = Path(sys.executable).parent
# package -> executables that `ros2 run <package> <executable>` must find
EXPECTED = {
    "rz_model": [],
    "rz_cdr": [],
    "rz_ros": [],
    "rz_bringup": ["rz"],
    "rz_observer": ["observer"],
    "rz_monitor": ["monitor"],
    "rz_bag": ["recorder", "player"],
    "sim_publisher": ["corner_sim"],
}
SHARE_FILES = {"rz_bringup": ["launch/graph.launch.yaml", "launch/corner.launch.yaml", "launch/vehicle.launch.yaml",
                              "config/default.yaml", "config/vehicle_template.yaml"]}


@pytest.fixture(scope="module")
def workspace(tmp_path_factory: pytest.TempPathFactory) -> Path:
    ws = tmp_path_factory.mktemp("ws")
    for base in ("ros_pkgs", "sim_publisher"):
        if (ROOT / base).exists():
            shutil.copytree(ROOT / base, ws / "src" / base, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    return ws


def _colcon(ws: Path, *args: str) -> str:
    env = dict(os.environ, PATH=f"{BIN}{os.pathsep}{os.environ['PATH']}")
    done = subprocess.run([str(BIN / "colcon"), *args], cwd=ws, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout


def test_colcon_detects_every_package_as_ament_python(workspace: Path) -> None:
    listing = _colcon(workspace, "list", "--base-paths", "src")
    found = {line.split()[0]: line.split()[-1] for line in listing.splitlines() if line.strip()}
    assert set(EXPECTED) <= set(found)
    for package in EXPECTED:
        assert found[package] == "(ros.ament_python)", listing


def test_colcon_build_installs_share_files_and_executables(workspace: Path) -> None:
    _colcon(workspace, "build", "--base-paths", "src", "--event-handlers", "console_direct-")
    install = workspace / "install"
    for package, executables in EXPECTED.items():
        share = install / package / "share"
        assert (share / package / "package.xml").is_file()
        assert (share / "ament_index" / "resource_index" / "packages" / package).is_file()
        for name in SHARE_FILES.get(package, []):
            assert (share / package / name).is_file(), name
        for exe in executables:
            path = install / package / "lib" / package / exe
            assert path.is_file() and os.access(path, os.X_OK), path
