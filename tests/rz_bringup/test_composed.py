"""rz_bringup.composed: which roles one process hosts, and the refusal of an unknown role or streams."""

from __future__ import annotations

import subprocess
import sys

import pytest

from rz_bringup.composed import ROLES, roles_from_args
from rz_model.errors import ParameterError

pytestmark = pytest.mark.offline


def test_roles_default_to_the_whole_graph_and_ignore_ros_args() -> None:
    assert ROLES == ("corner_sim", "observer", "monitor", "recorder")
    assert roles_from_args(["composed", "--corners", "fl,fr"]) == list(ROLES)
    assert roles_from_args(["composed", "--roles", "observer, monitor", "--ros-args", "-p", "roles:=x"]) == [
        "observer", "monitor"]


def test_an_unknown_role_is_refused_with_the_option_named() -> None:
    allowed = "corner_sim,observer,monitor,recorder"
    with pytest.raises(ParameterError, match=rf"--roles must be .*{allowed}, got 'observer,bridge'"):
        roles_from_args(["composed", "--roles", "observer,bridge"])


def test_the_process_refuses_an_unknown_role_before_starting_ros() -> None:
    done = subprocess.run([sys.executable, "-m", "rz_bringup.composed", "--roles", "nope"],
                          capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 2
    assert done.stderr.startswith("error: --roles") and "nope" in done.stderr


def test_unknown_streams_are_refused_with_the_option_named() -> None:
    done = subprocess.run([sys.executable, "-m", "rz_bringup.composed", "--streams", "axle"],
                          capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 2
    assert done.stderr.strip() == "error: --streams must be corner or vehicle, got 'axle'"
