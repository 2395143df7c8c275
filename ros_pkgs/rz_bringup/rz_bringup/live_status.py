"""The live status of a running graph, from what its nodes already publish on ``/diagnostics``.

A runner waits through :meth:`LiveStatus.wait` instead of ``time.sleep``: it spins one
subscription to ``/diagnostics`` (the observer's, monitor's, recorder's and load balance's
statuses, a few messages a second per corner; no per-sample topic) and prints the line of
:mod:`rz_bringup.status_line` when it is due::

    with LiveStatus(corners, sys.stdout, discovery, duration=20.0, rate_hz=1000.0, bag=bag) as status:
        while running():
            status.wait(0.1)
    # the last line stays on screen, ended with a newline, before the summary

With ``quiet`` it prints nothing and starts no ROS node: ``wait`` is ``time.sleep``.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import time
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

from rz_bringup.status_line import LiveState, Reading, StatusPrinter, status_line

if TYPE_CHECKING:
    from types import TracebackType

    from rz_bringup.discovery import Discovery

__all__ = ["LiveStatus", "bag_size"]


def bag_size(bag: Path) -> tuple[int, int]:
    """(bytes, files) of the bag's MCAP files so far; (0, 0) before the recorder has created it."""
    total = files = 0
    with contextlib.suppress(OSError), os.scandir(bag) as entries:
        for entry in entries:
            if entry.name.endswith(".mcap"):
                with contextlib.suppress(OSError):
                    total += entry.stat().st_size
                    files += 1
    return total, files


@contextlib.contextmanager
def _environment(values: Mapping[str, str]) -> Iterator[None]:
    """``values`` in os.environ while rcl reads them (at init), then the environment as it was."""
    saved = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


class LiveStatus:
    """Listens to ``/diagnostics`` in the graph's domain and prints the status line.

    Args:
        corners: The corners of the graph.
        out: Where to print; a terminal gets a line rewritten every second, anything
            else a plain line every 10 s.
        discovery: The graph's domain and discovery range; the listener joins them.
        duration: The drive's length [s] for the progress bar, or None (until stopped).
        rate_hz: The travel rate; with it, the drive's time is the samples' (a simulated
            drive starts once its nodes have met), else the wall time since the start.
        bag: The bag directory whose size is shown, or None.
        quiet: Print nothing, listen to nothing.
        tty: Override ``out.isatty()``.
    """

    def __init__(self, corners: tuple[str, ...], out: IO[str], discovery: Discovery, *,
                 duration: float | None = None, rate_hz: float | None = None, bag: Path | None = None,
                 quiet: bool = False, tty: bool | None = None) -> None:
        self.state = LiveState(tuple(corners))
        self._duration = duration
        self._rate_hz = rate_hz
        self._bag = bag
        self._quiet = quiet
        self._start = time.monotonic()
        self._printer = StatusPrinter(out, out.isatty() if tty is None else tty)
        self._context: Any = None
        self._executor: Any = None
        if not quiet:
            self._listen(discovery)

    def _listen(self, discovery: Discovery) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        from rz_ros.qos import DIAGNOSTICS_QOS
        from rz_ros.topics import DIAGNOSTICS

        def on_diagnostics(msg: DiagnosticArray) -> None:
            for s in msg.status:
                self.state.update(Reading(s.name, s.hardware_id, int.from_bytes(s.level),
                                          {kv.key: kv.value for kv in s.values}))

        context = Context()
        with _environment(discovery.environment):  # the range rcl reads, as the children's
            # The runner's own SIGINT/SIGTERM handlers stay: rclpy must not install its own.
            rclpy.init(context=context, domain_id=discovery.domain_id,
                       signal_handler_options=SignalHandlerOptions.NO)
        self._context = context
        node = rclpy.create_node("rz_status", context=context, enable_rosout=False,
                                 start_parameter_services=False)
        node.create_subscription(DiagnosticArray, DIAGNOSTICS, on_diagnostics, DIAGNOSTICS_QOS)
        self._executor = SingleThreadedExecutor(context=context)
        self._executor.add_node(node)

    def __enter__(self) -> LiveStatus:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 traceback: TracebackType | None) -> None:
        self.close(final=exc_type is None)

    def elapsed(self) -> float:
        """Seconds of drive so far."""
        if self._rate_hz is not None and any(c.samples for c in self.state.per_corner.values()):
            return self.state.drive_time(self._rate_hz)
        return 0.0 if self._rate_hz is not None else time.monotonic() - self._start

    def line(self) -> str:
        """The status line now."""
        size, files = bag_size(self._bag) if self._bag is not None else (None, 0)
        width = shutil.get_terminal_size().columns if self._printer.tty else None
        return status_line(self.state, self.elapsed(), self._duration, size, files, width)

    def wait(self, seconds: float) -> None:
        """Take the statuses that arrive for ``seconds``, printing the line when it is due."""
        if self._quiet:
            time.sleep(seconds)
            return
        deadline = time.monotonic() + seconds
        while (remaining := deadline - time.monotonic()) > 0:
            self._executor.spin_once(timeout_sec=remaining)
        now = time.monotonic()
        if self._printer.due(now):
            self._printer.show(self.line(), now)

    def close(self, final: bool = True) -> None:
        """Print the last figures (``final``), end the line, and leave the domain; idempotent."""
        if self._context is None:
            return
        self._printer.finish(self.line() if final else None)
        from rclpy.utilities import try_shutdown

        if self._executor is not None:
            self._executor.shutdown()
        try_shutdown(context=self._context)
        self._context = None
