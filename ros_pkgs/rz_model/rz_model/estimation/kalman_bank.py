"""A bank of steady-state Kalman filters weighted by their recent innovations (multiple-model adaptive estimation).

Every member is a :class:`~rz_model.estimation.kalman.SteadyStateKalman` on the same model and the
same measurements, with its own process noise q_i.  Member i's innovation follows from its
posterior, ``e_i[k] = (z[k] - x_i[k][0]) / (1 - K_i[0])``, and has the steady-state variance
``S_i = r / (1 - K_i[0])``.  Its log-likelihood over an exponentially forgotten window,
``l_i[k] = lambda l_i[k-1] - (e_i[k]^2 / S_i + log S_i) / 2`` (the forgotten innovation energy
over S_i plus the forgotten sample count times log S_i, halved and negated), is a first-order
linear recurrence; the weights are its softmax.  The estimate is the weighted mean of the
members' states and its variance the mixture's, ``sum w_i (P_i + (x_i - x)^2)``.

Members never exchange state (no interaction, as in the IMM), so each is a linear
recurrence and a block runs vectorised (:class:`~rz_model.physics.recurrence.LinearRecurrence`, and
one :func:`~rz_model.physics.recurrence.first_order` per statistic).  :meth:`KalmanBank.step` does the
same arithmetic one sample at a time: the members' (and the flight filter's) states are stacked into one
vector, so that one matrix product gives every new state, every member's estimated component and every scaled
innovation ``e_i / sqrt(2 S_i)``; the likelihoods and weights follow in plain floats.  Both
paths agree to rounding.  Because the weights are recomputed from a forgotten window rather
than multiplied up, no member is ever locked out.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from operator import mul
from typing import NamedTuple

import numpy as np

from rz_model.estimation.kalman import SteadyStateKalman
from rz_model.physics.recurrence import first_order

__all__ = ["BankOutput", "BankStep", "FlightModel", "KalmanBank"]


class FlightModel(NamedTuple):
    """The hypothesis that the component is pinned at ``value`` (a wheel in the air: R_z = 0).

    ``filter`` tracks the measurement under that hypothesis with the input ``u + input_offset``;
    its innovations over a short window (``forgetting``) are weighed against the bank's.
    """

    filter: SteadyStateKalman
    input_offset: float
    value: float
    forgetting: float


class BankStep(NamedTuple):
    """The bank's estimate of one component after one sample (:meth:`KalmanBank.step`): ``mean``, the
    weighted mean of the members' posterior component, and ``variance``, its mixture variance, in the
    component's unit and its square (for the observer's force component F: [N] and [N^2])."""

    mean: float
    variance: float


class BankOutput(NamedTuple):
    """The bank's estimate of one component at each sample of a block (:meth:`KalmanBank.run`)."""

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
        flight: The hypothesis weighed against the whole bank over a short window, if any.
    """

    def __init__(self, members: Sequence[SteadyStateKalman], r: float, forgetting: float, component: int,
                 flight: FlightModel | None = None) -> None:
        self.members = list(members)
        self.flight = flight
        self.forgetting = float(forgetting)
        self.component = component
        filters = [*self.members, *([flight.filter] if flight is not None else [])]
        inv_gain = np.array([1.0 / (1.0 - f.gain[0]) for f in filters])  # innovation = (z - posterior L) / (1 - K0)
        s = r * inv_gain  # steady-state innovation variances
        self._inv_gain = inv_gain[:len(self.members)]
        self._s = s[:len(self.members)]
        self._flight_s = float(s[-1])  # the flight filter's innovation variance (meaningful with a flight model)
        self._half_log_s = (0.5 * np.log(s)).tolist()  # each sample's -log S / 2 in the likelihood
        self._var = [float(m.covariance[component, component]) for m in self.members]
        self.settle_samples = max(m.settle_samples for m in self.members)  # the slowest start-up transient
        self._stack(filters, (inv_gain / np.sqrt(2.0 * s)).tolist())
        self.reset()

    def _stack(self, filters: list[SteadyStateKalman], scales: list[float]) -> None:
        """The matrices of :meth:`step`: ``y = M v`` with ``v = [x_1 .. x_n, x_f, u_prev, z, 1]``.

        ``y`` holds the new stacked state, then each member's estimated component, then each
        filter's scaled innovation ``e / sqrt(2 S)`` (members first, the flight filter last).  The
        ``start`` matrix does the same for a fresh bank, whose first sample initialises every state
        to ``[z, 0, ...]`` and carries no innovation.
        """
        n = sum(f.dim for f in filters)
        m = len(self.members)
        u_col, z_col, one_col = n, n + 1, n + 2
        step = np.zeros((n + m + len(filters), n + 3))
        start = np.zeros_like(step)
        self._offsets = []
        offset = 0
        for j, f in enumerate(filters):
            rows = slice(offset, offset + f.dim)
            step[rows, rows] = f.transition
            step[rows, u_col] = f.input_gain
            step[rows, z_col] = f.gain
            if j == m and self.flight is not None:  # the flight filter's input is u + input_offset
                step[rows, one_col] = f.input_gain * self.flight.input_offset
            start[offset, z_col] = 1.0
            if j < m:
                step[n + j] = step[offset + self.component]
                start[n + j] = start[offset + self.component]
            step[n + m + j] = -scales[j] * step[offset]
            step[n + m + j, z_col] += scales[j]
            self._offsets.append(offset)
            offset += f.dim
        self._filters = filters
        self._step_matrix, self._start_matrix = step, start
        self._n = n
        self._v = np.zeros(n + 3)
        self._v[one_col] = 1.0
        self._stacked = False  # True while _v, not the filters, holds the states

    def reset(self) -> None:
        """Forget the states and the innovation statistics."""
        self._stacked = False
        self._v[:self._n + 1] = 0.0  # states and input: the start matrix reads only z and the 1, but a stale
        # inf times its zero column would be NaN, for good
        for f in self._filters:
            f.reset()
        # The prior: a full window of innovations at the middle member's variance, so a restart begins
        # by trusting the middle of the bank, not all members equally; the data take over within a window.
        prior = 1.0 / (1.0 - self.forgetting)
        middle = float(np.sort(self._s)[len(self.members) // 2])
        self._ll = (-0.5 * prior * (middle / self._s + np.log(self._s))).tolist()
        self._since = 0  # samples since the reset: the likelihoods wait for every member's start-up transient
        self._short_ll = [0.0] * len(self.members)  # short-window likelihoods, for the flight test
        self._f_ll = 0.0

    def _unstack(self) -> None:
        """Hand the stacked states back to the filters (before a block)."""
        if not self._stacked:
            return
        states = self._v[:self._n]
        u = float(self._v[self._n])
        for f, offset in zip(self._filters, self._offsets, strict=True):
            f.state = states[offset:offset + f.dim].copy()
            f.last_input = u
        if self.flight is not None:
            self.flight.filter.last_input = u + self.flight.input_offset
        self._stacked = False

    def predict(self, steps: int) -> None:
        """Carry every filter over ``steps`` missing samples (:meth:`SteadyStateKalman.predict`).

        The likelihoods see no innovation there, so they stay as they were.
        """
        self._unstack()
        for f in self._filters:
            f.predict(steps)

    def run(self, z: np.ndarray, u: np.ndarray | None = None) -> BankOutput:
        """Filter a block; same numbers as :meth:`step` on each sample."""
        z = np.asarray(z, dtype=float)
        self._unstack()
        fresh = self.members[0].state is None
        states = [m.run(z, u) for m in self.members]
        if z.size == 0:
            empty = np.empty(0)
            return BankOutput(empty, empty, np.empty((0, len(self.members))))
        lam = self.forgetting
        x_c = np.stack([s[:, self.component] for s in states], axis=1)
        e = np.stack([(z - s[:, 0]) for s in states], axis=1) * self._inv_gain
        if fresh:
            e[0] = 0.0  # the first sample initialises; it carries no innovation
        gain = -0.5 * e * e / self._s - self._half_log_s[:len(self.members)]  # each sample's log-likelihood
        held = min(z.size, max(0, self.settle_samples - self._since))  # samples that keep the prior
        self._since += z.size
        ll = np.empty_like(e)
        ll[:held] = self._ll
        if held < z.size:
            ll[held:] = first_order(lam, gain[held:], np.asarray(self._ll))
        self._ll = ll[-1].tolist()
        top = ll.max(axis=1, keepdims=True)
        w = np.exp(ll - top)
        total = w.sum(axis=1, keepdims=True)
        w /= total
        mean = np.sum(w * x_c, axis=1)
        variance = np.sum(w * (np.asarray(self._var) + (x_c - mean[:, None]) ** 2), axis=1)
        if self.flight is not None:
            log_w = ll - (top + np.log(total))
            mean, variance = self._flight_block(z, u, gain, log_w, mean, variance)
        return BankOutput(mean, variance, w)

    def _flight_block(self, z: np.ndarray, u: np.ndarray | None, gain: np.ndarray, log_w: np.ndarray,
                      mean: np.ndarray, variance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        fl = self.flight
        assert fl is not None
        lam = fl.forgetting
        uf = (np.zeros_like(z) if u is None else np.asarray(u, dtype=float)) + fl.input_offset
        fresh = fl.filter.state is None
        xf = fl.filter.run(z, uf)
        ef = (z - xf[:, 0]) / (1.0 - fl.filter.gain[0])
        if fresh:
            ef[0] = 0.0
        short = first_order(lam, gain, np.asarray(self._short_ll))
        flight_ll = first_order(lam, -0.5 * ef * ef / self._flight_s - self._half_log_s[-1], self._f_ll)
        self._short_ll = short[-1].tolist()
        self._f_ll = float(flight_ll[-1])
        contact = short + log_w
        top = contact.max(axis=1)
        contact_ll = top + np.log(np.sum(np.exp(contact - top[:, None]), axis=1))
        p = 0.5 * (1.0 + np.tanh(0.5 * np.clip(flight_ll - contact_ll, -700.0, 700.0)))  # the logistic, overflow-free
        out = (1.0 - p) * mean + p * fl.value
        var = (1.0 - p) * (variance + (mean - out) ** 2) + p * (fl.value - out) ** 2
        return out, var

    def step(self, z: float, u: float = 0.0) -> BankStep:
        """One sample (the live path): one matrix product, then the likelihoods and weights in plain floats.

        Returns:
            The mean and mixture variance of the component.
        """
        v, n = self._v, self._n
        fresh = False
        if not self._stacked:  # after a reset or a block: take the filters' states
            fresh = self.members[0].state is None
            if not fresh:
                for f, offset in zip(self._filters, self._offsets, strict=True):
                    v[offset:offset + f.dim] = f.state_list
                v[n] = self.members[0].last_input
            self._stacked = True
        v[n + 1] = z
        y = (self._start_matrix if fresh else self._step_matrix) @ v
        v[:n] = y[:n]
        v[n] = u
        m = len(self.members)
        out = y[n:].tolist()
        comps, scaled = out[:m], out[m:2 * m]
        half_log_s = self._half_log_s
        lam = self.forgetting
        if self._since >= self.settle_samples:
            self._ll = [lam * a - x * x - h for a, x, h in zip(self._ll, scaled, half_log_s, strict=False)]
        self._since += 1
        ll = self._ll
        top = max(ll)
        w = [math.exp(a - top) for a in ll]
        total = sum(w)
        mean = sum(map(mul, w, comps)) / total
        # sum w (P + (x - mean)^2) / sum w, as the block path: no cancellation, no inf - inf. Products, not
        # powers: a float power raises OverflowError where a product gives inf (refused downstream)
        variance = sum([a * (b + (c - mean) * (c - mean)) for a, b, c in zip(w, self._var, comps, strict=True)]) / total
        fl = self.flight
        if fl is None:
            return BankStep(mean, variance)
        lam_f = fl.forgetting
        self._short_ll = short = [lam_f * a - x * x - h for a, x, h in zip(self._short_ll, scaled, half_log_s,
                                                                            strict=False)]
        xf = out[2 * m]
        self._f_ll = flight_ll = lam_f * self._f_ll - xf * xf - half_log_s[m]
        norm = top + math.log(total)  # log w_i = ll_i - norm
        contact = [a + b for a, b in zip(short, ll, strict=True)]
        top = max(contact)
        contact_ll = top + math.log(sum(map(math.exp, [a - top for a in contact]))) - norm
        p = 0.5 * (1.0 + math.tanh(0.5 * max(-700.0, min(700.0, flight_ll - contact_ll))))
        out_mean = (1.0 - p) * mean + p * fl.value
        d_mean, d_value = mean - out_mean, fl.value - out_mean
        return BankStep(out_mean, (1.0 - p) * (variance + d_mean * d_mean) + p * d_value * d_value)
