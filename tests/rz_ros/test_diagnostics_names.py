"""rz_ros.diagnostics: the status names a vehicle-level node gives its corners' tasks.

With ``diagnostic_updater.use_fqn`` every corner's task carries its corner (``/vehicle/monitor: fl
bearing capacity``) whatever the number of corners, one included, and the vehicle's own task (the load
balance) keeps its name; without it the bare names repeat once per corner, as the per-corner nodes'
do. Real rclpy nodes, on a domain of the test's own.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from graph_helpers import Peer, ros_env
from rclpy.node import Node
from rclpy.parameter import Parameter

from rz_ros.diagnostics import DiagnosticsPublisher

pytestmark = pytest.mark.node


@pytest.fixture
def peer() -> Iterator[Peer]:
    p = Peer(ros_env(), "names_peer")
    try:
        yield p
    finally:
        p.close()


@pytest.mark.parametrize("use_fqn", [True, False])
def test_each_corners_task_is_named_apart_with_use_fqn_for_any_number_of_corners(peer: Peer, use_fqn: bool) -> None:
    node = Node("monitor", namespace="vehicle", context=peer.context,
                parameter_overrides=[Parameter("diagnostic_updater.use_fqn", value=use_fqn)])
    try:
        publisher = DiagnosticsPublisher(node, "vehicle", dict, periodic=False)
        for corners in (["fl"], ["fl", "rr"], ["fl", "fr", "rl", "rr"]):
            publisher.corners = frozenset(corners)
            tasks = [*((task, c) for c in corners for task in ("bearing capacity", "traction")),
                     ("load balance", "vehicle"), "own task"]
            prefix = "/vehicle/monitor" if use_fqn else "monitor"
            want = [(f"{prefix}: {c} {task}" if use_fqn else f"{prefix}: {task}", c)
                    for c in corners for task in ("bearing capacity", "traction")]
            want += [(f"{prefix}: load balance", "vehicle"), (f"{prefix}: own task", "vehicle")]
            assert publisher.names(tasks) == want
            names = [name for name, _ in publisher.names(tasks)]
            assert (len(set(names)) == len(names)) == (use_fqn or len(corners) == 1)
    finally:
        node.destroy_node()
