"""A steady-state Kalman filter for linear time-invariant models, live and vectorised.

With a fixed gain the filter is itself a linear recurrence,
``x[k] = (I - K H)(Phi x[k-1] + Gamma u[k-1]) + K z[k]``, so long blocks run
through :class:`~rz_model.physics.recurrence.LinearRecurrence` and short ones (a live
node's few samples per wake-up) through plain float arithmetic.  Both give the
same numbers up to rounding.
"""

from __future__ import annotations

import math

import numpy as np

from rz_model.physics.recurrence import LinearRecurrence

__all__ = ["SteadyStateKalman", "discretise"]

_VECTOR_THRESHOLD = 64  # blocks at least this long take the vectorised path


def discretise(a: np.ndarray, b: np.ndarray, g: np.ndarray, q: float,
               dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact discretisation of ``x' = A x + b u + g w`` with u held over the step and w white of PSD q.

    Returns:
        (Phi, Gamma, Qd), the process-noise covariance by Van Loan's method.
    """
    from scipy.linalg import expm  # here, not at import: nodes that never build a filter skip scipy.linalg

    n = a.shape[0]
    van_loan = np.zeros((2 * n, 2 * n))
    van_loan[:n, :n] = -a
    van_loan[:n, n:] = q * np.outer(g, g)
    van_loan[n:, n:] = a.T
    e = expm(van_loan * dt)
    phi = e[n:, n:].T
    qd = phi @ e[:n, n:]
    held = np.zeros((n + 1, n + 1))
    held[:n, :n] = a
    held[:n, n] = b
    gamma = expm(held * dt)[:n, n]
    return phi, gamma, 0.5 * (qd + qd.T)


class SteadyStateKalman:
    """Fixed-gain Kalman filter measuring the first state component.

    Args:
        phi: Transition matrix.
        gamma: Gain of the scalar known input, held over the step.
        qd: Process-noise covariance per step.
        r: Measurement-noise variance.
    """

    def __init__(self, phi: np.ndarray, gamma: np.ndarray, qd: np.ndarray, r: float) -> None:
        from scipy.linalg import solve_discrete_are  # here, not at import, as in discretise

        n = phi.shape[0]
        h = np.zeros((1, n))
        h[0, 0] = 1.0
        p_pred = solve_discrete_are(phi.T, h.T, qd, np.array([[r]]))
        self.gain = (p_pred @ h.T / (h @ p_pred @ h.T + r))[:, 0]
        correct = np.eye(n) - np.outer(self.gain, h[0])
        self.phi, self.gamma = phi, gamma  # the model, for predicting through missing samples
        self.covariance = correct @ p_pred  # steady-state posterior covariance of the state error
        self.transition = correct @ phi
        self.input_gain = correct @ gamma
        self._recurrence = LinearRecurrence(self.transition)
        slowest = float(np.max(np.abs(np.linalg.eigvals(self.transition))))
        self.settle_samples = math.ceil(math.log(1e-3) / math.log(slowest))  # start-up transient below 1e-3
        self.dim = n
        self._lists = (self.transition.tolist(), self.gain.tolist(), self.input_gain.tolist())
        self._rows = list(zip(self._lists[0], self._lists[2], self._lists[1], strict=True))  # (a_r, g_r, k_r)
        self._state_list: list[float] = []
        self._array: np.ndarray | None = None
        self.reset()

    @property
    def state(self) -> np.ndarray | None:
        """The posterior state after the last sample, or None before the first (a copy made on demand)."""
        if self._array is None and self._state_list:
            self._array = np.array(self._state_list)
        return self._array

    @state.setter
    def state(self, value: np.ndarray | None) -> None:
        if value is None:
            self._array, self._state_list = None, []
        else:
            self._array = np.asarray(value, dtype=float)
            self._state_list = self._array.tolist()

    def reset(self) -> None:
        """Forget the state; the next measurement re-initialises it."""
        self.state = None
        self.last_input = 0.0  # the input applied from the last sample on (it drives the next step)
        self.count = 0

    def run(self, z: np.ndarray, u: np.ndarray | None = None) -> np.ndarray:
        """Filter a block of measurements (and the inputs applied from each sample on).

        Returns:
            Posterior states, shape ``(N, n)``.
        """
        z = np.asarray(z, dtype=float)
        u = np.zeros_like(z) if u is None else np.asarray(u, dtype=float)
        if z.size == 0:
            return np.empty((0, self.dim))
        if not self._state_list:
            start = np.zeros(self.dim)
            start[0] = z[0]
            self.state = start
            self.last_input = float(u[0])
            previous = np.concatenate([[u[0]], u[:-1]])
            first = True
        else:
            previous = np.concatenate([[self.last_input], u[:-1]])
            first = False
        if z.size >= _VECTOR_THRESHOLD:
            forcing = previous[:, None] * self.input_gain + z[:, None] * self.gain
            x0 = np.array(self._state_list)
            if first:  # the first sample initialises rather than updates
                forcing = forcing[1:]
                states, final = self._recurrence.run(x0[None, :], forcing[None, :, :])
                out = np.concatenate([x0[None, :], states[0, 1:], final], axis=0)
            else:
                states, final = self._recurrence.run(x0[None, :], forcing[None, :, :])
                out = np.concatenate([states[0, 1:], final], axis=0)
            self.state = final[0].copy()
            self._state_list = self.state.tolist()
        else:
            out = self._scalar(z, previous, first)
        self.last_input = float(u[-1])
        self.count += z.size
        return out

    @property
    def state_list(self) -> list[float]:
        """The posterior state after the last sample, in plain floats (the live path's copy)."""
        return self._state_list

    def step(self, z: float, u: float = 0.0) -> list[float]:
        """Filter one measurement in plain floats (the live path); same arithmetic as short blocks."""
        if not self._state_list:
            start = np.zeros(self.dim)
            start[0] = z
            self.state = start
            self.last_input = u
            self.count = 1
            self._state_list = self.state.tolist()
            return list(self._state_list)
        x = self._state_list
        ui = self.last_input
        if self.dim == 4:  # unrolled, in the order sum() adds: the same rounding as _scalar
            x0, x1, x2, x3 = x
            x = [a[0] * x0 + a[1] * x1 + a[2] * x2 + a[3] * x3 + g * ui + k * z for a, g, k in self._rows]
        else:
            rows = range(self.dim)
            x = [sum(a[c] * x[c] for c in rows) + g * ui + k * z for a, g, k in self._rows]
        self._state_list = x
        self._array = None
        self.last_input = u
        self.count += 1
        return x

    def predict(self, steps: int) -> None:
        """Carry the state over ``steps`` samples that never came: the model alone, the last input held.

        The next measurement then corrects the prediction as usual.  Nothing to do before the first.
        """
        if not self._state_list or steps <= 0:
            return
        x = np.array(self._state_list)
        for _ in range(steps):
            x = self.phi @ x + self.gamma * self.last_input
        self.state = x

    def _scalar(self, z: np.ndarray, previous: np.ndarray, first: bool) -> np.ndarray:
        a = self.transition.tolist()
        k = self.gain.tolist()
        g = self.input_gain.tolist()
        n = self.dim
        x = self.state.tolist()  # type: ignore[union-attr]
        out = np.empty((z.size, n))
        start = 0
        if first:
            out[0] = x
            start = 1
        zl, ul = z.tolist(), previous.tolist()
        rows = range(n)
        for i in range(start, z.size):
            zi, ui = zl[i], ul[i]
            x = [sum(a[r][c] * x[c] for c in rows) + g[r] * ui + k[r] * zi for r in rows]
            out[i] = x
        self.state = np.array(x)
        self._state_list = list(x)
        return out
