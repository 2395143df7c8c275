"""What the recorder does with a message once it has it, apart from ROS: write it, or hold it, or stop.

Under ``use_sim_time`` a message's log time is its receive time on the simulated clock. What
arrives before the first ``/clock`` is held, up to :data:`EARLY_LIMIT` messages, and written in
order once the clock runs (past the limit, or if no clock ever comes, on the system clock, with a
warning): a log time of 0 among simulated epoch times would make a bag span 56 years.

A write that fails (disk full, file size limit) stops the recording: it is logged once, the
caller is told (it reports ERROR on ``/diagnostics``), and what follows is dropped, so that
nothing else in the graph is disturbed. The exit code is then 1.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Protocol

from rz_bag.errors import BagError
from rz_bag.writer import BagWriter

__all__ = ["EARLY_LIMIT", "Recording"]

EARLY_LIMIT = 10_000  # messages held under use_sim_time until the first /clock


class _Log(Protocol):
    def info(self, message: str) -> object: ...
    def warning(self, message: str) -> object: ...
    def error(self, message: str) -> object: ...


def _drop(channel_id: int, log_time_ns: int, data: bytes, publish_time_ns: int | None = None) -> None:
    """What writing becomes after a failure."""


class Recording:
    """Messages into ``writer``, each at ``now_ns()``; ``on_failure`` is called once writing has stopped."""

    def __init__(self, writer: BagWriter, now_ns: Callable[[], int], log: _Log, on_failure: Callable[[], None]) -> None:
        self.writer, self._now_ns, self._log, self._on_failure = writer, now_ns, log, on_failure
        self._write: Callable[[int, int, bytes], None] = writer.write
        self._early: list[tuple[int, bytes]] = []  # (channel, data) received before the simulated clock started
        self.failure: str | None = None
        self.exit_code = 0

    def record(self, channel: int, data: bytes) -> None:
        """Write one received message (or hold it while the simulated clock has not started)."""
        now = self._now_ns()
        if now <= 0:
            if len(self._early) < EARLY_LIMIT:
                self._early.append((channel, data))
                return
            self._log.warning(f"{EARLY_LIMIT} messages and no /clock yet: writing them on the system clock")
            now = time.time_ns()
        try:
            if self._early:
                self._flush_early(now)
            self._write(channel, now, data)
        except BagError as err:
            self.fail(str(err))

    def check_clock(self) -> None:
        """Once the clock has started, write what came before it (the recorder checks this while it discovers)."""
        if self._early and self._now_ns() > 0:
            try:
                self._flush_early(self._now_ns())
            except BagError as err:
                self.fail(str(err))

    def _flush_early(self, now: int) -> None:
        early, self._early = self._early, []
        for channel, data in early:
            self._write(channel, now, data)

    def fail(self, reason: str, report: bool = True) -> None:
        """Stop recording after a write error: log it once, tell the caller (unless shutting down), drop the rest."""
        self._write = _drop
        self.failure = reason
        self.exit_code = 1
        self._log.error(f"recording stopped: {reason}")
        if report:
            self._on_failure()

    def close(self) -> None:
        """Write what is held and finalize the bag (idempotent); a bag that cannot be finalized sets exit code 1."""
        if self._early:
            now = self._now_ns()
            if now <= 0:
                self._log.warning(f"no /clock came: {len(self._early)} messages written on the system clock")
            try:
                self._flush_early(now if now > 0 else time.time_ns())
            except BagError as err:
                self.fail(str(err), report=False)  # at shutdown the context may be gone: the bag comes first
        try:
            info = self.writer.close()
        except BagError as err:
            if self.failure is None or "rz bag repair" in str(err):
                self._log.error(str(err))
            self.exit_code = 1
            return
        self._log.info(f"closed {self.writer.directory}: {info.message_count} messages")
