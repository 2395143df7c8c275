"""Shared test set-up: a ROS domain of the run's own, localhost-only discovery.

The run's domain is leased (tests/ros_domains.py) from ROS_DOMAIN_ID if it is set,
else from a pid-derived start, and held until the run ends, so two runs on one
machine never share a domain; graph_helpers.ros_env() leases the child domains.
"""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest
from ros_domains import lease_domain

# Before any rclpy import: every test process and every child it starts inherits these.
RUN_DOMAIN = lease_domain(int(os.environ.get("ROS_DOMAIN_ID") or 100 + os.getpid() % 130))
os.environ["ROS_DOMAIN_ID"] = str(RUN_DOMAIN.domain)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")

import graph_helpers  # noqa: E402 - reads the run's domain


@pytest.fixture(autouse=True, scope="module")
def _release_child_domains() -> Iterator[None]:
    """A module's processes have ended with its fixtures: free the domains it used."""
    yield
    graph_helpers.release_domains()
