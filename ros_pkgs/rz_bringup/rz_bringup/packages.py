"""Where packages live and how a launch-file node becomes a command line.

Package share directories come from the ament index when there is one (a colcon
install or a sourced ROS), and otherwise from this repository's source tree,
which has the same layout as an installed share for what the launch files need
(``launch/``, ``config/``)::

    <repo>/ros_pkgs/<pkg>/     rz_bringup, rz_model, rz_observer, ...
    <repo>/sim_publisher/      the simulated corner

Nodes are Python modules run with ``python -m``; :data:`EXECUTABLES` maps the
``(pkg, exec)`` of a launch file's ``node`` to the module.
"""

from __future__ import annotations

import json
import math
import re
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from rz_bringup.launch_yaml import LaunchError

if TYPE_CHECKING:
    from rz_bringup.launch_yaml import NodeSpec, ParamValue

__all__ = ["EXECUTABLES", "REPO_ROOT", "command_for", "find_package_share", "param_yaml"]

REPO_ROOT = Path(__file__).resolve().parents[3]
"""The repository root, when this module runs from the source tree (``<repo>/ros_pkgs/rz_bringup/rz_bringup``)."""

EXECUTABLES: dict[tuple[str, str], str] = {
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

_PACKAGE_NAME = re.compile(r"[a-z][a-z0-9_]*")  # REP 144


def _source_tree_candidates(pkg: str) -> list[Path]:
    candidates = [REPO_ROOT / "ros_pkgs" / pkg]
    if pkg == "sim_publisher":
        candidates.append(REPO_ROOT / "sim_publisher")
    return candidates


def find_package_share(pkg: str) -> Path:
    """The share directory of a package: the ament index first, then the source tree.

    Args:
        pkg: ROS package name.

    Returns:
        The share directory (installed) or the package directory (source tree).

    Raises:
        LaunchError: The name is not a valid package name, or the package is in neither place.
    """
    if not _PACKAGE_NAME.fullmatch(pkg):
        raise LaunchError(f"invalid package name {pkg!r}: lowercase letters, digits and '_', starting with a letter")
    try:
        from ament_index_python.packages import get_package_share_directory
    except ImportError as exc:
        index_problem = f"ament_index_python is not importable ({exc})"
    else:
        try:
            return Path(get_package_share_directory(pkg))
        except (LookupError, OSError, ValueError) as exc:  # PackageNotFoundError is a KeyError
            index_problem = f"not in the ament index ({type(exc).__name__}: {exc})"
    candidates = _source_tree_candidates(pkg)
    for candidate in candidates:
        if candidate.is_dir():
            return candidate
    looked = ", ".join(str(c) for c in candidates)
    raise LaunchError(f"package {pkg!r} not found: {index_problem}, and not in the source tree (looked in {looked})")


def param_yaml(value: ParamValue) -> str:
    """A parameter value as the YAML text of ``-p name:=<value>``, keeping its type.

    Strings are always double-quoted (JSON escapes are valid YAML), so ``"true"`` or
    ``"5"`` stay strings; floats always carry a ``.`` or are ``.inf``/``.nan``, so they
    stay floats.

    Raises:
        LaunchError: The value is not a ROS parameter type.
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return ".nan"
        if math.isinf(value):
            return ".inf" if value > 0 else "-.inf"
        text = repr(value)
        mantissa, sep, exponent = text.partition("e")
        if "." not in mantissa:
            mantissa += ".0"
        return mantissa + sep + exponent
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, (list, tuple)) and not any(isinstance(item, (list, tuple)) for item in value):
        return "[" + ", ".join(param_yaml(item) for item in value) + "]"
    raise LaunchError(f"parameter value {value!r} is not a bool, int, float, str or a list of them")


def command_for(spec: NodeSpec) -> list[str]:
    """The command line that runs a node the way ``ros2 launch`` would start it.

    ``[python, -m, module, *args, --ros-args, -r __node:=name, -r __ns:=namespace,
    --params-file f ..., -p name:=value ...]``; the name and namespace remaps are left
    out when the spec does not set them.

    Raises:
        LaunchError: No module is known for the spec's ``(pkg, exec)``.
    """
    module = EXECUTABLES.get((spec.pkg, spec.executable))
    if module is None:
        known = ", ".join(f"{pkg}/{exe}" for pkg, exe in sorted(EXECUTABLES))
        raise LaunchError(f"no runnable module for pkg {spec.pkg!r} exec {spec.executable!r}; known: {known}")
    cmd = [sys.executable, "-m", module, *spec.args, "--ros-args"]
    if spec.name is not None:
        cmd += ["-r", f"__node:={spec.name}"]
    if spec.namespace is not None:
        cmd += ["-r", f"__ns:={spec.namespace}"]
    for path in spec.params_files:
        cmd += ["--params-file", str(path)]
    for name, value in spec.params.items():
        cmd += ["-p", f"{name}:={param_yaml(value)}"]
    return cmd
