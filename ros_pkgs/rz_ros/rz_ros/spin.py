"""Running nodes: the EventsExecutor, clean shutdown on SIGINT and SIGTERM, one-line start-up errors.

``EventsExecutor.spin()`` in this rclpy (7.1.6 wheels) blocks without
dispatching.  ``spin_until_future_complete`` works, and keeps the event loop
in C++: about 10 us per message cheaper than calling ``spin_once`` in a
Python loop.  It runs in 0.2 s slices so that a signal or a finished node is
noticed promptly.
"""

from __future__ import annotations

import argparse
import gc
import signal
import sys
from collections.abc import Callable, Sequence
from types import FrameType

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.experimental.events_executor import EventsExecutor
from rclpy.node import Node
from rclpy.task import Future
from rclpy.utilities import ok, remove_ros_args, try_shutdown

from rz_model.errors import ModelError
from rz_ros.lifecycle import ManagedNode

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


def _all_finished(nodes: Sequence[Node]) -> bool:
    return all(getattr(n, "finished", False) for n in nodes)


def run_node(factory: Callable[[str | None], Node | Sequence[Node]], args: Sequence[str] | None = None,
             startup_errors: tuple[type[Exception], ...] = (ModelError,), startup_status: int = 2,
             done: Callable[[Sequence[Node]], bool] | None = None,
             prepare: Callable[[], None] | None = None) -> int:
    """Create the node once per corner of ``--corners`` (or once) and spin until SIGINT, SIGTERM or shutdown.

    ``factory`` may build several nodes for a corner (``rz_bringup.composed`` hosts every role
    of the graph in one process); all of them share one executor.

    A managed node (:class:`~rz_ros.lifecycle.ManagedNode`) with ``autostart`` is configured and
    activated before spinning; a refused configuration is a start-up error like one of ``factory``.

    Args:
        factory: Builds the node for a corner name, or for None (namespace from ``--ros-args``).
        args: The command line, as for ``rclpy.init``.
        startup_errors: Exceptions from ``factory`` that mean "refused to start".
        startup_status: Exit status for those.
        done: Says, given the nodes, when the process has finished its work; by default once every
            node has a true ``finished`` (a simulator at the end of its drive, a finalized managed node).
        prepare: Called once every node is built, before the managed ones start (configure, activate).

    Returns:
        The process exit code: 0, the largest ``exit_code`` of the nodes, or
        ``startup_status`` with a one-line error if a node refused to start.
    """
    rclpy.init(args=None if args is None else list(args))
    try:
        built = [factory(corner) for corner in corners_from_args(args)]
    except startup_errors as err:
        print(f"error: {err}", file=sys.stderr)
        try_shutdown()
        return startup_status
    nodes = [n for b in built for n in ([b] if isinstance(b, Node) else b)]
    finished = done or _all_finished
    if prepare is not None:
        prepare()
    refused = [n for n in nodes if isinstance(n, ManagedNode) and not n.start()]
    if refused:
        print(f"error: {refused[0].configure_error or 'configure failed'}", file=sys.stderr)
        for node in nodes:
            node.destroy_node()
        try_shutdown()
        return startup_status
    executor = EventsExecutor()
    for node in nodes:
        executor.add_node(node)
    # What start-up built (modules, the model, message types) lives as long as the process:
    # taking it out of the collector's reach keeps full collections short on the 1 kHz path.
    gc.collect()
    gc.freeze()
    stopped = Future()

    def request_stop(signum: int, frame: FrameType | None) -> None:
        if not stopped.done():
            stopped.set_result(signum)

    signal.signal(signal.SIGINT, request_stop)  # after creating the executor, which installs its own
    signal.signal(signal.SIGTERM, request_stop)
    try:
        while ok() and not stopped.done() and not finished(nodes):
            executor.spin_until_future_complete(stopped, timeout_sec=0.2)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for node in nodes:
            close = getattr(node, "close", None)
            if callable(close):
                close()
            executor.remove_node(node)
            node.destroy_node()
        try_shutdown()
    return max(int(getattr(n, "exit_code", 0)) for n in nodes)
