"""Timers on the steady clock, for the work that follows the wall even when a node follows ``/clock``.

With ``use_sim_time`` (``rz graph --real-time-factor`` other than 1) a node's ROS-time timers run on
``/clock``, which the simulator publishes only once it has started; it starts only once the
recorder has discovered and subscribed to its topics, on a timer. On ROS time that wait never ends.
Discovery, staleness checks (measured with ``time.monotonic``), the diagnostics period and the
simulator's own wake-up therefore run on the steady clock.
"""

from __future__ import annotations

from collections.abc import Callable

from rclpy.clock import Clock
from rclpy.clock_type import ClockType
from rclpy.node import Node
from rclpy.timer import Timer

__all__ = ["steady_timer"]


def steady_timer(node: Node, period: float, callback: Callable[[], None]) -> Timer:
    """``node.create_timer(period, callback)`` on the steady clock, whatever ``use_sim_time`` says."""
    return node.create_timer(period, callback, clock=Clock(clock_type=ClockType.STEADY_TIME))
