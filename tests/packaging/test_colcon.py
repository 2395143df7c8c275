"""colcon builds every Python package as ros.ament_python, with its share/ files and lib/<pkg>/ executables,
and rz_interfaces as ros.ament_cmake, whose Python messages rclpy then publishes and takes."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.offline, pytest.mark.long]  # colcon builds every package: first in line

ROOT = Path(__file__).parents[2]
BIN = Path(sys.executable).parent
# package -> executables that `ros2 run <package> <executable>` must find
EXPECTED = {
    "rz_model": [],
    "rz_cdr": [],
    "rz_ros": [],
    "rz_bringup": ["rz"],
    "rz_observer": ["observer", "vehicle_observer"],
    "rz_monitor": ["monitor", "load_balance", "vehicle_monitor"],
    "rz_bag": ["recorder", "player"],
    "sim_publisher": ["corner_sim"],
}
CMAKE_PACKAGES = {"rz_interfaces"}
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
    # The ROS install colcon builds against: the venv the wheels installed into, named as a sourced
    # /opt/ros/jazzy names itself (cmake's packages and ament's resource index).
    env = dict(os.environ, PATH=f"{BIN}{os.pathsep}{os.environ['PATH']}", CMAKE_PREFIX_PATH=sys.prefix,
               AMENT_PREFIX_PATH=sys.prefix)
    done = subprocess.run([str(BIN / "colcon"), *args], cwd=ws, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout


def test_colcon_detects_every_package_as_ament_python(workspace: Path) -> None:
    listing = _colcon(workspace, "list", "--base-paths", "src")
    found = {line.split()[0]: line.split()[-1] for line in listing.splitlines() if line.strip()}
    assert set(EXPECTED) | CMAKE_PACKAGES <= set(found)
    for package in EXPECTED:
        assert found[package] == "(ros.ament_python)", listing
    for package in CMAKE_PACKAGES:
        assert found[package] == "(ros.ament_cmake)", listing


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
    share = install / "rz_interfaces" / "share"
    assert (share / "ament_index" / "resource_index" / "packages" / "rz_interfaces").is_file()
    for name in ("WheelLoads", "WheelMargins"):
        assert (share / "rz_interfaces" / "msg" / f"{name}.msg").is_file(), name


PUBLISH_AND_TAKE = """
import rclpy, rz_interfaces.msg as m
from rclpy.executors import SingleThreadedExecutor
print(m.__file__)
rclpy.init()
node = rclpy.create_node("probe")
got = []
node.create_subscription(m.WheelLoads, "/loads", got.append, 10)
pub = node.create_publisher(m.WheelLoads, "/loads", 10)
executor = SingleThreadedExecutor()
executor.add_node(node)
for _ in range(200):
    pub.publish(m.WheelLoads(corner=["fl", "fr"], normal_reaction=[1.5, 2.5], sigma=[0.1, 0.2], state=[1, 33]))
    executor.spin_once(timeout_sec=0.05)
    if got:
        break
print(list(got[0].corner), list(got[0].normal_reaction), list(got[0].state))
"""


def test_the_colcon_built_messages_are_published_and_taken(workspace: Path) -> None:
    """As a sourced workspace would: its site-packages and libraries ahead of the venv's."""
    from graph_helpers import release_domains, ros_env

    install = workspace / "install" / "rz_interfaces"
    if not (install / "lib").is_dir():
        _colcon(workspace, "build", "--base-paths", "src", "--packages-select", "rz_interfaces")
    [site] = list((install / "lib").glob("python3*/site-packages"))
    env = ros_env()
    env["PYTHONPATH"] = os.pathsep.join([str(site), env.get("PYTHONPATH", "")])
    env["LD_LIBRARY_PATH"] = os.pathsep.join([str(install / "lib"), env.get("LD_LIBRARY_PATH", "")])
    try:
        done = subprocess.run([sys.executable, "-c", PUBLISH_AND_TAKE], env=env, capture_output=True, text=True,
                              timeout=120)
    finally:
        release_domains()
    assert done.returncode == 0, done.stderr
    where, taken = done.stdout.splitlines()[-2:]
    assert where.startswith(str(site)), where
    assert taken == "['fl', 'fr'] [1.5, 2.5] [1, 33]"
