"""A bank of steady-state Kalman filters weighted by their recent innovations (multiple-model adaptive estimation).

Every member is a :class:`~rz_model.kalman.SteadyStateKalman` on the same model and the
same measurements, with its own process noise q_i.  Member i's innovation follows from its
posterior, ``e_i[k] = (z[k] - x_i[k][0]) / (1 - K_i[0])``, and has the steady-state variance
``S_i = r / (1 - K_i[0])``.  Its exponentially forgotten innovation energy
``J_i[k] = lambda J_i[k-1] + e_i[k]^2`` and the forgotten sample count
``n[k] = lambda n[k-1] + 1`` are first-order linear recurrences; the member's log-likelihood
over that window, ``-(J_i / S_i + n log S_i) / 2``, gives the weights by a softmax.  The
estimate is the weighted mean of the members' states and its variance the mixture's,
``sum w_i (P_i + (x_i - x)^2)``.

Members never exchange state (no interaction, as in the IMM), so each is a linear
recurrence and a block runs vectorised (:class:`~rz_model.recurrence.LinearRecurrence`, one
``lfilter`` per statistic); :meth:`KalmanBank.step` does the same arithmetic one sample at a
time in plain floats.  Both agree to rounding.  Because the weights are recomputed from a
forgotten window rather than multiplied up, no member is ever locked out.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from scipy.signal import lfilter

from rz_model.kalman import SteadyStateKalman

__all__ = ["BankOutput", "FlightModel", "KalmanBank"]


class FlightModel(NamedTuple):
    """The hypothesis that the component is pinned at ``value`` (a wheel in the air: R_z = 0).

    ``filter`` tracks the measurement under that hypothesis with the input ``u + input_offset``;
    its innovations over a short window (``forgetting``) are weighed against the bank's.
    """

    filter: SteadyStateKalman
    input_offset: float
    value: float
    forgetting: float


class BankOutput(NamedTuple):
    """The bank's estimate of one component at each sample of a block."""

    mean: np.ndarray  # weighted mean of the members' posterior component
    variance: np.ndarray  # mixture variance of that component
    weights: np.ndarray  # shape (N, members)


class KalmanBank:
    """Steady-state Kalman filters side by side, combined by their forgotten innovation likelihoods.

    Args:
        members: The filters (same model and measurement, different process noise).
        r: Their measurement-noise variance.
        forgetting: lambda in (0, 1): the innovation window is 1 / (1 - lambda) samples long.
        component: The state component estimated (its mean and mixture variance are returned).
    """

    def __init__(self, members: Sequence[SteadyStateKalman], r: float, forgetting: float, component: int,
                 flight: FlightModel | None = None) -> None:
        self.members = list(members)
        self.flight = flight
        if flight is not None:
            self._f_inv_gain = 1.0 / (1.0 - flight.filter.gain[0])
            self._f_log_s = math.log(r * self._f_inv_gain)
            self._f_inv_s = 1.0 / (r * self._f_inv_gain)
        self.forgetting = float(forgetting)
        self.component = component
        k0 = np.array([m.gain[0] for m in self.members])
        self._inv_gain = 1.0 / (1.0 - k0)  # innovation = (z - posterior L) / (1 - K0)
        self._s = r * self._inv_gain  # steady-state innovation variances
        self._log_s = np.log(self._s)
        self._var = np.array([m.covariance[component, component] for m in self.members])
        self.settle_samples = max(m.settle_samples for m in self.members)  # the slowest start-up transient
        self._floats = (self._inv_gain.tolist(), (1.0 / self._s).tolist(), self._log_s.tolist(), self._var.tolist())
        self.reset()

    def reset(self) -> None:
        """Forget the states and the innovation statistics."""
        for m in self.members:
            m.reset()
        # The prior: a full window of innovations at the middle member's variance, so a restart begins
        # by trusting the middle of the bank, not all members equally; the data take over within a window.
        prior = 1.0 / (1.0 - self.forgetting)
        middle = float(np.sort(self._s)[len(self.members) // 2])
        self._energy = [prior * middle] * len(self.members)
        self._count = prior
        self._since = 0  # samples since the reset: the likelihoods wait for every member's start-up transient
        self._short = [0.0] * len(self.members)  # short-window energies, for the flight test
        self._f_energy = 0.0
        self._f_count = 0.0
        if self.flight is not None:
            self.flight.filter.reset()

    def _log_weights(self, energy: np.ndarray, count: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(weights, log weights) from the forgotten innovation energies and counts."""
        log_like = -0.5 * (energy / self._s + count[:, None] * self._log_s)
        top = log_like.max(axis=1, keepdims=True)
        w = np.exp(log_like - top)
        total = w.sum(axis=1, keepdims=True)
        return w / total, log_like - (top + np.log(total))

    def update(self, z: np.ndarray, u: np.ndarray | None = None) -> BankOutput:
        """Filter a block; same numbers as :meth:`step` on each sample."""
        z = np.asarray(z, dtype=float)
        fresh = self.members[0].state is None
        states = [m.update(z, u) for m in self.members]
        if z.size == 0:
            empty = np.empty(0)
            return BankOutput(empty, empty, np.empty((0, len(self.members))))
        lam = self.forgetting
        x_c = np.stack([s[:, self.component] for s in states], axis=1)
        e = np.stack([(z - s[:, 0]) for s in states], axis=1) * self._inv_gain
        if fresh:
            e[0] = 0.0  # the first sample initialises; it carries no innovation
        held = min(z.size, max(0, self.settle_samples - self._since))  # samples that keep the prior
        self._since += z.size
        energy = np.empty_like(e)
        count = np.empty(z.size)
        energy[:held], count[:held] = self._energy, self._count
        if held < z.size:
            energy[held:] = lfilter([1.0], [1.0, -lam], e[held:] ** 2, axis=0,
                                    zi=(lam * np.asarray(self._energy))[None, :])[0]
            count[held:] = lfilter([1.0], [1.0, -lam], np.ones(z.size - held), zi=[lam * self._count])[0]
        self._energy = energy[-1].tolist()
        self._count = float(count[-1])
        w, log_w = self._log_weights(energy, count)
        mean = np.sum(w * x_c, axis=1)
        variance = np.sum(w * (self._var + (x_c - mean[:, None]) ** 2), axis=1)
        if self.flight is not None:
            mean, variance = self._flight_block(z, u, e, log_w, mean, variance)
        return BankOutput(mean, variance, w)

    def _flight_block(self, z: np.ndarray, u: np.ndarray | None, e: np.ndarray, log_w: np.ndarray, mean: np.ndarray,
                      variance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        fl = self.flight
        assert fl is not None
        lam = fl.forgetting
        uf = (np.zeros_like(z) if u is None else np.asarray(u, dtype=float)) + fl.input_offset
        fresh = fl.filter.state is None
        xf = fl.filter.update(z, uf)
        ef = (z - xf[:, 0]) * self._f_inv_gain
        if fresh:
            ef[0] = 0.0
        short = lfilter([1.0], [1.0, -lam], e * e, axis=0, zi=(lam * np.asarray(self._short))[None, :])[0]
        f_energy = lfilter([1.0], [1.0, -lam], ef * ef, zi=[lam * self._f_energy])[0]
        f_count = lfilter([1.0], [1.0, -lam], np.ones(z.size), zi=[lam * self._f_count])[0]
        self._short = short[-1].tolist()
        self._f_energy, self._f_count = float(f_energy[-1]), float(f_count[-1])
        contact = -0.5 * (short / self._s + f_count[:, None] * self._log_s) + log_w
        top = contact.max(axis=1)
        contact_ll = top + np.log(np.sum(np.exp(contact - top[:, None]), axis=1))
        flight_ll = -0.5 * (f_energy * self._f_inv_s + f_count * self._f_log_s)
        p = 0.5 * (1.0 + np.tanh(0.5 * np.clip(flight_ll - contact_ll, -700.0, 700.0)))  # the logistic, overflow-free
        out = (1.0 - p) * mean + p * fl.value
        var = (1.0 - p) * (variance + (mean - out) ** 2) + p * (fl.value - out) ** 2
        return out, var

    def step(self, z: float, u: float = 0.0) -> tuple[float, float]:
        """One sample in plain floats (the live path).

        Returns:
            (mean, mixture variance) of the component.
        """
        fresh = not self.members[0].state_list
        inv_gain, inv_s, log_s, var = self._floats
        lam = self.forgetting
        learning = self._since >= self.settle_samples
        self._since += 1
        count = lam * self._count + 1.0 if learning else self._count
        self._count = count
        fl = self.flight
        lam_f = fl.forgetting if fl is not None else 0.0
        f_count = lam_f * self._f_count + 1.0
        comps = []
        log_like = []
        short_ll = []
        energy, short = self._energy, self._short
        for i, m in enumerate(self.members):
            x = m.step(z, u)
            e = 0.0 if fresh else (z - x[0]) * inv_gain[i]
            e2 = e * e
            if learning:
                energy[i] = lam * energy[i] + e2
            comps.append(x[self.component])
            log_like.append(-0.5 * (energy[i] * inv_s[i] + count * log_s[i]))
            if fl is not None:
                short[i] = lam_f * short[i] + e2
                short_ll.append(-0.5 * (short[i] * inv_s[i] + f_count * log_s[i]))
        top = max(log_like)
        w = [math.exp(v - top) for v in log_like]
        total = sum(w)
        mean = sum(wi * c for wi, c in zip(w, comps, strict=True)) / total
        # d * d, not d ** 2: a float power raises OverflowError where a product gives inf (refused downstream)
        variance = sum(wi * (vi + (c - mean) * (c - mean)) for wi, vi, c in zip(w, var, comps, strict=True)) / total
        if fl is None:
            return mean, variance
        xf = fl.filter.step(z, u + fl.input_offset)
        ef = 0.0 if fresh else (z - xf[0]) * self._f_inv_gain
        self._f_energy = lam_f * self._f_energy + ef * ef
        self._f_count = f_count
        flight_ll = -0.5 * (self._f_energy * self._f_inv_s + f_count * self._f_log_s)
        norm = top + math.log(total)  # log w_i = log_like_i - norm
        contact = [s_ll + ll - norm for s_ll, ll in zip(short_ll, log_like, strict=True)]
        top = max(contact)
        contact_ll = top + math.log(sum(math.exp(v - top) for v in contact))
        p = 0.5 * (1.0 + math.tanh(0.5 * max(-700.0, min(700.0, flight_ll - contact_ll))))
        out = (1.0 - p) * mean + p * fl.value
        return out, (1.0 - p) * (variance + (mean - out) * (mean - out)) + p * (fl.value - out) * (fl.value - out)
