"""composed: several roles of the graph in one process, on one executor (``rz graph --layout composed``).

``python -m rz_bringup.composed --roles corner_sim,observer,monitor,recorder --corners fl,fr
--ros-args ...`` builds, for each corner of ``--corners``, the simulator, the observer and the
monitor named in ``--roles`` (each in its corner's namespace, with its usual node name), and one
recorder. With ``--streams vehicle`` (and the simulators' ``streams: vehicle``) the observer and
the monitor are the vehicle's (``/vehicle/observer``, ``/vehicle/monitor``), built once for
every corner, as in their own processes. They are the same node classes as in their own
processes, with the same topics, QoS and messages; what changes is the transport. The process
installs an in-process bus (:mod:`rz_ros.local_bus`, as rclcpp's intra-process delivery): each data
topic's messages go from its publisher straight to the callbacks of this process's subscriptions,
inside the publishing call, and to DDS only while a reader in another process is matched (a probe,
a bridge, a vehicle stack). The simulator's vehicle publishers are made before the other nodes
subscribe (:meth:`~sim_publisher.simulation.Simulation.prepare`), so that they find them. The cost:
one Python thread serves every node, so the graph uses at most one core, and a recorder that
cannot create its bag stops the whole process before the first sample.

Every ``-p`` and ``--params-file`` reaches every node; each node reads only the parameters it
declares (the recorder's ``output`` and ``topics``, the simulator's ``wait_for``, ...).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence

from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.utilities import remove_ros_args

from rz_bag.errors import BagError
from rz_bag.recorder_node import Recorder
from rz_model.errors import ModelError, ParameterError
from rz_monitor.monitor_node import Monitor
from rz_monitor.vehicle_monitor_node import VehicleMonitorNode
from rz_observer.observer_node import Observer
from rz_observer.vehicle_observer_node import VehicleObserverNode
from rz_ros import local_bus
from rz_ros.spin import run_node
from sim_publisher.corner_sim import CornerSim
from sim_publisher.simulation import Simulation

__all__ = ["CORNER_ROLES", "ROLES", "STREAMS", "main", "roles_from_args"]

CORNER_ROLES = ("corner_sim", "observer", "monitor")
"""The roles built once per corner, in the order they are created."""

ROLES = (*CORNER_ROLES, "recorder")
"""Every role this process can host; ``recorder`` is built once, whatever the corners."""

STREAMS = ("corner", "vehicle")
"""``--streams``: each corner's observer and monitor, or the vehicle's one of each."""


def roles_from_args(args: Sequence[str] | None) -> list[str]:
    """The ``--roles a,b`` program option (before ``--ros-args``), checked against :data:`ROLES`."""
    return _options(args)[0]


def _options(args: Sequence[str] | None) -> tuple[list[str], str]:
    """``--roles`` (checked against :data:`ROLES`) and ``--streams`` (one of :data:`STREAMS`)."""
    argv = remove_ros_args(list(sys.argv if args is None else args))[1:]
    parser = argparse.ArgumentParser(add_help=False)
    parser.add_argument("--roles", default=",".join(ROLES))
    parser.add_argument("--streams", default="corner")
    known, _ = parser.parse_known_args(argv)
    roles = [r.strip() for r in known.roles.split(",") if r.strip()]
    bad = [r for r in roles if r not in ROLES]
    if bad or not roles:
        raise ParameterError("--roles", known.roles, f"a comma-separated subset of {','.join(ROLES)}")
    if known.streams not in STREAMS:
        raise ParameterError("--streams", known.streams, " or ".join(STREAMS))
    return roles, known.streams


def main(args: list[str] | None = None) -> int:
    """Entry point: the nodes of ``--roles`` for every corner of ``--corners``, spun together."""
    try:
        roles, streams = _options(args)
    except ModelError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    once = ["recorder"] if "recorder" in roles else []
    simulation = Simulation(CornerSim)
    factories: dict[str, Callable[[str | None], Node]] = {
        "corner_sim": simulation.corner, "observer": Observer, "monitor": Monitor,
        "recorder": lambda _c: Recorder()}
    if streams == "vehicle":  # one observer and one monitor for every corner
        once = [r for r in ("observer", "monitor") if r in roles] + once
        factories.update(observer=lambda _c: VehicleObserverNode(), monitor=lambda _c: VehicleMonitorNode())
    per_corner = [r for r in CORNER_ROLES if r in roles and r not in once]

    def build(corner: str | None) -> list[Node]:
        nodes = [factories[r](corner) for r in per_corner]
        nodes += [factories[r](corner) for r in once]  # built with the first corner, for the whole process
        once.clear()
        return nodes

    def drive_over(nodes: Sequence[Node]) -> bool:  # the process ends with its simulators' drive
        sims = [n for n in nodes if isinstance(n, CornerSim)]
        return bool(sims) and all(n.finished for n in sims)

    local_bus.install()  # the nodes of this process hand their data topics to one another directly
    # A bag that cannot be created exits 1, as the recorder's own process does.
    return run_node(build, args, startup_errors=(ModelError, BagError, ParameterException), startup_status=1,
                    done=drive_over, prepare=simulation.prepare)


if __name__ == "__main__":
    raise SystemExit(main())
