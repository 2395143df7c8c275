"""Running a node: the EventsExecutor, clean shutdown on SIGINT and SIGTERM, one-line start-up errors.

``EventsExecutor.spin()`` in this rclpy (7.1.6 wheels) blocks without
dispatching, so the node is spun with ``spin_once`` in a loop, which works and
costs nothing measurable at a 0.1 s timeout.
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable, Sequence
from types import FrameType

import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.node import Node

from rz_model.errors import ModelError

__all__ = ["run_node"]


def run_node(factory: Callable[[], Node], args: Sequence[str] | None = None) -> int:
    """Create the node with ``factory`` and spin it until SIGINT, SIGTERM or shutdown.

    Returns:
        The process exit code: 0, or 2 with a one-line error if the node's
        parameters are invalid.
    """
    rclpy.init(args=args)
    try:
        node = factory()
    except ModelError as err:
        print(f"error: {err}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    executor = EventsExecutor()
    executor.add_node(node)
    stop = {"requested": False}

    def request_stop(signum: int, frame: FrameType | None) -> None:
        stop["requested"] = True

    signal.signal(signal.SIGINT, request_stop)
    signal.signal(signal.SIGTERM, request_stop)
    try:
        while rclpy.ok() and not stop["requested"] and not getattr(node, "finished", False):
            executor.spin_once(timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    finally:
        close = getattr(node, "close", None)
        if callable(close):
            close()
        executor.remove_node(node)
        node.destroy_node()
        rclpy.try_shutdown()
    return int(getattr(node, "exit_code", 0))
