"""Running a node: the EventsExecutor, clean shutdown on SIGINT and SIGTERM, one-line start-up errors.

``EventsExecutor.spin()`` in this rclpy (7.1.6 wheels) blocks without
dispatching, so the node is spun with ``spin_once`` in a loop, which works and
costs nothing measurable at a 0.1 s timeout.
"""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Callable, Sequence
from types import FrameType

import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.utilities import remove_ros_args

from rz_model.errors import ModelError

__all__ = ["corners_from_args", "run_node"]


def corners_from_args(args: Sequence[str] | None) -> list[str | None]:
    """The ``--corners fl,fr,...`` program option (before ``--ros-args``); ``[None]`` when absent.

    One process can host the same node for several corners, each in its own
    namespace (``/fl/observer``, ``/fr/observer``, ...): they share one executor,
    so each wake-up serves several corners' messages, which is how the graph
    keeps four corners at 1 kHz within its CPU budget.
    """
    argv = remove_ros_args(list(sys.argv if args is None else args))[1:]
    parser = argparse.ArgumentParser(add_help=False)
    parser.add_argument("--corners", default="")
    known, _ = parser.parse_known_args(argv)
    names = [c.strip() for c in known.corners.split(",") if c.strip()]
    return list(names) if names else [None]


def run_node(factory: Callable[[str | None], Node], args: Sequence[str] | None = None) -> int:
    """Create the node once per corner of ``--corners`` (or once) and spin until SIGINT, SIGTERM or shutdown.

    Args:
        factory: Builds the node for a corner name, or for None (namespace from ``--ros-args``).
        args: The command line, as for ``rclpy.init``.

    Returns:
        The process exit code: 0, or 2 with a one-line error if a node's
        parameters are invalid.
    """
    rclpy.init(args=args)
    try:
        nodes = [factory(corner) for corner in corners_from_args(args)]
    except ModelError as err:
        print(f"error: {err}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    executor = EventsExecutor()
    for node in nodes:
        executor.add_node(node)
    stop = {"requested": False}

    def request_stop(signum: int, frame: FrameType | None) -> None:
        stop["requested"] = True

    signal.signal(signal.SIGINT, request_stop)
    signal.signal(signal.SIGTERM, request_stop)
    try:
        while rclpy.ok() and not stop["requested"] and not all(getattr(n, "finished", False) for n in nodes):
            executor.spin_once(timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    finally:
        for node in nodes:
            close = getattr(node, "close", None)
            if callable(close):
                close()
            executor.remove_node(node)
            node.destroy_node()
        rclpy.try_shutdown()
    return max(int(getattr(n, "exit_code", 0)) for n in nodes)
