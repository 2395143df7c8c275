"""The suspension identified online from a body accelerometer: spring rate, both damping coefficients and sprung mass.

The sprung mass' own equation (eq 17 for the active actuator, eq 3 for the passive damper) holds
whatever the ground does, and a sprung-side accelerometer (on the body above the corner, REP 103
z up) measures its specific force ``f = g - z_s''`` (paper coordinates, z down: see
:mod:`rz_model.parameters.conventions`).  With the travel L measured from the nominal-load ride
height (``plant.travel_zero`` nominal_load, as vehicles calibrate it), the spring carries the
nominal weight ``m_s g`` at L = 0, so the whole suspension force on the body is
``m_s g + K_s' L + C(L')`` (compression positive) and Newton's law for the body is

    m_s' f - K_s' L - C_c max(L', 0) - C_r min(L', 0) = m_s g - F_sd,

with the true values primed, the nominal ``m_s g`` and the applied force F_sd (eq 17's sign; 0 for
the passive damper, whose C_c and C_r are then unknowns too; with an applied force, active or
semi-active, the damper is in F_sd and only m_s' and K_s' are).  It is linear in the unknowns, so
:class:`SuspensionIdentifier` solves it by exponentially weighted least squares (recursive least
squares with forgetting ``window``, in information form, solved every ``update`` seconds):

* L' is the slope of a straight line fitted over +-``rate_window`` (a Savitzky-Golay differentiator),
  so every sample is taken ``rate_window`` late.  Shorter windows leave sensor noise in L', which
  biases the damping low (errors in the regressors): class C passive, K_s +10 %, 60 s, seed 101,
  half-widths 5 / 10 / 20 ms gave C_c -21 / -3.6 / -0.2 %.
* A sample whose |L'| is below ``min_rate`` carries almost no information on the damping and is
  neither learnt nor forgets: at rest or on a smooth road the estimates stay as they were
  instead of drifting.
* Each 1-sigma is the weighted least squares one, from the forgotten residual variance, times
  ``(1 + rho) / (1 - rho)`` for the residuals' lag-1 correlation rho.
* The estimates count (:attr:`Identified.converged`) once every 1-sigma is at most ``converged`` x
  its value; until then the observer keeps the nominal values.

What it cannot see: a bump stop's force (not in the equation; its samples bias the fit while the
stop is touched); with ``travel_zero`` true_ride_height the nominal weight is not at L = 0, so
K_s' and the damping come out scaled by m_s / m_s'; and a body accelerometer's zero-g offset b,
which the equation has no term for, scales every value by about 1 - b/g (-2 % for 20 mg): calibrate
the offset.

:class:`SuspensionInput` turns the result into what the travel estimators can use: eq 19's known
input beyond F_sd, ``-(K_s' - K_s) L - (C_s' - C_s) L' - C_d' |L'|`` (C_s the mean damping, C_d half
the compression-rebound difference), with L and L' from a filter of the symmetric nominal model;
without identification it is the known asymmetric remainder ``-C_d |L'|`` alone.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numpy as np

from rz_model.errors import ParameterError
from rz_model.estimation.kalman import SteadyStateKalman
from rz_model.estimation.tolerance import ToleranceVariance
from rz_model.parameters.params import CornerParams, SuspensionMode, ValidatedParams, ranged

__all__ = ["IdentificationParams", "Identified", "SuspensionIdentifier", "SuspensionInput"]

#: The identified quantities, in this order; the last two only with the passive damper.
NAMES = ("sprung_mass", "suspension_stiffness", "damping_compression", "damping_rebound")


@dataclass(frozen=True)
class IdentificationParams(ValidatedParams):
    """Online identification of the suspension from a body accelerometer (off by default)."""

    PREFIX: ClassVar[str] = "identification"

    enabled: bool = False
    window: float = ranged(30.0, 1.0, 3600.0, unit="s", doc="forgetting time of the least squares, over the "
                           "samples it learns from")
    rate_window: float = ranged(0.02, 0.002, 0.1, unit="s", doc="half-width of the straight-line fit that gives L'")
    min_rate: float = ranged(0.005, 0.0, 10.0, unit="m/s", doc="|L'| below which a sample is neither learnt nor "
                             "forgets (no drift at rest or on a smooth road)")
    update: float = ranged(0.1, 0.001, 10.0, unit="s", doc="how often the least squares are solved")
    converged: float = ranged(0.01, 0.0, 1.0, low_open=True, unit="1", doc="the estimates are used once every "
                              "1-sigma is at most this fraction of its value")
    accel_limit: float = ranged(200.0, 1.0, 1e5, unit="m/s^2", doc="|f_z| of a body accelerometer sample above "
                                "which it is refused")
    hold: float = ranged(0.3, 0.0, 1.0, unit="s", doc="how long a travel sample waits for its body accelerometer "
                         "sample before it is estimated without")

    def cross_check(self) -> None:
        """Refuse an ``enabled`` that is not a boolean."""
        if not isinstance(self.enabled, bool):
            raise ParameterError("identification.enabled", self.enabled, "true or false")


class Identified(NamedTuple):
    """The identification's state: each quantity of ``names`` with its value and 1-sigma (SI)."""

    names: tuple[str, ...]
    values: tuple[float, ...]
    sigmas: tuple[float, ...]  # inf before the first solve
    converged: bool
    learnt: int  # samples learnt from since the start
    refused: int  # body accelerometer samples refused (beyond ``accel_limit``)


class SuspensionIdentifier:
    """Exponentially weighted least squares on the body's equation (module docstring), one sample at a time.

    A sample costs a sliding-window update of the L' fit and, if it is learnt, one stored row; the rows
    are folded into the weighted sums, with the same weights as a per-sample recursion, and the sums
    solved every ``update`` seconds of samples.  Live and offline calls at the same samples give the
    same numbers.

    Args:
        corner: The nominal corner: the scale of each unknown, and the nominal weight m_s g.
        mode: Passive: m_s', K_s', C_c', C_r'; with an applied force: m_s', K_s'.
        params: Windows, thresholds.
        rate_hz: The travel's sample rate [Hz].
    """

    def __init__(self, corner: CornerParams, mode: SuspensionMode, params: IdentificationParams,
                 rate_hz: float) -> None:
        c_c, c_r = corner.damper_coefficients()
        self.passive = mode is SuspensionMode.PASSIVE
        count = 4 if self.passive else 2
        self.names = NAMES[:count]
        self.nominal = np.array([corner.sprung_mass, corner.suspension_stiffness, c_c, c_r][:count])
        self.params = params
        dt = 1.0 / float(rate_hz)
        self._half = max(1, round(params.rate_window * rate_hz))
        h = self._half
        self._slope_scale = 1.0 / (dt * h * (h + 1) * (2 * h + 1) / 3.0)  # 1 / (dt sum j^2), j = -h..h
        self._forget = math.exp(-dt / params.window)
        self._every = max(1, round(params.update * rate_hz))
        self._weight = corner.sprung_mass * corner.gravity
        self._window: deque[tuple[float, float, float]] = deque(maxlen=2 * h + 1)
        self._n = count
        self._departure = self._nominal_departure()
        #: The 1-sigmas of (K_s, C_s) [N/m, N s/m] the observer applies with the departure; None until converged.
        self.applied_sigmas: tuple[float, float] | None = None
        self.theta = self.nominal.copy()
        self.sigma = np.full(count, math.inf)
        self.converged = False
        self.learnt = 0
        self.refused = 0
        self._count = 0
        self._clear_sums()

    def _clear_sums(self) -> None:
        n = self._n
        self._a = np.zeros((n, n))  # sum w phi phi^T, regressors scaled by the nominal values
        self._b = np.zeros(n)  # sum w phi y
        self._yy = 0.0
        self._a1 = np.zeros((n, n))  # the lag-1 sums: sum w phi_k phi_(k-1)^T, ...
        self._b1 = np.zeros(n)  # sum w (phi_k y_(k-1) + phi_(k-1) y_k)
        self._yy1 = 0.0
        self._sw = 0.0
        self._sw2 = 0.0
        self._rows: list[tuple[float, ...]] = []  # learnt since the last fold: regressors, y, follows the one before
        self._last: tuple[float, ...] | None = None  # the last row folded, while the next may follow it
        self._follows = False
        self._sum = 0.0  # the window's sum of L, and of j L (j = -h..h): the fit's slope in O(1) a sample
        self._moment = 0.0

    def forget(self) -> None:
        """Back to the nominal values, nothing learnt, the solve count from 0 (after an implausible estimate:
        the pipeline's block path then runs the samples after it again, as the live path takes them)."""
        self._clear_sums()
        self._window.clear()
        self._count = 0
        self.theta, self.sigma, self.converged, self.learnt = self.nominal.copy(), np.full(self._n, math.inf), False, 0
        self._departure = self._nominal_departure()
        self.applied_sigmas = None

    def gap(self) -> None:
        """The travel stream broke: the fit of L' starts again; what was learnt stays."""
        self._window.clear()
        self._follows = False
        self._sum = self._moment = 0.0

    def step(self, travel: float, applied: float, body_accel: float) -> None:
        """Take one sample: L [m], the applied F_sd [N] (0 for the passive damper), the body's f_z [m/s^2]
        (NaN: none, which breaks the L' fit like a gap)."""
        self._count += 1
        if not abs(body_accel) <= self.params.accel_limit or not math.isfinite(travel):
            if not math.isnan(body_accel) and not abs(body_accel) <= self.params.accel_limit:
                self.refused += 1  # an absurd body sample (inf included); NaN is none
            self.gap()
        else:
            self._slide(travel, applied, body_accel)
        if self._count % self._every == 0:
            self._fold()
            self._solve()

    def _slide(self, travel: float, applied: float, accel: float) -> None:
        window, h = self._window, self._half
        size = 2 * h + 1
        if len(window) == size:  # every sample moves one place back; the oldest leaves at -h
            out = window[0][0]
            self._moment += (h + 1) * out - self._sum + h * travel
            self._sum += travel - out
        else:  # filling: sample i of the window sits at j = i - h
            self._moment += (len(window) - h) * travel
            self._sum += travel
        window.append((travel, applied, accel))
        if len(window) < size:
            return
        rate = self._moment * self._slope_scale
        if abs(rate) < self.params.min_rate:
            self._follows = False
            return
        centre, force, f = window[h]
        regressors = (f, -centre, -max(rate, 0.0), -min(rate, 0.0))[:self._n]
        self._rows.append((*regressors, self._weight - force, float(self._follows)))
        self._follows = True
        self.learnt += 1

    def _fold(self) -> None:
        """Add the rows learnt since the last fold to the weighted sums, each forgotten as a per-sample recursion
        would have (weight lambda^(rows after it)); then re-sum the window's fit exactly (no rounding drift)."""
        window, h = self._window, self._half
        self._sum = math.fsum(s[0] for s in window)
        self._moment = math.fsum((i - h) * s[0] for i, s in enumerate(window))
        rows = self._rows
        if not rows:
            return
        n, m = self._n, len(rows)
        data = np.array(rows)
        phi, y, follows = data[:, :n] * self.nominal, data[:, n], data[:, n + 1] > 0.0
        w = self._forget ** np.arange(m - 1, -1, -1, dtype=float)
        decay = self._forget**m
        wphi = phi * w[:, None]
        self._a = decay * self._a + wphi.T @ phi
        self._b = decay * self._b + wphi.T @ y
        self._yy = decay * self._yy + float(w @ (y * y))
        previous = np.array([self._last, *rows[:-1]], dtype=float) if self._last is not None else None
        if previous is None:
            follows[0] = False
            previous = np.vstack([data[:1], data[:-1]])
        p_phi, p_y = previous[:, :n] * self.nominal, previous[:, n]
        lag_w = np.where(follows, w, 0.0)
        self._a1 = decay * self._a1 + (phi * lag_w[:, None]).T @ p_phi
        self._b1 = decay * self._b1 + (phi * (lag_w * p_y)[:, None]).sum(0) + (p_phi * (lag_w * y)[:, None]).sum(0)
        self._yy1 = decay * self._yy1 + float(lag_w @ (y * p_y))
        self._sw = decay * self._sw + float(w.sum())
        self._sw2 = decay * decay * self._sw2 + float(w @ w)
        self._last = rows[-1]
        self._rows = []

    def _solve(self) -> None:
        if self.learnt < 10 * self._n:
            return
        a = self._a
        try:
            theta = np.linalg.solve(a, self._b)
            inverse = np.linalg.inv(a)
        except np.linalg.LinAlgError:  # no excitation along some direction yet
            return
        rss = max(self._yy - 2.0 * float(theta @ self._b) + float(theta @ a @ theta), 0.0)
        lag = self._yy1 - float(theta @ self._b1) + float(theta @ self._a1 @ theta)
        rho = min(max(lag / rss, 0.0), 0.99) if rss > 0.0 else 0.0
        variance = rss / self._sw * (self._sw2 / self._sw) * (1.0 + rho) / (1.0 - rho)
        sigma = np.sqrt(np.maximum(np.diag(inverse), 0.0) * variance)
        if not (np.all(np.isfinite(theta)) and np.all(np.isfinite(sigma))):
            return
        self.theta = theta * self.nominal
        self.sigma = sigma * self.nominal
        self.converged = bool(np.all(self.sigma <= self.params.converged * np.abs(self.theta)))
        self._departure = self._departure_of(self.theta) if self.converged else self._nominal_departure()
        damping = 0.5 * float(np.hypot(self.sigma[2], self.sigma[3])) if self.passive else 0.0  # of the mean C_s
        self.applied_sigmas = (float(self.sigma[1]), damping) if self.converged else None

    @property
    def result(self) -> Identified:
        """The current estimates and their 1-sigmas."""
        return Identified(self.names, tuple(self.theta.tolist()), tuple(self.sigma.tolist()), self.converged,
                          self.learnt, self.refused)

    def departure(self) -> tuple[float, float, float]:
        """(K_s' - K_s, C_s' - C_s, C_d') [N/m, N s/m, N s/m] to apply: the identified ones once converged,
        else the nominal's (0, 0 and its own C_d); the damping terms are 0 with an applied force."""
        return self._departure

    def _nominal_departure(self) -> tuple[float, float, float]:
        return self._departure_of(self.nominal)

    def _departure_of(self, values: np.ndarray) -> tuple[float, float, float]:
        stiffness = float(values[1] - self.nominal[1])
        if not self.passive:
            return stiffness, 0.0, 0.0
        mean = 0.5 * float(values[2] + values[3]) - 0.5 * float(self.nominal[2] + self.nominal[3])
        return stiffness, mean, 0.5 * float(values[2] - values[3])


class SuspensionInput:
    """The travel estimators' known input beyond the applied F_sd (module docstring).

    Args:
        rate_filter: A filter of the nominal symmetric model (its L and L'), driven by this input.
        passive: Whether F_sd is the passive damper (not applied).
        asymmetry: The nominal C_d = (C_c - C_r) / 2 [N s/m] (passive; 0 otherwise).
        identifier: The online identification, or None.
        tolerance: What the declared tolerances add to R_z's variance (:attr:`variance`), or None.
    """

    def __init__(self, rate_filter: SteadyStateKalman, passive: bool, asymmetry: float,
                 identifier: SuspensionIdentifier | None, tolerance: ToleranceVariance | None = None) -> None:
        self.filter = rate_filter
        self.passive = passive
        self.asymmetry = asymmetry
        self.identifier = identifier
        self.tolerance = tolerance
        #: The tolerances' variance [N^2] of the last sample's R_z (0 without tolerances).
        self.variance = 0.0

    def step(self, travel: float, applied: float, body_accel: float = math.nan) -> float:
        """The input [N] to apply from this sample on: F_sd (0 if passive) plus the known departure."""
        applied = 0.0 if self.passive else applied
        if self.identifier is not None:
            self.identifier.step(travel, applied, body_accel)
            stiffness, damping, asymmetry = self.identifier.departure()
        else:
            stiffness, damping, asymmetry = 0.0, 0.0, self.asymmetry
        state = self.filter.step(travel, 0.0)
        force = applied - asymmetry * abs(state[1])
        if stiffness or damping:  # (skipped at the nominal values: 0 x an overflowed state would be NaN)
            force -= stiffness * state[0] + damping * state[1]
        self.filter.last_input = force  # applied from this sample on, as F_sd is
        if self.tolerance is not None:
            learnt = None if self.identifier is None else self.identifier.applied_sigmas
            self.variance = self.tolerance.variance(state, force, learnt)
        return force

    def predict(self, steps: int) -> None:
        """Carry the filter over samples that never came (the identification sees a gap)."""
        self.filter.predict(steps)
        if self.identifier is not None:
            self.identifier.gap()

    def reset(self, forget: bool) -> None:
        """Restart the filter; ``forget`` drops what was identified too."""
        self.filter.reset()
        if self.identifier is not None:
            if forget:
                self.identifier.forget()
            else:
                self.identifier.gap()
