"""The monitor's inputs in stamp order, whatever order they arrive in (lockstep).

The monitor joins three streams by stamp: R_z (from the observer), its 1-sigma (the observer
again, on a second topic) and the peak-friction windows (from the simulator). Each topic arrives
in order, but two topics need not: a sample that DDS resends (reliable QoS, on a loaded machine)
arrives after the other topic's later ones. Taken on arrival, a sigma after its R_z leaves that
sample to the fixed-sigma fallback, and a friction window after the R_z it precedes is applied
one sample late: the margins, and an alarm near its threshold, would then depend on the load of
the machine.

:class:`StampJoin` holds each R_z sample until its inputs are in: the sigma of its stamp, and a
friction window stamped at or after it (the friction topic is in order, so every window before
it is in too). A side stream is waited for once it has begun (its first message is in) and while
it has a publisher (the node says which, each call). A sample whose inputs never come (the
friction of a drive's last few samples) goes on once the followed clock is ``flush_after`` past
its stamp. :class:`~rz_model.pipelines.monitor_pipeline.MonitorPipeline` then sees
exactly what the block path (``rz analyze``) computes from the bag. Lockstep only: in real
time, holding a sample for the next friction window would add up to one window (10 ms) of
latency to the margins.
"""

from __future__ import annotations

from collections import deque
from typing import NamedTuple

__all__ = ["Released", "StampJoin"]


class Released(NamedTuple):
    """An R_z sample that goes on to the monitor (:class:`StampJoin`): ``stamp_ns``, its stamp [ns], and
    ``r_z``, its R_z [N]; held until then."""

    stamp_ns: int
    r_z: float


class StampJoin:
    """R_z samples released once their sigma and the friction up to their stamp have arrived."""

    def __init__(self, flush_after_s: float = 1.0) -> None:
        """``flush_after_s``: simulated time [s] past a sample's stamp after which it goes on without them."""
        self.flush_after_ns = round(flush_after_s * 1e9)
        self._held: deque[Released] = deque()
        self._sigmas: set[int] = set()  # stamps whose sigma arrived while their R_z is held or not yet in
        self.friction_ns: int | None = None  # the latest friction window's stamp
        self.sigma_seen = False  # whether a sigma has arrived
        self.flushed = 0  # samples released by the clock, without their inputs

    @property
    def held(self) -> int:
        """Samples waiting for their inputs."""
        return len(self._held)

    def step(self, stamp_ns: int, r_z: float, sigma_expected: bool, friction_expected: bool) -> list[Released]:
        """Take one R_z sample; return the samples (stamp [ns], R_z [N]) that go on now, in stamp order."""
        self._held.append(Released(stamp_ns, r_z))
        return self._release(sigma_expected, friction_expected)

    def sigma(self, stamp_ns: int, sigma_expected: bool, friction_expected: bool) -> list[Released]:
        """The sigma of ``stamp_ns`` arrived (hand it to the pipeline before the samples released here)."""
        self._sigmas.add(stamp_ns)
        self.sigma_seen = True
        return self._release(sigma_expected, friction_expected)

    def friction(self, stamp_ns: int, sigma_expected: bool, friction_expected: bool) -> list[Released]:
        """A friction window stamped ``stamp_ns`` arrived (hand it to the pipeline first, as for the sigma)."""
        self.friction_ns = stamp_ns if self.friction_ns is None else max(self.friction_ns, stamp_ns)
        return self._release(sigma_expected, friction_expected)

    def clock(self, now_ns: int, sigma_expected: bool, friction_expected: bool) -> list[Released]:
        """The followed clock moved on to ``now_ns``: release what waited ``flush_after`` past its stamp."""
        out = self._release(sigma_expected, friction_expected)
        while self._held and self._held[0].stamp_ns <= now_ns - self.flush_after_ns:
            held = self._held.popleft()
            self.flushed += 1
            out.append(held)
            self._sigmas.discard(held.stamp_ns)
        return out

    def _release(self, sigma_expected: bool, friction_expected: bool) -> list[Released]:
        out = []
        while self._held:
            head = self._held[0]
            if sigma_expected and head.stamp_ns not in self._sigmas:
                break
            if friction_expected and (self.friction_ns is None or self.friction_ns < head.stamp_ns):
                break
            self._held.popleft()
            out.append(head)
        if out:  # R_z comes in stamp order: no sigma at or before the last one released is needed again
            last = out[-1].stamp_ns
            self._sigmas = {s for s in self._sigmas if s > last}
        return out
