"""The vehicle-level sensor check: the four corners' estimated R_z must carry the vehicle.

Method.  Over a sliding window of ``balance.window`` seconds each corner's estimated R_z is
averaged with a Hann taper, in bins of ``BIN`` seconds aligned on the samples' stamps:
R_c.  Each corner has an expected share E_c of the normal load:

* the normal load of the whole vehicle is W_n = m g cos(grade) (``traction.grade``); the
  longitudinal acceleration ``traction.longitudinal_acceleration`` changes no part of the sum;
* it splits front/rear by ``balance.front_fraction`` and left/right by ``balance.left_fraction``;
* grade and acceleration move m (a + g sin(grade)) h / l from the front axle to the rear one
  (h = ``balance.cg_height``, l = ``balance.wheelbase``; h = 0 leaves the split static).

The deviation of a corner is d_c = R_c - E_c and the sum residual is r = sum_c R_c - W_n.
The suspect is the corner with the largest |d_c|.  A travel-sensor bias b or a wrong corner
parameter adds a constant to that corner only (eq 15: a bias b in L gives
(1 + m_u/m_s) K_s b), so the sum carries it (r ~ d_c); real load moved from one corner to
another (cargo, a twist of the body) leaves the sum balanced (r ~ 0); a wrong vehicle mass
or grade shifts every corner alike.  Hence, with sigma_w the 1-sigma of a corner's window
mean:

* WARN when |d_suspect| > ``balance.warn_sigmas`` sigma_w;
* ERROR when |d_suspect| > ``balance.error_sigmas`` sigma_w and the sum carries at least half
  of it (r has d's sign and |r| > |d| / 2): that corner's reading is wrong;
* a level is left once its statistic is ``balance.hysteresis_sigmas`` below its threshold;
* OK otherwise, and while the window is still filling.

A window is judged only when each corner has samples in ``balance.min_fill`` (all) of its
bins: a hole in the taper lets the dynamic load through (one empty 50 ms bin in the middle
of a 4 s window: 57 N 1-sigma, up to 171 N on class E), so across a gap in a corner's
samples (a dropout, the observer settling after a restart) the last verdict holds until the
gap has left the window.

The bins are indexed by the samples' stamps, so samples that transport held up still land
where they belong.  A corner silent for
``balance.stale_timeout`` (wall clock) while another still delivers makes the check ERROR,
naming it; with none delivering (within half the timeout) it is STALE.

sigma_w combines the observer's uncertainty, averaged by the window, and the dynamic load
the window leaves in: ``hypot(sigma_e sqrt(3 tau / T), balance.motion_allowance)`` with
sigma_e the per-sample 1-sigma of R_z (``balance.reaction_sigma``, or the kalman filter's
steady-state sigma), tau = ``balance.error_correlation`` its correlation time and T the
window (a Hann window's variance of the mean is 1.5 x a box's, 2 tau / T).  Why the taper:
the true mean load over a window differs from the static one by exactly the change of the
corner's vertical momentum over the window divided by its length (eqs 3-5 summed); with a
box window that term is large (class E at 40 km/h, 4 s: 170 N, 1-sigma), with a Hann window
it falls to 25 N, because the taper averages the momentum at the window's ends instead of
sampling it.

Assumptions: flat ground or a known grade; a rigid body whose corners carry fixed shares of
its weight (plus the load transfer above); a window long compared with the body modes
(~1-2 Hz) so the dynamic load averages out; R_z,s of each observer is the corner's share of
the weight (or set ``balance.vehicle_mass`` and the fractions to the vehicle's own).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple

import numpy as np

from rz_model.config import build_group
from rz_model.errors import ParameterError
from rz_model.estimation.observer import EstimatorParams, NormalReactionObserver
from rz_model.levels import Level, is_stale, silence
from rz_model.parameters.params import CornerParams, SuspensionMode, TractionParams, ValidatedParams, ranged
from rz_model.physics.coupling import static_normal_reaction

__all__ = ["BIN", "CORNERS", "GEOMETRY", "TASK", "BalanceParams", "BalanceVerdict", "LoadBalance", "expected_shares",
           "geometry_from_static", "judge"]

#: The corners in their fixed roles: front-left, front-right, rear-left, rear-right.
CORNERS = ("fl", "fr", "rl", "rr")
#: The diagnostics task (the node is ``vehicle``: ``vehicle: load balance``).
TASK = "load balance"
#: Width of the bins the window is kept in [s].
BIN = 0.05
_NS = 1_000_000_000
_BIN_NS = round(BIN * _NS)


@dataclass(frozen=True)
class BalanceParams(ValidatedParams):
    """Window, vehicle geometry and thresholds of the load-balance check.

    See docs/diagnostics.md "Vehicle load balance".
    """

    PREFIX: ClassVar[str] = "balance"

    window: float = ranged(4.0, 0.5, 600.0, unit="s", doc="sliding window of the Hann-tapered corner means")
    vehicle_mass: float = ranged(0.0, 0.0, 1e7, unit="kg", doc="vehicle mass m; 0 = 4 x (corner.sprung_mass + "
                                 "corner.unsprung_mass)")
    front_fraction: float = ranged(0.5, 0.0, 1.0, low_open=True, high_open=True, unit="1",
                                   doc="static share of the weight on the front axle")
    left_fraction: float = ranged(0.5, 0.0, 1.0, low_open=True, high_open=True, unit="1",
                                  doc="static share of each axle's load on its left wheel")
    cg_height: float = ranged(0.0, 0.0, 10.0, unit="m", doc="centre of gravity above the ground, for the load "
                              "transfer of grade and acceleration; 0 = none")
    wheelbase: float = ranged(3.0, 0.1, 20.0, unit="m", doc="front-to-rear axle distance")
    reaction_sigma: float = ranged(0.0, 0.0, 1e6, unit="N", doc="1-sigma of a corner's R_z sample; 0 = the kalman "
                                   "filter's steady-state sigma (estimator.*)")
    error_correlation: float = ranged(0.005, 0.0, 10.0, unit="s", doc="correlation time of the R_z estimate's error")
    motion_allowance: float = ranged(60.0, 0.0, 1e6, unit="N", doc="1-sigma of the dynamic load left in a corner's "
                                     "window mean (class E 25 N, F about 50 N at 40 km/h and 4 s)")
    warn_sigmas: float = ranged(4.0, 0.0, 100.0, low_open=True, unit="1", doc="WARN beyond this many sigma_w")
    error_sigmas: float = ranged(6.0, 0.0, 100.0, low_open=True, unit="1", doc="ERROR beyond this many sigma_w, "
                                 "with the sum confirming")
    hysteresis_sigmas: float = ranged(0.5, 0.0, 10.0, unit="1", doc="a level is left this many sigma_w below its "
                                      "threshold")
    stale_timeout: float = ranged(1.0, 0.01, 60.0, unit="s", doc="a corner silent this long (wall clock) while "
                                  "another delivers: ERROR; none delivering: STALE")
    min_fill: float = ranged(1.0, 0.1, 1.0, unit="1", doc="share of the window's bins each corner must fill "
                             "before it is judged")

    def cross_check(self) -> None:
        """Refuse an ERROR threshold below the WARN threshold."""
        if self.error_sigmas < self.warn_sigmas:
            raise ParameterError("balance.error_sigmas", self.error_sigmas, f">= balance.warn_sigmas "
                                 f"({self.warn_sigmas:g})")


def expected_shares(mass: float, gravity: float, traction: TractionParams, params: BalanceParams) -> np.ndarray:
    """E_c [N] of fl, fr, rl, rr: the normal load m g cos(grade) split by the fractions, plus the load transfer."""
    normal = mass * gravity * math.cos(traction.grade)
    transfer = mass * (traction.longitudinal_acceleration + gravity * math.sin(traction.grade)) \
        * params.cg_height / params.wheelbase  # onto the rear axle
    front = normal * params.front_fraction - transfer
    rear = normal * (1.0 - params.front_fraction) + transfer
    left = params.left_fraction
    return np.array([front * left, front * (1.0 - left), rear * left, rear * (1.0 - left)])


#: The parameters that set the static split; :func:`geometry_from_static` derives them.
GEOMETRY = ("balance.vehicle_mass", "balance.front_fraction", "balance.left_fraction")


def geometry_from_static(static: Sequence[float], gravity: float) -> dict[str, float]:
    """:data:`GEOMETRY` from each corner's R_z,s [N] (fl, fr, rl, rr): m = sum / g, the front share, the left share.

    With corners of their own masses (front and rear differ) this makes each expected share E_c
    its observer's R_z,s; the one left/right split serves both axles, so a left/right
    difference that differs between the axles is left to the allowance.
    """
    fl, fr, rl, rr = (float(r) for r in static)
    total = fl + fr + rl + rr
    return {"balance.vehicle_mass": total / gravity, "balance.front_fraction": (fl + fr) / total,
            "balance.left_fraction": (fl + rl) / total}


class BalanceVerdict(NamedTuple):
    """The check's result for one window."""

    level: Level
    suspect: int  # index into the corners of the largest |d_c|
    deviations: np.ndarray  # d_c [N]
    residual: float  # r = sum R_c - W_n [N]
    statistic: float  # |d_suspect| / sigma_w


def judge(deviations: np.ndarray, residual: float, sigma: float, params: BalanceParams,
          previous: Level = Level.OK) -> BalanceVerdict:
    """The level of one window's deviations d_c [N] and sum residual r [N], given sigma_w [N] and the last level."""
    d = np.asarray(deviations, dtype=float)
    suspect = int(np.argmax(np.abs(d)))
    worst = float(d[suspect])
    statistic = abs(worst) / sigma
    h = params.hysteresis_sigmas if previous > Level.OK else 0.0
    confirmed = worst * residual > 0.0 and abs(residual) > abs(worst) / 2.0
    error_at = params.error_sigmas - (h if previous is Level.ERROR else 0.0)
    if statistic > error_at and confirmed:
        level = Level.ERROR
    elif statistic > params.warn_sigmas - h:
        level = Level.WARN
    else:
        level = Level.OK
    return BalanceVerdict(level, suspect, d, float(residual), statistic)


class _CornerBins:
    """One corner's R_z sums per bin of the stamp grid, the last ``keep`` bins."""

    def __init__(self, keep: int) -> None:
        self.bins: deque[tuple[int, float, int]] = deque(maxlen=keep)
        self.current = -1
        self.total = 0.0
        self.count = 0
        self.last_input: float | None = None

    def add(self, index: int, value: float) -> bool:
        """Add a sample to bin ``index``; True when it closed the open bin (a new one opened)."""
        if index == self.current:
            self.total += value
            self.count += 1
            return False
        if index > self.current:
            if self.count:
                self.bins.append((self.current, self.total, self.count))
            self.current, self.total, self.count = index, value, 1
            return True
        if index < self.current - (self.bins.maxlen or 0):  # the stamps restarted far back: a new timeline
            self.bins.clear()
            self.current, self.total, self.count = index, value, 1
            return True
        return False  # an older stamp than the open bin: out of order, left out

    def closed(self) -> int:
        """The last bin that can no longer grow (the one before the open bin)."""
        return self.current - 1


class LoadBalance:
    """The check over the four corners, sample by sample.

    Args:
        params: Window, geometry and thresholds.
        shares: E_c [N] of fl, fr, rl, rr (:func:`expected_shares`).
        sample_sigma: 1-sigma of a corner's R_z sample [N].
        now: The caller's clock at start [s].
    """

    def __init__(self, params: BalanceParams, shares: Sequence[float] | np.ndarray, sample_sigma: float,
                 now: float = 0.0) -> None:
        self.params = params
        self.shares = np.asarray(shares, dtype=float)
        self.weight = float(self.shares.sum())
        self.bins_per_window = max(2, round(params.window / BIN))
        self.sigma = math.hypot(sample_sigma * math.sqrt(3.0 * params.error_correlation / params.window),
                                params.motion_allowance)
        self.sigma = max(self.sigma, 1e-9)
        self._taper = np.hanning(self.bins_per_window + 2)[1:-1]  # no zero-weight end bins
        # a window and a little more: a corner whose samples arrive up to a window late is still judged whole
        self._corners = [_CornerBins(2 * self.bins_per_window + 4) for _ in CORNERS]
        self._evaluated = -1
        self._started = now
        self.verdict: BalanceVerdict | None = None
        self.level = Level.OK
        self.means: np.ndarray | None = None
        self.fill = 0.0  # seconds of the window filled, at the last evaluation
        self._silent: tuple[int, ...] = ()
        self._first_input: float | None = None
        self._delivering = False

    @classmethod
    def from_parameters(cls, values: Mapping[str, Any], now: float = 0.0) -> LoadBalance:
        """Build from dotted parameters: ``balance.*``, ``corner.*``, ``traction.*``, ``suspension.mode``,
        ``estimator.*`` and ``rate_hz``."""
        params = build_group(BalanceParams, "balance", values)
        corner = build_group(CornerParams, "corner", values)
        traction = build_group(TractionParams, "traction", values)
        mass = params.vehicle_mass or 4.0 * static_normal_reaction(corner) / corner.gravity
        sigma = params.reaction_sigma
        if sigma == 0.0:
            observer = NormalReactionObserver(corner, SuspensionMode.parse(values.get("suspension.mode", "passive")),
                                              build_group(EstimatorParams, "estimator", values),
                                              float(values.get("rate_hz", 1000.0)))
            sigma = observer.force_sigma or 0.0
        return cls(params, expected_shares(mass, corner.gravity, traction, params), sigma, now)

    def continue_from(self, previous: LoadBalance) -> None:
        """Take over after a parameter change: the window's samples and the silence; the level restarts."""
        self._corners, self._evaluated, self._started = previous._corners, previous._evaluated, previous._started
        self._silent, self._first_input = previous._silent, previous._first_input
        self.level = Level.STALE if self._silent else Level.OK
        for c in self._corners:
            c.bins = deque(c.bins, maxlen=2 * self.bins_per_window + 4)

    def step(self, corner: int, stamp_ns: int, r_z: float, now: float) -> bool:
        """Take one R_z sample [N] of corner ``corner`` (index into :data:`CORNERS`) at ``now``.

        Returns:
            Whether to publish the diagnostics now (the level changed). A non-finite R_z is ignored.
        """
        if not math.isfinite(r_z):
            return False
        bins = self._corners[corner]
        bins.last_input = now
        if self._first_input is None:
            self._first_input = now
        opened = bins.add(stamp_ns // _BIN_NS, r_z)
        if self._silent and corner in self._silent:  # input back: say so at once
            self._silent = tuple(self.stale_corners(now))
            if not self._silent:
                self.level = self.verdict.level if self.verdict is not None else Level.OK
            return True
        return opened and self._evaluate()  # a window can only move when a bin closes

    def stale_corners(self, now: float) -> list[int]:
        """The corners silent for more than ``stale_timeout`` (all of them before any input)."""
        timeout = self.params.stale_timeout
        return [i for i, c in enumerate(self._corners) if is_stale(self._heard(c), now, timeout)]

    def _others_delivering(self, now: float) -> bool:
        """Whether some corner delivered within the last half ``stale_timeout``: a silent corner is then a fault,
        not the end of the drive (the corners stop a few ms apart)."""
        return any(now - self._heard(c) <= self.params.stale_timeout / 2.0 for c in self._corners)

    def _heard(self, bins: _CornerBins) -> float:
        """When the corner last delivered; one not heard yet counts from the first input of any corner."""
        if bins.last_input is not None:
            return bins.last_input
        return self._first_input if self._first_input is not None else self._started

    def check_stale(self, now: float) -> bool:
        """Whether the set of silent corners changed just now: then publish.

        The windows are kept: they are indexed by the samples' stamps, so samples held up in
        transport still land in their bins, and bins a silence left empty weigh nothing.
        """
        stale = tuple(self.stale_corners(now))
        delivering = bool(stale) and self._others_delivering(now)
        if stale == self._silent and delivering == self._delivering:
            return False
        self._silent, self._delivering = stale, delivering
        if stale:
            self.level = Level.STALE
        return True

    def _evaluate(self) -> bool:
        last = min(c.closed() for c in self._corners)
        if last <= self._evaluated:
            return False
        self._evaluated = last
        first = last - self.bins_per_window + 1
        means = np.zeros(len(CORNERS))
        fills = []
        for i, c in enumerate(self._corners):
            weights = 0.0
            total = 0.0
            filled = 0
            for index, s, n in c.bins:
                if first <= index <= last:
                    w = self._taper[index - first]
                    total += w * s / n
                    weights += w
                    filled += 1
            if weights == 0.0:
                return False
            means[i] = total / weights
            fills.append(filled)
        self.fill = min(fills) * BIN
        self.means = means
        before = self.level
        if min(fills) < self.params.min_fill * self.bins_per_window:
            # Filling, or a gap in a corner's samples: a hole in the taper lets the dynamic load
            # through (one empty 50 ms bin: 57 N 1-sigma on class E), so the last verdict holds.
            return False
        previous = before if before is not Level.STALE else Level.OK
        self.verdict = judge(means - self.shares, float(means.sum() - self.weight), self.sigma, self.params, previous)
        self.level = self.verdict.level
        return self.level is not before

    def report(self, now: float) -> tuple[Level, str, dict[str, float]]:
        """``(level, message, values)`` of ``vehicle: load balance`` at ``now``."""
        stale = self.stale_corners(now)
        if stale:
            silent = ", ".join(CORNERS[i] for i in stale)
            latest = max(self._heard(self._corners[i]) for i in stale)  # the silence of the shortest-silent one
            if not self._others_delivering(now):
                quiet = silence(None if self._first_input is None else latest, now)
                return Level.STALE, f"no normal_reaction input {quiet}", {}
            return (Level.ERROR, f"no normal_reaction from {silent} {silence(latest, now)}: the load balance "
                    "cannot be checked", {})
        values: dict[str, float] = {"sigma_w [N]": self.sigma, "window_filled [s]": self.fill}
        v = self.verdict
        if v is None:
            return Level.OK, f"window filling: {self.fill:.1f} of {self.params.window:g} s", values
        for name, d in zip(CORNERS, v.deviations.tolist(), strict=True):
            values[f"{name}_deviation [N]"] = d
        values["sum_residual [N]"] = v.residual
        values["weight [N]"] = self.weight
        return v.level, self._message(v), values

    def _message(self, v: BalanceVerdict) -> str:
        name = CORNERS[v.suspect]
        d = float(v.deviations[v.suspect])
        side = "above" if d > 0 else "below"
        reading = f"{name} reads {d:+.0f} N {side} its share"
        if v.level is Level.OK:
            return f"load balance ok: largest deviation {name} {d:+.0f} N, sum {v.residual:+.0f} N"
        others = np.delete(v.deviations, v.suspect)
        if np.all(others * d > 0.0) and float(np.median(np.abs(others))) > abs(d) / 2.0:
            return (f"every corner reads {side} its share ({reading}; sum {v.residual:+.0f} N): vehicle mass, grade "
                    "or a parameter every corner shares")
        if v.level is Level.ERROR:
            return f"{reading}; the sum carries {v.residual:+.0f} N: {name}'s travel sensor or parameters"
        if abs(v.residual) < abs(d) / 2.0:
            return (f"{reading}; the sum balances ({v.residual:+.0f} N): load moved between corners, or the shares "
                    "(balance.*, traction.*) are not this vehicle's")
        return f"{reading}; the sum carries {v.residual:+.0f} N"
