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
* its variance: s is correlated over the suspension's own periods, so its samples are grouped in
  blocks of ``block`` seconds whose means are nearly independent (batch means).  The forgotten
  variance of the block means, times the block length and the sum of the squared sample weights,
  is the variance of the mean; it is at least the sensor noise's own, (K_s sigma_L)^2 times that
  sum, so a still, quantised sensor never claims zero;
* a prior: Delta R = 0 with 1-sigma ``payload_sigma`` x m_s g (the nominal vehicle, as well as
  the user knows it); the estimate is the precision-weighted mean of prior and data.  Until
  :data:`MIN_BLOCKS` blocks are in, it is the prior's.

What it cannot tell apart: a zero error of the sensor (``sensor.bias``) is a payload of K_s x bias;
an asymmetric damper's mean force ("jacking") and a grade's load transfer shift the mean too.

The observer uses Delta R as a known input (:mod:`rz_model.estimation.observer`): the payload adds
``(m_u / m_s) Delta R`` to eq 19's m_u L'' (the body's extra weight pushes the wheel down
through the spring, which the travel already shows, but the model's ``(1 + m_u/m_s)`` inertia
factor would otherwise scale it), so an error e in Delta R moves R_z by only (m_u/m_s) e.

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

__all__ = ["FORCE_LIMIT", "MIN_BLOCKS", "StaticLoad", "StaticLoadEstimator"]

#: Blocks of travel before the data count: a variance from fewer is too rough to weigh them by.
MIN_BLOCKS = 3
#: |K_s L - F_sd| beyond this x R_z,s is not learnt from.
FORCE_LIMIT = 10.0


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
        block: Length of the batch-means blocks [s].
        payload_sigma: Prior 1-sigma of the payload, x the nominal sprung weight m_s g.
        force_noise: The white noise of one sample of the force [N], the variance floor (the travel's:
            K_s sigma_L).
        converged_fraction: Converged while the 1-sigma is at most this x the nominal R_z,s.
    """

    def __init__(self, corner: CornerParams, rate_hz: float, window: float, block: float, payload_sigma: float,
                 force_noise: float, converged_fraction: float) -> None:
        self.stiffness = corner.suspension_stiffness
        self.nominal = static_normal_reaction(corner)
        self.gravity = corner.gravity
        self._cap = max(1.0, window * rate_hz)  # samples: 1 / the forgotten weight
        self._block = max(1, round(block * rate_hz))
        self._block_cap = max(1.0, window / (self._block / rate_hz))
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
        return cls(corner, rate_hz, estimator.static_load_window, estimator.static_load_block,
                   estimator.payload_sigma, corner.suspension_stiffness * estimator.noise_std,
                   estimator.static_load_converged)

    def reset(self) -> None:
        """Forget everything: back to the prior (a new vehicle, or a reconfiguration)."""
        self._count = 0  # samples taken
        self._mean = 0.0  # the forgotten mean of s
        self._weights_sq = 0.0  # the sum of the squared normalised weights behind it
        self._block_sum = 0.0
        self._block_fill = 0
        self._blocks = 0
        self._block_mean = 0.0  # forgotten mean and variance of the block means
        self._block_var = 0.0
        self._block_weights_sq = 0.0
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
        self._mean += w * (s - self._mean)
        self._weights_sq = (1.0 - w) * (1.0 - w) * self._weights_sq + w * w
        self._block_sum += s
        self._block_fill += 1
        if self._block_fill == self._block:
            self._close_block(self._block_sum / self._block)
            self._block_sum, self._block_fill = 0.0, 0
        self._posterior(self._mean, self._weights_sq)
        return self.excess

    def _close_block(self, b: float) -> None:
        self._blocks += 1
        w = 1.0 / min(self._blocks, self._block_cap)
        delta = b - self._block_mean
        self._block_mean += w * delta
        self._block_var = (1.0 - w) * (self._block_var + w * delta * delta)
        self._block_weights_sq = (1.0 - w) * (1.0 - w) * self._block_weights_sq + w * w

    def _data_variance(self, weights_sq: float) -> float:
        """The variance of the mean of s, from the block means (inf before two blocks)."""
        if self._blocks < MIN_BLOCKS:
            return math.inf
        unbiased = self._block_var / (1.0 - self._block_weights_sq)
        return max(unbiased * self._block, self._noise_var) * weights_sq

    def _posterior(self, mean: float, weights_sq: float) -> None:
        data = self._data_variance(weights_sq)
        if math.isinf(self._prior_precision):
            self.excess, self.sigma = 0.0, 0.0
        elif math.isinf(data):
            self.excess, self.sigma = 0.0, self._prior_sigma()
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
        mean, weights_sq = self._means(s)
        before = np.concatenate([[0.0], np.cumsum(s)])  # before[i]: the sum of s[:i]
        # Blocks close at these samples; a closing sample already sees the new block statistics, as in step.
        closes = np.flatnonzero((self._block_fill + 1 + np.arange(n)) % self._block == 0).tolist()
        open_from, segment = 0, 0  # the first sample of the open block, of the segment under one set of statistics
        for close in closes:
            self._posterior_into(mean, weights_sq, excess, sigma, segment, close)
            self._close_block((self._block_sum + before[close + 1] - before[open_from]) / self._block)
            self._block_sum, open_from, segment = 0.0, close + 1, close
        self._posterior_into(mean, weights_sq, excess, sigma, segment, n)
        self._block_sum += float(before[n] - before[open_from])
        self._block_fill = (self._block_fill + n) % self._block
        self._count += n
        self._mean, self._weights_sq = float(mean[-1]), float(weights_sq[-1])
        self.excess, self.sigma = float(excess[-1]), float(sigma[-1])
        return StaticLoad(excess, sigma)

    def _means(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The forgotten mean of s and the sum of its squared weights after each sample of a block."""
        n = s.size
        counts = self._count + 1 + np.arange(n)
        growing = int(np.searchsorted(counts, self._cap, side="right"))  # samples with weight 1/count
        mean, weights_sq = np.empty(n), np.empty(n)
        if growing:
            mean[:growing] = (self._count * self._mean + np.cumsum(s[:growing])) / counts[:growing]
            weights_sq[:growing] = 1.0 / counts[:growing]  # the plain mean's
        if growing < n:
            w = 1.0 / self._cap
            m0 = float(mean[growing - 1]) if growing else self._mean
            q0 = float(weights_sq[growing - 1]) if growing else self._weights_sq
            mean[growing:] = first_order(1.0 - w, s[growing:], m0, w)
            a = (1.0 - w) ** 2
            steps = np.arange(1, n - growing + 1)
            weights_sq[growing:] = a**steps * q0 + w * w * (1.0 - a**steps) / (1.0 - a)
        return mean, weights_sq

    def _posterior_into(self, mean: np.ndarray, weights_sq: np.ndarray, excess: np.ndarray, sigma: np.ndarray,
                        start: int, stop: int) -> None:
        """:meth:`_posterior` for samples [start, stop), under the block statistics as they are now."""
        if start >= stop:
            return
        if math.isinf(self._prior_precision):
            excess[start:stop], sigma[start:stop] = 0.0, 0.0
            return
        if self._blocks < MIN_BLOCKS:
            excess[start:stop], sigma[start:stop] = 0.0, self._prior_sigma()
            return
        unbiased = self._block_var / (1.0 - self._block_weights_sq)
        data = max(unbiased * self._block, self._noise_var) * weights_sq[start:stop]
        precision = self._prior_precision + 1.0 / data
        excess[start:stop] = mean[start:stop] / data / precision
        sigma[start:stop] = 1.0 / np.sqrt(precision)
