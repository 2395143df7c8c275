"""Helpers for tests that run real ROS processes: isolated domains and the rz command."""

from __future__ import annotations

import itertools
import os
import subprocess
import sys
from pathlib import Path

_DOMAINS = itertools.count(int(os.environ["ROS_DOMAIN_ID"]) + 1)


def ros_env() -> dict[str, str]:
    """Environment for a child process: a fresh ROS domain (below 232), localhost-only discovery."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(next(_DOMAINS) % 232)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONUNBUFFERED"] = "1"
    return env


def rz(*args: str, env: dict[str, str] | None = None, timeout: float = 180.0) -> subprocess.CompletedProcess[str]:
    """Run the rz command and return its completed process."""
    return subprocess.run([str(Path(sys.executable).parent / "rz"), *args], env=env or ros_env(),
                          capture_output=True, text=True, timeout=timeout)
