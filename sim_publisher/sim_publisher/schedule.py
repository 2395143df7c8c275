"""When the simulator may publish its next samples: the pace, and in lockstep the consumers' progress.

Pure code (no rclpy): :class:`~sim_publisher.corner_sim.Simulation` asks it, the tests call it
directly.

* :class:`Pace` counts the samples due after some wall time at a real-time factor (0: as fast
  as the consumers allow), never more than ``max_burst`` at one wake-up, never past the drive.
* :class:`LockstepGate` holds, in lockstep, the progress each consumer has reported (the
  index of the last sample it has finished with, -1 once it is ready for the first one) and
  lets the simulator run at most ``window`` samples ahead of the slowest. It names the
  consumer it waits on (upstream first), and says when one has made no progress for ``timeout`` seconds.

Sample ``k`` of a drive is stamped ``t0 + k / rate_hz``; :func:`sample_index` turns a stamp back
into ``k``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

__all__ = ["LockstepGate", "Pace", "sample_index", "window_samples"]


def sample_index(stamp_ns: int, start_ns: int, step_ns: int) -> int:
    """The index of the sample stamped ``stamp_ns`` on the grid ``start_ns + k * step_ns`` (rounded)."""
    return (stamp_ns - start_ns + step_ns // 2) // step_ns


@dataclass(frozen=True)
class Pace:
    """How many samples are due, from the real-time factor, the drive's length and the burst cap.

    Args:
        rate_hz: Samples per simulated second.
        real_time_factor: Simulated seconds per wall second; 0 = no pace (as many as allowed).
        total: Samples in the drive, or None for no end.
        max_burst: At most this many samples at one wake-up.
    """

    rate_hz: float
    real_time_factor: float
    total: int | None
    max_burst: int

    def due(self, elapsed: float, sent: int) -> int:
        """The number of samples to publish now, ``elapsed`` wall seconds after the start, ``sent`` already out."""
        if self.real_time_factor > 0.0:
            wanted = int(elapsed * self.real_time_factor * self.rate_hz) + 1
        else:
            wanted = sent + self.max_burst
        if self.total is not None:
            wanted = min(wanted, self.total)
        return max(0, min(wanted - sent, self.max_burst))


class LockstepGate:
    """The consumers' progress, and how far ahead of the slowest the simulator may run.

    Args:
        consumers: The consumers' names, upstream first (an observer before its monitor), so that
            :meth:`waiting_on` names the one that holds the others up.
        window: Samples the simulator may publish beyond the slowest consumer's progress (>= 1).
        timeout: Wall seconds without progress after which :meth:`stalled` is true.
        now: The wall clock at creation [s]: the first wait is counted from here.
    """

    def __init__(self, consumers: Sequence[str], window: int, timeout: float, now: float) -> None:
        if not consumers:
            raise ValueError("lockstep needs at least one consumer")
        if window < 1:
            raise ValueError(f"lockstep window must be at least 1 sample, got {window}")
        self.window = window
        self.timeout = timeout
        self.progress: dict[str, int | None] = dict.fromkeys(consumers)
        self._slowest: int | None = None
        self._moved_at = now

    def report(self, consumer: str, index: int, now: float) -> bool:
        """Take a consumer's progress (sample ``index`` done; -1: ready); True if the slowest moved on."""
        if consumer not in self.progress:
            return False
        previous = self.progress[consumer]
        if previous is not None and index <= previous:
            return False
        self.progress[consumer] = index
        slowest = self.slowest
        if slowest is not None and (self._slowest is None or slowest > self._slowest):
            self._slowest = slowest
            self._moved_at = now
            return True
        return False

    @property
    def slowest(self) -> int | None:
        """The progress of the slowest consumer, or None while one has not reported at all."""
        values = self.progress.values()
        return None if any(v is None for v in values) else min(v for v in values if v is not None)

    def ready(self) -> bool:
        """Every consumer has reported (each is ready for the first sample)."""
        return self.slowest is not None

    def limit(self) -> int:
        """How many samples may have been published: ``window`` beyond the slowest consumer's progress."""
        slowest = self.slowest
        return 0 if slowest is None else slowest + 1 + self.window

    def caught_up(self, last: int) -> bool:
        """Every consumer is done with sample ``last``."""
        slowest = self.slowest
        return slowest is not None and slowest >= last

    def waiting_on(self, last: int | None = None) -> tuple[str, int | None]:
        """The consumer that holds the others up, and its progress.

        With ``last`` (the last sample published): the first consumer, upstream first, that is not done
        with it. A downstream consumer follows its upstream's progress, so when an upstream one stops,
        those after it stop too, some further behind (a recorder still writing what came before): the
        upstream one is the cause. Without ``last``, or if every consumer is done with it: the first at
        the slowest progress.
        """
        slowest = self.slowest
        if last is not None:
            for name, index in self.progress.items():
                if index is None or index < last:
                    return name, index
        for name, index in self.progress.items():
            if index is None or index == slowest:
                return name, index
        raise AssertionError("unreachable: some consumer holds the minimum")

    def stalled(self, now: float, timeout: float | None = None) -> bool:
        """No progress of the slowest consumer for ``timeout`` (default: the gate's) wall seconds."""
        return now - self._moved_at > (self.timeout if timeout is None else timeout)

    def waited(self, now: float) -> float:
        """Wall seconds since the slowest consumer last moved on."""
        return max(0.0, now - self._moved_at)


def window_samples(window: float, rate_hz: float, depth: int) -> int:
    """The lockstep window in samples: ``window`` seconds at ``rate_hz``, at least 2, below half ``depth``."""
    return int(min(max(2, math.floor(window * rate_hz + 0.5)), depth // 2))

