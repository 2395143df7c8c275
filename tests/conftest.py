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


# Files whose tests run whole graphs at 1 kHz (one corner, or two at a slower rate): marked ``graph``;
# `make test` runs them one at a time in a pytest of their own, beside the other tests, which run
# one at a time at a lower priority (nice 10) so that a CPU-hungry test never starves a graph of its samples.
# Under `pytest -n 2 --dist loadgroup` they share one worker; every other file is a group of its
# own (its module fixtures stay in one process).
HEAVY = frozenset({"tests/bench/test_bench_smoke.py", "tests/rz_bringup/test_graph_console.py",
                   "tests/rz_bag/test_recorder_faults.py", "tests/rz_bridge/test_bridge.py",
                   "tests/rz_bringup/test_graph.py", "tests/rz_bringup/test_vehicle.py",
                   # live replays into running nodes, compared stamp for stamp (collected raw: tests/graph_helpers.py)
                   "tests/rz_bag/test_player.py",
                   # a live graph (in a module fixture, or one test) whose every estimate is checked; at nice 10
                   # beside the others, two of these lost estimates in a fresh clone on 2026-12-22
                   "tests/rz_bringup/test_analyze.py", "tests/rz_bringup/test_launch_yaml.py",
                   "tests/rz_bringup/test_live_equals_analyze.py", "tests/rz_bringup/test_report.py",
                   "tests/rz_bringup/test_diagnostics_contract.py", "tests/rz_observer/test_observer_input.py"})
# Tests whose 4-corner graphs need most of both cores (a file, or one test of a file): marked ``solo``,
# and `make test` runs them after the rest, one at a time with nothing beside them.
SOLO = frozenset({"tests/bench/test_soak.py", "tests/rz_bringup/test_load_balance_graph.py",
                  "tests/rz_bringup/test_graph.py::test_four_corners",
                  "tests/rz_bringup/test_graph.py::test_four_corners_in_one_process"})


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        path = item.nodeid.split("::", 1)[0]
        if path in SOLO or item.nodeid.split("[", 1)[0] in SOLO:
            item.add_marker(pytest.mark.solo)
        elif path in HEAVY:
            item.add_marker(pytest.mark.graph)
        item.add_marker(pytest.mark.xdist_group("heavy" if path in HEAVY | SOLO else path))
