"""The corner's static load found online from its travel: the payload the observer was not told about.

Vehicles calibrate the travel sensor once, empty (at the nominal load) and at rest; the zero is
the nominal ride height, so a payload shows as a static deflection of the spring (see
:attr:`rz_model.physics.plant.PlantParams.travel_zero`).  With L measured from that zero and the applied
force F_sd (eq 17's sign, 0 for the passive damper), the suspension force on the body,

    s = K_s L - F_sd,

has the mean ``Delta R = R_z,s - R_z,s(nominal) = Delta m_s g`` while the corner drives on level
ground: the body does not accelerate on average, and a symmetric passive damper's C_s L' and an
active actuator's dynamic force average out.  :class:`StaticLoadEstimator` forgets old samples
(a payload added at a stop is followed) and knows how well it knows the mean:

* the mean of s: an expanding mean (weights 1/k) until ``window`` seconds of samples, then an
  exponentially forgotten one (weight dt / ``window``);
* its variance: s is not white.  Newton's law for the body (eq 17, in the library's axes, z down) makes
  its departure a time derivative, ``s - Delta R = -d/dt (m_s' z_s' + C_s L)`` (m_s' the true sprung
  mass; C_s only for the passive damper, whose force s does not carry), of a quantity that stays bounded
  while the vehicle drives.  So the sum of s's departures from the running mean, ``P_k = sum_j (s_j -
  mean_(j-1))`` (a force summed over samples [N]), wanders about a level: the body's momentum per
  sample, less what the running mean has not yet caught up.  By summation by parts a weighted mean of s
  errs by about its newest and oldest weights times P's departure from its own mean (exactly so for
  equal weights): a variance ``(w_new^2 + w_old^2) var(P)``, which falls as 1 / T^2 over a window T, not
  as 1 / T.  ``var(P)`` is P's forgotten variance over a quarter of the mean's window
  (:data:`DRIFT_FRACTION`), with the unbiasing of white samples.  Grouping s in blocks and taking their
  means as independent (batch means, as this estimated before) overstated the variance about 3x, since
  a block's mean is a momentum difference that the next block's cancels; under a saturating active
  actuator, whose body swings, that held the estimate at the prior for over 20 s.  The white sensor
  noise's share, (K_s sigma_L)^2 times the sum of the squared weights, is the floor, so a still,
  quantised sensor never claims zero.  What it claims too little for: body motion slower than P's window
  can show (an Ornstein-Uhlenbeck body velocity with a correlation time of 0.3 and 1 s: 97 and 92 % of
  the errors within 2 sigma; 1.5 and 3 s: 88 and 82 %, ``tests/rz_model/test_static_load.py``);
* a prior: Delta R = 0 with 1-sigma ``payload_sigma`` x m_s g (the nominal vehicle, as well as
  the user knows it); the estimate is the precision-weighted mean of prior and data.  Until
  ``settle`` seconds of samples are in (P must have swung), it is the prior's.

What it cannot tell apart: a zero error of the sensor (``sensor.bias``) is a payload of K_s x bias;
an asymmetric damper's mean force ("jacking") and a grade's load transfer shift the mean too.

The observer uses Delta R as a known input (:mod:`rz_model.estimation.observer`): at rest the payload
adds ``(m_u / m_s) Delta R`` to eq 19's m_u L'' (the body's extra weight pushes the wheel down
through the spring, which the travel already shows, but the model's ``(1 + m_u/m_s)`` inertia
factor would otherwise scale it), and while the suspension force swings, that scaled by the heavier
body's smaller response to it; an error e in Delta R moves R_z by about (m_u/m_s) e.

Every number is a plain float per sample (:meth:`StaticLoadEstimator.step`) or a block
(:meth:`StaticLoadEstimator.run`); both give the same values to rounding.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from rz_model.estimation.estimator_params import EstimatorParams
from rz_model.parameters.params import CornerParams
from rz_model.physics.coupling import static_normal_reaction
from rz_model.physics.recurrence import first_order

__all__ = ["FORCE_LIMIT", "StaticLoad", "StaticLoadEstimator"]

#: |K_s L - F_sd| beyond this x R_z,s is not learnt from.
FORCE_LIMIT = 10.0
#: P's forgetting time as a fraction of the mean's: after a payload change the lagging mean makes P ramp, and that
#: ramp must leave P's variance soon after the mean has caught up (else the prior holds the estimate back).
DRIFT_FRACTION = 0.25


class StaticLoad(NamedTuple):
    """The static load's estimate after a sample (or each sample of a block)."""

    excess: float | np.ndarray  # Delta R = R_z,s - R_z,s(nominal) [N], Delta m_s g
    sigma: float | np.ndarray  # its 1-sigma [N]


class StaticLoadEstimator:
    """Online Delta R of one corner: the forgotten mean of K_s L - F_sd, with its 1-sigma.

    Args:
        corner: The nominal corner (K_s, m_s, g, and R_z,s for the converged test).
        rate_hz: The travel's sample rate [Hz].
        window: Forgetting time of the mean [s].
        settle: Travel before the data count [s]: a variance from less is too rough to weigh them by.
        payload_sigma: Prior 1-sigma of the payload, x the nominal sprung weight m_s g.
        force_noise: The white noise of one sample of the force [N], the variance floor (the travel's:
            K_s sigma_L).
        converged_fraction: Converged while the 1-sigma is at most this x the nominal R_z,s.
    """

    def __init__(self, corner: CornerParams, rate_hz: float, window: float, settle: float, payload_sigma: float,
                 force_noise: float, converged_fraction: float) -> None:
        self.stiffness = corner.suspension_stiffness
        self.nominal = static_normal_reaction(corner)
        self.gravity = corner.gravity
        self._cap = max(1.0, window * rate_hz)  # samples: 1 / the forgotten weight
        self._settle = max(2, round(settle * rate_hz))  # samples; two at least, for a variance
        self._drift_cap = max(1.0, self._cap * DRIFT_FRACTION)
        prior = payload_sigma * corner.sprung_mass * corner.gravity
        self._prior_precision = math.inf if prior == 0.0 else 1.0 / (prior * prior)
        self._noise_var = force_noise * force_noise
        self._converged_var = (converged_fraction * self.nominal) ** 2
        self._limit = FORCE_LIMIT * self.nominal
        self.reset()

    @classmethod
    def from_estimator(cls, corner: CornerParams, rate_hz: float, estimator: EstimatorParams) -> StaticLoadEstimator:
        """The estimator the observer runs with ``estimator``'s ``static_load_*``, ``payload_sigma`` and
        ``noise_std`` (the variance floor K_s sigma_L): for analysis beside it, on the same samples."""
        return cls(corner, rate_hz, estimator.static_load_window, estimator.static_load_settle,
                   estimator.payload_sigma, corner.suspension_stiffness * estimator.noise_std,
                   estimator.static_load_converged)

    def reset(self) -> None:
        """Forget everything: back to the prior (a new vehicle, or a reconfiguration)."""
        self._count = 0  # samples taken
        self._mean = 0.0  # the forgotten mean of s
        self._weights_sq = 0.0  # the sum of the squared normalised weights behind it
        self._oldest = 0.0  # the oldest sample's weight in it
        self._drift = 0.0  # P: the sum of each sample's departure from the mean before it [N]
        self._drift_mean = 0.0  # P's forgotten mean, the sum of its squared weights, and its variance
        self._drift_wsq = 0.0
        self._drift_var = 0.0
        self.excess, self.sigma = 0.0, self._prior_sigma()

    def _prior_sigma(self) -> float:
        return 0.0 if math.isinf(self._prior_precision) else 1.0 / math.sqrt(self._prior_precision)

    @property
    def static_reaction(self) -> float:
        """The estimated R_z,s [N]: the nominal one plus Delta R."""
        return self.nominal + self.excess

    @property
    def payload(self) -> float:
        """The estimated payload [kg] on this corner's sprung mass, Delta R / g."""
        return self.excess / self.gravity

    @property
    def converged(self) -> bool:
        """Whether the 1-sigma is down to ``converged_fraction`` x R_z,s."""
        return self.sigma * self.sigma <= self._converged_var

    def step(self, travel: float, damper_force: float = 0.0) -> float:
        """Take one accepted sample (L [m], F_sd [N]); return Delta R [N] after it (:attr:`sigma` beside it).

        A sample whose K_s L - F_sd is not finite or beyond :data:`FORCE_LIMIT` x R_z,s is not learnt
        from: no payload is ten times the corner's weight, and one absurd sample would spoil the mean
        for a whole window.
        """
        return self.step_force(self.stiffness * travel - damper_force)

    def step_force(self, s: float) -> float:
        """:meth:`step` given the force itself [N] whose mean is Delta R (for the monitor: R_z - R_z,s)."""
        if not abs(s) <= self._limit:
            return self.excess
        self._count += 1
        w = 1.0 / min(self._count, self._cap)
        self._drift += s - self._mean
        self._mean += w * (s - self._mean)
        self._weights_sq = (1.0 - w) * (1.0 - w) * self._weights_sq + w * w
        self._oldest = 1.0 if self._count == 1 else self._oldest * (1.0 - w)
        wp = 1.0 / min(self._count, self._drift_cap)
        delta = self._drift - self._drift_mean
        self._drift_mean += wp * delta
        self._drift_wsq = (1.0 - wp) * (1.0 - wp) * self._drift_wsq + wp * wp
        self._drift_var = (1.0 - wp) * (self._drift_var + wp * delta * delta)
        self._posterior(self._mean, self._weights_sq)
        return self.excess

    def _data_variance(self, weights_sq: float) -> float:
        """The variance of the mean of s, from P's (inf until ``settle`` of samples)."""
        if self._count < self._settle:
            return math.inf
        w = 1.0 / min(self._count, self._cap)
        drift = self._drift_var / (1.0 - self._drift_wsq) * (w * w + self._oldest * self._oldest)
        return max(drift, self._noise_var * weights_sq)

    def _posterior(self, mean: float, weights_sq: float) -> None:
        data = self._data_variance(weights_sq)
        if math.isinf(self._prior_precision):
            self.excess, self.sigma = 0.0, 0.0
        elif math.isinf(data):
            self.excess, self.sigma = 0.0, self._prior_sigma()
        elif data <= 0.0:  # no noise floor (force_noise 0) and a constant force: the data alone
            self.excess, self.sigma = mean, 0.0
        else:
            precision = self._prior_precision + 1.0 / data
            self.excess, self.sigma = mean / data / precision, 1.0 / math.sqrt(precision)

    def run(self, travel: np.ndarray, damper_force: np.ndarray | None = None) -> StaticLoad:
        """:meth:`step` for a block of consecutive accepted samples: Delta R [N] and its 1-sigma at each."""
        s = self.stiffness * np.asarray(travel, dtype=float)
        if damper_force is not None:
            s = s - np.asarray(damper_force, dtype=float)
        return self.run_force(s)

    def run_force(self, s: np.ndarray) -> StaticLoad:
        """:meth:`run` given the force of each sample [N] (:meth:`step_force` for a block)."""
        s = np.asarray(s, dtype=float)
        n = s.size
        excess, sigma = np.zeros(n), np.zeros(n)
        if n == 0:
            return StaticLoad(excess, sigma)
        with np.errstate(invalid="ignore", over="ignore"):
            learnt = np.abs(s) <= self._limit
        if not np.all(learnt):  # some are not learnt from: one by one (rare)
            for k, value in enumerate(s.tolist()):
                excess[k], sigma[k] = self.step_force(value), self.sigma
            return StaticLoad(excess, sigma)
        counts = self._count + 1 + np.arange(n)
        mean, weights_sq = _forgotten(s, self._count, self._cap, self._mean, self._weights_sq)
        w = 1.0 / np.minimum(counts, self._cap)
        growing = int(np.searchsorted(counts, self._cap, side="right"))  # samples with weight 1/count
        oldest = np.empty(n)  # the oldest sample's weight: 1/k, then shrinking by 1 - w a sample
        oldest[:growing] = 1.0 / counts[:growing]
        o0 = float(oldest[growing - 1]) if growing else self._oldest
        oldest[growing:] = o0 * (1.0 - 1.0 / self._cap) ** np.arange(1, n - growing + 1)
        drift = self._drift + np.cumsum(s - np.concatenate([[self._mean], mean[:-1]]))
        drift_mean, drift_wsq = _forgotten(drift, self._count, self._drift_cap, self._drift_mean, self._drift_wsq)
        drift_var = _forgotten_variance(drift, drift_mean, self._count, self._drift_cap, self._drift_mean,
                                        self._drift_var)
        with np.errstate(divide="ignore", invalid="ignore"):  # the first sample's 1 - sum w^2 is 0: not yet used
            data = np.maximum(drift_var / (1.0 - drift_wsq) * (w * w + oldest * oldest), self._noise_var * weights_sq)
        data[counts < self._settle] = math.inf
        self._posterior_into(mean, data, excess, sigma)
        self._count += n
        self._mean, self._weights_sq, self._oldest = float(mean[-1]), float(weights_sq[-1]), float(oldest[-1])
        self._drift, self._drift_mean, self._drift_wsq = float(drift[-1]), float(drift_mean[-1]), float(drift_wsq[-1])
        self._drift_var = float(drift_var[-1])
        self.excess, self.sigma = float(excess[-1]), float(sigma[-1])
        return StaticLoad(excess, sigma)

    def _posterior_into(self, mean: np.ndarray, data: np.ndarray, excess: np.ndarray, sigma: np.ndarray) -> None:
        """:meth:`_posterior` for each sample of a block, given the variance of its mean (inf: the prior's)."""
        if math.isinf(self._prior_precision):
            excess[:], sigma[:] = 0.0, 0.0
            return
        with np.errstate(divide="ignore", invalid="ignore"):  # data 0 (no noise floor, a constant force): the data
            precision = self._prior_precision + 1.0 / data
            excess[:] = np.where(np.isinf(data), 0.0, np.where(data > 0.0, mean / data / precision, mean))
            sigma[:] = np.where(data > 0.0, 1.0 / np.sqrt(precision), 0.0)


def _forgotten(x: np.ndarray, count: int, cap: float, mean0: float, wsq0: float) -> tuple[np.ndarray, np.ndarray]:
    """The mean of x with weights 1/k up to ``cap`` samples, then 1/cap, after each sample of a block that follows
    ``count`` samples (whose mean and sum of squared normalised weights were ``mean0`` and ``wsq0``): the means and
    those sums."""
    n = x.size
    counts = count + 1 + np.arange(n)
    growing = int(np.searchsorted(counts, cap, side="right"))  # samples with weight 1/count
    mean, weights_sq = np.empty(n), np.empty(n)
    if growing:
        mean[:growing] = (count * mean0 + np.cumsum(x[:growing])) / counts[:growing]
        weights_sq[:growing] = 1.0 / counts[:growing]  # the plain mean's
    if growing < n:
        w = 1.0 / cap
        m0 = float(mean[growing - 1]) if growing else mean0
        q0 = float(weights_sq[growing - 1]) if growing else wsq0
        mean[growing:] = first_order(1.0 - w, x[growing:], m0, w)
        a = (1.0 - w) ** 2
        steps = np.arange(1, n - growing + 1)
        weights_sq[growing:] = a**steps * q0 + w * w * (1.0 - a**steps) / (1.0 - a)
    return mean, weights_sq


def _forgotten_variance(x: np.ndarray, mean: np.ndarray, count: int, cap: float, mean0: float,
                        var0: float) -> np.ndarray:
    """The variance of x with the weights of :func:`_forgotten` (whose ``mean`` it takes), after each sample:
    ``v_k = (1 - w)(v_(k-1) + w (x_k - mean_(k-1))^2)``; with w = 1/k that is
    ``k v_k = (k-1) v_(k-1) + (k-1)/k d^2``."""
    n = x.size
    counts = count + 1 + np.arange(n)
    growing = int(np.searchsorted(counts, cap, side="right"))
    delta = x - np.concatenate([[mean0], mean[:-1]])
    var = np.empty(n)
    if growing:
        k = counts[:growing]
        var[:growing] = (count * var0 + np.cumsum((k - 1) / k * delta[:growing] ** 2)) / k
    if growing < n:
        w = 1.0 / cap
        v0 = float(var[growing - 1]) if growing else var0
        var[growing:] = first_order(1.0 - w, delta[growing:] ** 2, v0, (1.0 - w) * w)
    return var
