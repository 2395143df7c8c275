"""The live status of a running graph, as one line: what ``rz graph`` prints while it runs.

Everything here is pure (no rclpy): :class:`LiveState` folds the ``/diagnostics`` statuses the
nodes already publish (:class:`Reading`, decoded by :mod:`rz_bringup.live_status`) into
per-corner figures, :func:`status_line` formats them, and :class:`StatusPrinter` writes the
line: rewritten in place once a second on a terminal, as plain lines every 10 s otherwise.

What the line shows, per corner: the travel samples the observer used (``accepted``) and
those lost (``missing samples`` in stamp gaps plus every refused sample), then the level of
each of the monitor's alarms, bearing/traction/steering; the observer's input level only
when it is not OK; the vehicle's load-balance level if a node reports one; and the bag's
size and file count::

    [######----] 12.0/20 s | fl 12.0k -0 OK/OK/WARN | fr 12.0k -0 OK/OK/OK | bag 3.1 MiB, 1 file
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import IO, NamedTuple

from rz_model.levels import Level
from rz_model.monitoring.alarms import BOUNDARIES
from rz_model.pipelines.monitor_pipeline import TASKS

__all__ = ["LEGEND", "CornerState", "LiveState", "Reading", "StatusPrinter", "progress_bar", "status_line"]

LEGEND = "status: corner, samples used, -lost, alarm levels bearing/traction/steering"
_INPUT = "travel input"
_BALANCE = "load balance"
_BAG = "bag"
_BAR = 10


class Reading(NamedTuple):
    """One ``diagnostic_msgs/DiagnosticStatus``: status name, corner, level, key-value pairs."""

    name: str
    hardware_id: str
    level: int
    values: Mapping[str, str]


def _count(values: Mapping[str, str], key: str) -> int:
    try:
        return int(float(values.get(key, "0")))
    except ValueError:
        return 0


@dataclass
class CornerState:
    """The latest figures of one corner."""

    samples: int = 0
    lost: int = 0
    input_level: int | None = None
    alarms: dict[str, int] = field(default_factory=dict)


@dataclass
class LiveState:
    """The latest status of every corner, the load balance and the recorder."""

    corners: tuple[str, ...]
    per_corner: dict[str, CornerState] = field(default_factory=dict)
    balance: int | None = None
    bag_level: int | None = None
    bag_messages: int = 0

    def __post_init__(self) -> None:
        for corner in self.corners:
            self.per_corner.setdefault(corner, CornerState())

    def update(self, reading: Reading) -> None:
        """Take one status; names are ``"<node>: <task>"`` (diagnostic_updater's contract)."""
        task = reading.name.rsplit(": ", 1)[-1]
        if reading.hardware_id:  # a vehicle node's task under use_fqn: "<corner> <task>"
            task = task.removeprefix(f"{reading.hardware_id} ")
        corner = self.per_corner.get(reading.hardware_id)
        if task == _BALANCE:
            self.balance = reading.level
        elif task == _BAG:
            self.bag_level = reading.level
            self.bag_messages = max(self.bag_messages, _count(reading.values, "messages"))
        elif corner is None:
            return
        elif task == _INPUT:
            corner.input_level = reading.level
            if "accepted" in reading.values:
                corner.samples = _count(reading.values, "accepted")
                corner.lost = _count(reading.values, "missing samples") + sum(
                    _count(reading.values, k) for k in reading.values if k.startswith("refused: "))
        elif task in _ALARM_TASKS:
            corner.alarms[_ALARM_TASKS[task]] = reading.level

    def drive_time(self, rate_hz: float) -> float:
        """Seconds of drive the samples cover: the furthest corner's samples over the rate."""
        return max((c.samples for c in self.per_corner.values()), default=0) / rate_hz


_ALARM_TASKS = {task: boundary for boundary, task in TASKS.items()}


def _level(level: int | None) -> str:
    return "-" if level is None else Level(level).name


def _samples(n: int) -> str:
    return f"{n}" if n < 10_000 else f"{n / 1e3:.1f}k" if n < 10_000_000 else f"{n / 1e6:.1f}M"


def _size(n: int) -> str:
    for unit, scale in (("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if n >= scale:
            return f"{n / scale:.1f} {unit}"
    return f"{n} B"


def progress_bar(fraction: float, width: int = _BAR) -> str:
    """``[####------]`` for a fraction in [0, 1] (clipped)."""
    filled = round(min(max(fraction, 0.0), 1.0) * width)
    return "[" + "#" * filled + "-" * (width - filled) + "]"


def status_line(state: LiveState, elapsed: float, duration: float | None, bag_bytes: int | None,
                bag_files: int = 0, width: int | None = None) -> str:
    """The status as one line.

    Args:
        state: The latest statuses.
        elapsed: Seconds of drive so far.
        duration: The drive's length [s] (a progress bar), or None for a drive until stopped.
        bag_bytes: The bag's size so far, or None when not recording.
        bag_files: Its number of files.
        width: The terminal's columns: the bar goes first, then the line is cut, so that it
            never wraps (a wrapped line cannot be rewritten in place); None for no limit.
    """
    parts = []
    for corner in state.corners:
        c = state.per_corner[corner]
        levels = "/".join(_level(c.alarms.get(b)) for b in BOUNDARIES)
        text = f"{corner} {_samples(c.samples)} -{c.lost} {levels}"
        if c.input_level not in (None, Level.OK):
            text += f" input {_level(c.input_level)}"
        parts.append(text)
    if state.balance is not None:
        parts.append(f"balance {_level(state.balance)}")
    if bag_bytes is not None:
        files = f", {bag_files} file{'s' if bag_files != 1 else ''}" if bag_files else ""
        failed = f" {_level(state.bag_level)}" if state.bag_level not in (None, Level.OK) else ""
        parts.append(f"bag {_size(bag_bytes)}{files}{failed}")
    head = f"{elapsed:.0f} s" if duration is None else f"{min(elapsed, duration):.1f}/{duration:g} s"
    line = " | ".join([head, *parts])
    if duration is not None:
        with_bar = f"{progress_bar(elapsed / duration)} {line}"
        if width is None or len(with_bar) < width:
            return with_bar
    return line if width is None else line[: max(width - 1, 0)]


class StatusPrinter:
    """Writes status lines: in place on a terminal, as plain lines at a lower rate otherwise.

    Args:
        out: The stream.
        tty: Whether ``out`` is a terminal (``out.isatty()``).
        period: Seconds between lines on a terminal.
        plain_period: Seconds between lines when not a terminal.
    """

    def __init__(self, out: IO[str], tty: bool, period: float = 1.0, plain_period: float = 10.0) -> None:
        self.out = out
        self.tty = tty
        self.period = period if tty else plain_period
        self._next: float | None = None
        self._open = False  # a rewritten line is on screen without its newline

    def due(self, now: float) -> bool:
        """Whether a line is due at ``now`` (monotonic seconds); the first one is due a period after the first call."""
        if self._next is None:
            self._next = now + self.period
        return now >= self._next

    def show(self, line: str, now: float) -> None:
        """Write ``line`` and schedule the next one."""
        self._next = now + self.period
        if self.tty:
            self.out.write("\r" + line + "\x1b[K")  # carriage return, the line, erase what is left of the old one
            self._open = True
        else:
            self.out.write(line + "\n")
        self.out.flush()

    def finish(self, line: str | None = None) -> None:
        """End the status: on a terminal, the last line stays, followed by a newline, before what comes next."""
        if line is not None:
            if self.tty:
                self.out.write("\r" + line + "\x1b[K")
                self._open = True
            else:
                self.out.write(line + "\n")
        if self._open:
            self.out.write("\n")
            self._open = False
        self.out.flush()
