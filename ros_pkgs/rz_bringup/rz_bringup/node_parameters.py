"""The parameters the corner nodes of ``rz vehicle`` declare, asked of the nodes themselves.

A node leaves a parameter it does not declare at nothing: rcl reads a misspelt ``travel_topc``
from the file and no node ever looks at it. ``rz check-params`` refuses such a name; the list
of valid names is not written down a second time, but read from an observer, a monitor and a
load-balance node built in this process, with discovery off (``ROS_AUTOMATIC_DISCOVERY_RANGE``
OFF for their context: nothing reaches the network) and destroyed again.
"""

from __future__ import annotations

import functools
import os

import rclpy
from rclpy.node import Node
from rclpy.utilities import try_shutdown

__all__ = ["declared_parameters"]


@functools.cache
def declared_parameters() -> frozenset[str]:
    """Every parameter name the observer, the monitor or the load-balance node declares (about 1.5 s, once)."""
    from rz_monitor.load_balance_node import VehicleLoadBalance
    from rz_monitor.monitor_node import Monitor
    from rz_observer.observer_node import Observer

    previous = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE")
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "OFF"  # rcl reads it when the context starts
    try:
        rclpy.init(args=[])
    finally:
        if previous is None:
            del os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"]
        else:
            os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = previous
    names: set[str] = set()
    try:
        for make in (lambda: Observer("fl"), lambda: Monitor("fl"), VehicleLoadBalance):
            node: Node = make()
            try:
                names.update(node.list_parameters([], 0).names)
            finally:
                node.destroy_node()
    finally:
        try_shutdown()
    return frozenset(names)
