"""Shared test set-up: a ROS domain of the run's own, localhost-only discovery, the test tiers and the ``peer`` fixture.

The run's domain is leased (tests/ros_domains.py) from ROS_DOMAIN_ID if it is set, else from a
pid-derived start, and held until the run ends, so two runs (or two xdist workers) on one machine
never share a domain; graph_helpers.ros_env() leases the child domains.

Every test file declares its tier with ``pytestmark`` (tests/README.md): ``offline`` (in-process, or files),
``node`` (real node processes, driven through lockstep where they take a stream), ``graph``
(whole graphs, in lockstep) or ``realtime`` (real time is the behaviour under test). A test with
no tier, or two, is a collection error.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Iterator
from pathlib import Path

import pytest
from ros_domains import lease_domain

from rz_bringup.blas import one_blas_thread

# Before any rclpy import: every test process and every child it starts inherits these.
RUN_DOMAIN = lease_domain(int(os.environ.get("ROS_DOMAIN_ID") or 100 + os.getpid() % 130))
os.environ["ROS_DOMAIN_ID"] = str(RUN_DOMAIN.domain)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
if not one_blas_thread():  # as the rz command runs: 22 % less CPU in the first step (tests/README.md)
    warnings.warn("numpy was imported before tests/conftest.py: this process keeps its BLAS thread pool", stacklevel=1)

import graph_helpers  # noqa: E402 - reads the run's domain

TIERS = ("offline", "node", "graph", "realtime")


@pytest.fixture(autouse=True, scope="module")
def _release_child_domains() -> Iterator[None]:
    """A module's processes have ended with its fixtures: free the domains it used."""
    yield
    graph_helpers.release_domains()


@pytest.fixture
def peer() -> Iterator[graph_helpers.Peer]:
    """The test's own node in a fresh ROS domain (``peer.env`` starts children in it)."""
    node = graph_helpers.Peer(graph_helpers.ros_env())
    try:
        yield node
    finally:
        node.close()


def pytest_ignore_collect(collection_path: Path, config: pytest.Config) -> bool | None:
    """``-m realtime`` (the suite's second step): a test file that never names the tier has no test to select, so it
    is not imported. Importing every file costs each worker about 9 s of CPU (hypothesis, scipy.stats, ...)."""
    if (config.getoption("markexpr", "") == "realtime" and collection_path.suffix == ".py"
            and collection_path.name.startswith("test_")):
        return "pytest.mark.realtime" not in collection_path.read_text(encoding="utf-8") or None
    return None


def _schedule(item: pytest.Item) -> int:
    """Longest first: whole graphs and ``long`` modules, then single nodes, then in-process tests."""
    if item.get_closest_marker("long") or item.get_closest_marker("graph"):
        return 0
    return 1 if item.get_closest_marker("node") else 2


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        tiers = [m.name for m in item.iter_markers() if m.name in TIERS]
        if len(tiers) != 1:
            raise pytest.UsageError(f"{item.nodeid}: declare exactly one tier with pytestmark "
                                    f"(one of {', '.join(TIERS)}), found {tiers or 'none'}")
    # xdist (--dist loadscope --no-loadscope-reorder) hands modules out in this order: the long ones first, so that
    # the short ones fill the workers' last minutes instead of one worker finishing a long module alone.
    items.sort(key=_schedule)
