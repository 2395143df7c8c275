"""Checks on the travel samples an observer receives, and on the estimates it would publish.

A vehicle stack acts on R_z, so a sample the observer cannot vouch for is
refused rather than estimated from.  :class:`TravelInputGuard` judges each
sample (its joint entry, its values, and its stamp against the previous
accepted one) and says whether to use it and whether the estimator must
restart first; :class:`InputHealth` keeps the record that becomes the
observer's ``/diagnostics`` status.  Both are plain Python, driven by
:class:`rz_model.pipelines.observer_pipeline.ObserverPipeline`, which the node, ``rz analyze``,
the sweeps and the tests all call.

Rules (the stamp step ``s`` is measured from the last accepted sample, ``dt`` = 1 / rate_hz):

* a missing or non-matching joint name, an empty position, a missing damper
  force where the mode needs it, a non-finite travel
  or damper force, ``|L| > travel_limit``, ``|F_sd| > force_limit * R_z,s``, a zero or negative stamp, and a
  stamp equal to or before the last accepted one are refused;
* ``s > max_gap * dt`` is a dropout: the sample is used, after a restart; a dropout of at most
  ``bridge_time`` whose step stays on the grid (a whole number of samples missing) is bridged
  instead: the estimator predicts through the missing samples and goes on (a Kalman filter
  needs no restart for a few lost messages; a restart withholds the estimate while it settles);
* one step more than ``rate_tolerance * dt`` off ``dt`` is used as is, and an
  off-grid step followed by one that makes up for it is jitter; the same
  off-grid step twice in a row means the sender's rate is not ``rate_hz``: a
  rate mismatch, and the sample is used after a restart (the discretised model
  holds for ``dt`` only, so nothing from a foreign rate settles into a
  published estimate);
* ``RESYNC`` refused stamps in a row that keep a grid of their own (a sender
  whose clock restarted, or a last accepted stamp far in the future) become
  the new timeline, after a restart;
* an estimate with ``|R_z - R_z,s| > reaction_limit * R_z,s`` or non-finite is
  not published, and the estimator restarts.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum
from typing import ClassVar, NamedTuple

import numpy as np

from rz_model.levels import Level, is_stale, silence
from rz_model.parameters.params import ValidatedParams, ranged

__all__ = ["Fault", "InputHealth", "InputLimits", "TravelInputGuard", "Verdict", "joint_index"]


class Fault(Enum):
    """Why a sample was refused, or why the estimate restarted."""

    MALFORMED = "malformed message"
    NO_POSITION = "empty position array"
    NO_JOINT_NAME = "missing joint name"
    WRONG_JOINT = "wrong joint name"
    NON_FINITE = "non-finite value"
    OUT_OF_RANGE = "travel out of range"
    FORCE_OUT_OF_RANGE = "damper force out of range"
    ZERO_STAMP = "zero or negative stamp"
    DUPLICATE_STAMP = "duplicate stamp"
    BACKWARDS_STAMP = "stamp went backwards"
    NO_EFFORT = "missing damper force"
    GAP = "dropout"
    RATE_MISMATCH = "sample-rate mismatch"
    TIMELINE_RESET = "stamps restarted"
    IMPLAUSIBLE_ESTIMATE = "implausible estimate"


#: Faults after which the sample is still used (the estimator restarts first).
RESTARTS = frozenset({Fault.GAP, Fault.RATE_MISMATCH, Fault.TIMELINE_RESET})

#: Consecutive samples on a grid of their own, behind the last accepted stamp, that make a new timeline.
RESYNC = 10


@dataclass(frozen=True)
class InputLimits(ValidatedParams):
    """What the observer accepts as a travel sample, and as an estimate worth publishing."""

    PREFIX: ClassVar[str] = "input"

    max_gap: float = ranged(1.5, 1.0, 1e6, low_open=True, unit="samples",
                            doc="a stamp step above this many sample intervals is a dropout: restart")
    bridge_time: float = ranged(0.005, 0.0, 1.0, unit="s",
                                doc="a dropout of at most this long (whole samples missing) is bridged by "
                                    "prediction instead of a restart; 0: every dropout restarts")
    rate_tolerance: float = ranged(0.1, 0.0, 0.5, low_open=True, unit="1",
                                   doc="a stamp step off 1/rate_hz by more than this fraction is off-grid")
    travel_limit: float = ranged(0.5, 0.0, 10.0, low_open=True, unit="m",
                                 doc="|L| above this is not a physical travel: refused")
    # The ideal actuator of eq 20 (no force limit) reaches 39 R_z,s on class H at 80 km/h (20 s, seed 0).
    force_limit: float = ranged(100.0, 0.0, 1e3, low_open=True, unit="1",
                                doc="|F_sd| above this many R_z,s is not a physical applied damper force: refused")
    reaction_limit: float = ranged(10.0, 0.0, 1e3, low_open=True, unit="1",
                                   doc="|R_z - R_z,s| above this many R_z,s is not believed: withheld")
    stale_timeout: float = ranged(0.5, 0.01, 60.0, unit="s", doc="no accepted sample for this long -> STALE")
    fault_hold: float = ranged(1.0, 0.0, 60.0, unit="s", doc="a fault keeps the status at WARN for this long")


class Verdict(NamedTuple):
    """What to do with one sample."""

    use: bool
    restart: bool
    fault: Fault | None
    detail: str
    bridge: int = 0  # missing samples to predict through before this one (a bridged dropout)


_OK = Verdict(True, False, None, "")


def joint_index(names: Sequence[str], positions: int, efforts: int, joint: str,
                needs_force: bool = False) -> tuple[int, int | None] | Verdict:
    """Where ``joint``'s travel and damper force sit in a JointState's arrays, or the refusing verdict.

    A JointState may carry several joints; the entry is found by name, and a
    message without names is refused, since nothing says which joint it measures.
    With ``needs_force`` (semi-active and active suspensions, whose eq 19 needs the
    applied F_sd) a missing effort is refused too; otherwise the force index is None
    and the force reads as 0 N.  Only the names and the array lengths decide, so one
    answer holds for every message of a block that shares them.

    Args:
        names: The message's joint names.
        positions: Length of its position array.
        efforts: Length of its effort array.
        joint: The joint this observer estimates.
        needs_force: Whether the mode needs the applied damper force.
    """
    if not positions:
        return Verdict(False, False, Fault.NO_POSITION, "JointState has no position")
    if not names:
        return Verdict(False, False, Fault.NO_JOINT_NAME, f"JointState has no name; expected '{joint}'")
    try:
        i = list(names).index(joint)
    except ValueError:
        shown = ", ".join(repr(n[:40]) for n in names[:3]) + (", ..." if len(names) > 3 else "")
        return Verdict(False, False, Fault.WRONG_JOINT, f"JointState names {shown}, expected '{joint}'")
    if i >= positions:
        return Verdict(False, False, Fault.NO_POSITION, f"JointState has {positions} positions for {len(names)} names")
    if i < efforts:
        return i, i
    if needs_force:
        return Verdict(False, False, Fault.NO_EFFORT,
                       f"JointState has {efforts} efforts for {len(names)} names; the applied F_sd is needed")
    return i, None


class TravelInputGuard:
    """Judges each travel sample of one corner against the previous accepted one.

    Args:
        limits: The acceptance rules.
        rate_hz: The sample rate the estimator was built for [Hz].
        static_reaction: The corner's R_z,s [N], the scale of ``force_limit``.
    """

    def __init__(self, limits: InputLimits, rate_hz: float, static_reaction: float) -> None:
        self.limits = limits
        self.rate_hz = float(rate_hz)
        self.force_bound = limits.force_limit * float(static_reaction)  # [N]
        self._dt_ns = 1e9 / self.rate_hz
        self._gap_ns = limits.max_gap * self._dt_ns
        self._bridge_ns = limits.bridge_time * 1e9 + 1.0  # a nanosecond of slack for the float
        self._tolerance_ns = limits.rate_tolerance * self._dt_ns
        self.last_ns: int | None = None
        self.jitter = 0  # off-grid stamps taken as jitter (the next step made up for them)
        self.missing = 0  # samples missing in the dropouts (stamp gaps) seen so far
        self._off_step: int | None = None  # the last accepted step, if it was off the configured interval
        self._behind: list[int] = []  # refused earlier stamps that keep a grid of their own

    def continue_from(self, other: TravelInputGuard) -> None:
        """Take over another guard's reference stamp (after a reconfiguration)."""
        self.last_ns, self._off_step, self.jitter = other.last_ns, other._off_step, other.jitter
        self.missing = other.missing

    def _on_grid(self, step: int) -> bool:
        return abs(step - self._dt_ns) <= self._tolerance_ns

    def step(self, stamp_ns: int, travel: float, force: float) -> Verdict:
        """Judge one sample; an accepted one becomes the reference for the next stamp step."""
        if not (math.isfinite(travel) and math.isfinite(force)):
            return Verdict(False, False, Fault.NON_FINITE, f"travel {travel!r} m, damper force {force!r} N")
        if abs(travel) > self.limits.travel_limit:
            return Verdict(False, False, Fault.OUT_OF_RANGE,
                           f"travel {travel:.6g} m outside +-{self.limits.travel_limit:g} m")
        if abs(force) > self.force_bound:
            return Verdict(False, False, Fault.FORCE_OUT_OF_RANGE,
                           f"damper force {force:.6g} N outside +-{self.limits.force_limit:g} R_z,s "
                           f"= +-{self.force_bound:.6g} N")
        if stamp_ns <= 0:
            return Verdict(False, False, Fault.ZERO_STAMP, f"stamp {stamp_ns / 1e9:.9f} s")
        last = self.last_ns
        if last is None:
            self.last_ns = stamp_ns
            return _OK
        step = stamp_ns - last
        if step <= 0:
            return self._behind_last(stamp_ns, step)
        self._behind = []
        self.last_ns = stamp_ns
        if self._on_grid(step):
            self._off_step = None
            return _OK
        previous, self._off_step = self._off_step, step
        if previous is not None and abs(previous + step - 2 * self._dt_ns) <= self._tolerance_ns:
            self._off_step = None  # a late stamp and an early one: jitter, the interval is right
            return _OK
        repeated = previous is not None and abs(step - previous) <= self._tolerance_ns
        if repeated:
            return Verdict(True, True, Fault.RATE_MISMATCH,
                           f"sample interval {step / 1e6:.3f} ms, rate_hz {self.rate_hz:g} expects "
                           f"{self._dt_ns / 1e6:.3f} ms")
        if step > self._gap_ns:
            missing = max(round(step / self._dt_ns) - 1, 0)
            self.missing += missing
            where = f"{missing} samples missing before {stamp_ns / 1e9:.6f} s"
            if (missing * self._dt_ns <= self._bridge_ns
                    and abs(step - (missing + 1) * self._dt_ns) <= self._tolerance_ns):
                return Verdict(True, False, Fault.GAP, f"{where}, bridged by prediction", missing)
            return Verdict(True, True, Fault.GAP, where)
        self.jitter += 1  # one off-grid step: used as is; a second alike is a rate mismatch
        return _OK

    def _behind_last(self, stamp_ns: int, step: int) -> Verdict:
        """A stamp at or before the last accepted one: refused, unless it starts a timeline of its own.

        A sender that restarts its clock (a simulator restart, a looped bag), or one stamp far in
        the future, would otherwise lock every later sample out; ``RESYNC`` samples in a row on a
        grid of their own are taken as the new timeline, after a restart.
        """
        behind = self._behind
        if behind and not self._on_grid(stamp_ns - behind[-1]):
            behind.clear()
        behind.append(stamp_ns)
        if len(behind) >= RESYNC:
            behind.clear()
            self.last_ns, self._off_step = stamp_ns, None
            return Verdict(True, True, Fault.TIMELINE_RESET,
                           f"stamps restarted {-step / 1e9:.6f} s earlier, at {stamp_ns / 1e9:.6f} s")
        if step == 0:
            return Verdict(False, False, Fault.DUPLICATE_STAMP, f"stamp {stamp_ns / 1e9:.9f} s repeated")
        return Verdict(False, False, Fault.BACKWARDS_STAMP,
                       f"stamp {stamp_ns / 1e9:.9f} s is {-step / 1e6:.3f} ms before the last")

    def clean(self, stamps_ns: np.ndarray, travel: np.ndarray, force: np.ndarray) -> np.ndarray:
        """Per sample of a series: whether :meth:`step` accepts it without a fault once the one before it was accepted.

        That holds for a finite travel within ``travel_limit``, a finite force within
        ``force_limit``, and a stamp step
        from the previous sample on the configured interval: :meth:`step` then returns no fault
        and leaves nothing but the new reference stamp behind.  The first sample is never clean
        (it has no previous one here).  This is the fast path of a bulk run: a stretch of clean
        samples after an accepted one is accepted whole, then :meth:`accept_clean` records it.
        """
        travel = np.asarray(travel, dtype=float)
        force = np.asarray(force, dtype=float)
        ok = (np.isfinite(travel) & np.isfinite(force) & (np.abs(travel) <= self.limits.travel_limit)
              & (np.abs(force) <= self.force_bound))
        step = np.diff(np.asarray(stamps_ns, dtype=np.int64)).astype(float)
        ok[1:] &= np.abs(step - self._dt_ns) <= self._tolerance_ns
        ok[:1] = False
        result: np.ndarray = ok
        return result

    def accept_clean(self, last_ns: int) -> None:
        """Record a stretch of clean samples (see :meth:`clean`) ending at ``last_ns``, as :meth:`step` would."""
        self.last_ns, self._off_step = int(last_ns), None
        self._behind = []

    def check_estimate(self, r_z: float, static_reaction: float) -> Verdict:
        """Judge an estimate before it is published."""
        if math.isfinite(r_z) and abs(r_z - static_reaction) <= self.limits.reaction_limit * static_reaction:
            return _OK
        return Verdict(False, True, Fault.IMPLAUSIBLE_ESTIMATE,
                       f"R_z {r_z:.6g} N outside R_z,s +- {self.limits.reaction_limit:g} R_z,s")


class InputHealth:
    """The observer's record of its input: counts, the latest fault, and the status they give.

    Times are the caller's monotonic clock [s], so the record is testable without waiting.

    Status:
        STALE when no sample was ever accepted, or none for ``stale_timeout``
        (ERROR instead, naming the fault, if samples keep arriving and are all refused);
        WARN for ``fault_hold`` after any fault; ERROR while the rate mismatches;
        OK otherwise, saying whether the estimate is settling after a restart.
    """

    def __init__(self, limits: InputLimits) -> None:
        self.limits = limits
        self.counts: Counter[Fault] = Counter()
        self.accepted = 0
        self.published = 0
        self.restarts = 0
        self.last_fault: tuple[Fault, str, float] | None = None
        self._last_accepted: float | None = None

    def accept(self, now: float, count: int = 1) -> None:
        """``count`` samples were used, the last at ``now``."""
        self.accepted += count
        self._last_accepted = now

    def fault(self, verdict: Verdict, now: float) -> None:
        """Record a fault; counts restarts separately."""
        assert verdict.fault is not None
        self.counts[verdict.fault] += 1
        self.last_fault = (verdict.fault, verdict.detail, now)
        if verdict.restart:
            self.restarts += 1

    def level(self, now: float, settling: bool = False) -> Level:
        """The status level at ``now``."""
        return self.status(now, settling)[0]

    def status(self, now: float, settling: bool = False) -> tuple[Level, str]:
        """(level, message) at ``now``."""
        fault = self.last_fault
        recent = fault is not None and now - fault[2] <= self.limits.fault_hold
        if is_stale(self._last_accepted, now, self.limits.stale_timeout):
            if recent and fault is not None and fault[0] not in RESTARTS:
                return Level.ERROR, f"all travel input refused: {fault[0].value}: {fault[1]}"
            return Level.STALE, f"no travel input {silence(self._last_accepted, now)}"
        if recent and fault is not None:
            level = Level.ERROR if fault[0] is Fault.RATE_MISMATCH else Level.WARN
            return level, f"{fault[0].value}: {fault[1]}"
        if settling:
            return Level.OK, "estimate settling after a restart"
        return Level.OK, "estimating R_z"

    def values(self) -> dict[str, int]:
        """Counters for the status's key-value list."""
        out = {"accepted": self.accepted, "published": self.published, "restarts": self.restarts}
        out.update({f"refused: {f.value}" if f not in RESTARTS else f.value: self.counts.get(f, 0) for f in Fault})
        return out
