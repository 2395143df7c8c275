"""Causal estimators of the travel rate L' and acceleration L'' from noisy samples of L.

Plain finite differences are the baseline: at sigma_L = 0.05 mm and 1 kHz the
second difference alone carries sqrt(6) sigma_L / dt^2 = 122 m/s^2 of noise.
Two robust alternatives:

* :class:`KalmanDifferentiator`: a steady-state Kalman filter on
  the kinematic chain L''' = w (white jerk).  Its gain is fixed by the noise
  model (sigma_L) and one physical choice, the bandwidth: for a chain of three
  integrators the steady-state filter's poles sit on a Butterworth circle of
  radius ``(q / r)^(1/6)`` (r = sigma_L^2 dt the measurement noise density), so
  ``q = r (2 pi f_b)^6`` places it at ``f_b``.  Being linear and time-invariant,
  it runs sample by sample live and as a vectorised recurrence offline, with
  the same numbers up to rounding.  (The observer's default goes further and
  puts eq 15/19 inside the filter: :mod:`rz_model.estimation.observer`.)
* :class:`SuperTwistingDifferentiator`: Levant's second-order robust exact
  differentiator (A. Levant, Int. J. Control 76 (9/10), 2003), the
  sliding-mode family of the paper's ref [9], with gains 1.1, 1.5, 2 and the
  jerk bound as its one parameter.

All share :class:`Differentiator`: ``run`` takes a block of consecutive
samples and returns the filtered L, L' and L'' at each; ``reset`` restarts from
a sample, as after a gap in the input.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Protocol

import numpy as np

from rz_model.errors import ParameterError
from rz_model.estimation.kalman import SteadyStateKalman, discretise

__all__ = [
    "DIFFERENTIATORS",
    "Derivatives",
    "Differentiator",
    "FiniteDifference",
    "KalmanDifferentiator",
    "SuperTwistingDifferentiator",
    "make_differentiator",
]


class Derivatives(NamedTuple):
    """Estimates at each sample of a block: L [m], L' [m/s], L'' [m/s^2]."""

    value: np.ndarray
    rate: np.ndarray
    accel: np.ndarray


class Differentiator(Protocol):
    """A causal estimator of L, L' and L'' at a fixed sample interval."""

    dt: float
    settle_samples: int

    def reset(self) -> None:
        """Forget the past; the next sample starts a new estimate."""

    def run(self, samples: np.ndarray) -> Derivatives:
        """Feed consecutive samples; return the estimates at each."""

    @property
    def samples_since_reset(self) -> int:
        """Samples fed since the last reset (the estimate is trusted after ``settle_samples``)."""


class FiniteDifference:
    """Backward differences: the baseline, settled after three samples."""

    def __init__(self, dt: float) -> None:
        self.dt = dt
        self.settle_samples = 3
        self.reset()

    def reset(self) -> None:
        """Forget the history; the next sample starts a new estimate."""
        self._history: list[float] = []
        self._count = 0

    @property
    def samples_since_reset(self) -> int:
        """Samples fed since the last reset."""
        return self._count

    def run(self, samples: np.ndarray) -> Derivatives:
        """Backward differences of consecutive samples, continuing from the last call's last two samples."""
        x = np.asarray(samples, dtype=float)
        padded = np.concatenate([self._history, x])
        k = len(self._history)
        first = np.zeros_like(padded)
        first[1:] = np.diff(padded) / self.dt
        second = np.zeros_like(padded)
        second[2:] = np.diff(padded, 2) / self.dt**2
        self._history = padded[-2:].tolist()
        self._count += x.size
        return Derivatives(x.copy(), first[k:], second[k:])


class KalmanDifferentiator:
    """Steady-state Kalman filter on a white-jerk kinematic model of L.

    Args:
        dt: Sample interval [s].
        noise_std: sigma_L of the travel sensor [m].
        bandwidth_hz: Butterworth radius of the filter's poles [Hz].
    """

    def __init__(self, dt: float, noise_std: float = 5e-5, bandwidth_hz: float = 30.0) -> None:
        if not noise_std > 0.0:
            raise ParameterError("estimator.noise_std", noise_std, "> 0 m")
        if not 0.0 < bandwidth_hz < 0.25 / dt:
            raise ParameterError("estimator.bandwidth_hz", bandwidth_hz,
                                 f"in (0, {0.25 / dt:g}) Hz (a quarter of the rate)")
        self.dt = dt
        r = noise_std**2
        q = r * dt * (2.0 * math.pi * bandwidth_hz) ** 6  # Butterworth placement, see module docstring
        chain = np.diag([1.0, 1.0], k=1)
        phi, gamma, qd = discretise(chain, np.zeros(3), np.array([0.0, 0.0, 1.0]), q, dt)
        self._filter = SteadyStateKalman(phi, gamma, qd, r)
        self.settle_samples = self._filter.settle_samples

    def reset(self) -> None:
        """Forget the filter's state; the next sample starts a new estimate."""
        self._filter.reset()

    @property
    def samples_since_reset(self) -> int:
        """Samples fed since the last reset."""
        return self._filter.count

    def run(self, samples: np.ndarray) -> Derivatives:
        """The Kalman filter's position, rate and acceleration at each sample."""
        out = self._filter.run(samples)
        return Derivatives(out[:, 0], out[:, 1], out[:, 2])

    def step(self, sample: float) -> float:
        """One sample in plain floats (as :meth:`run` gives it, to rounding): the rate after it."""
        return self._filter.step(sample)[1]

    def predict(self, steps: int) -> None:
        """Carry the state over ``steps`` samples that never came."""
        self._filter.predict(steps)


class SuperTwistingDifferentiator:
    """Levant's second-order robust exact differentiator, explicit Euler at ``dt``.

    Args:
        dt: Sample interval [s].
        jerk_bound: Lipschitz constant of L'' (a bound on |L'''|) [m/s^3].
    """

    LAMBDAS = (1.1, 1.5, 2.0)  # Levant (2003), recommended for the second-order differentiator

    def __init__(self, dt: float, jerk_bound: float = 300.0) -> None:
        if not jerk_bound > 0.0:
            raise ParameterError("estimator.jerk_bound", jerk_bound, "> 0 m/s^3")
        self.dt = dt
        self.jerk_bound = jerk_bound
        self.settle_samples = round(0.2 / dt)
        self.reset()

    def reset(self) -> None:
        """Forget the differentiator's state; the next sample starts a new estimate."""
        self._state: tuple[float, float, float] | None = None
        self._count = 0

    @property
    def samples_since_reset(self) -> int:
        """Samples fed since the last reset."""
        return self._count

    def run(self, samples: np.ndarray) -> Derivatives:
        """The super-twisting differentiator's estimates at each sample."""
        z = np.asarray(samples, dtype=float)
        out = np.empty((z.size, 3))
        if z.size == 0:
            return Derivatives(out[:, 0], out[:, 1], out[:, 2])
        if self._state is None:
            self._state = (float(z[0]), 0.0, 0.0)
        l0, l1, l2 = self.LAMBDAS
        big_l, dt = self.jerk_bound, self.dt
        c2, c1, c0 = l2 * big_l ** (1.0 / 3.0), l1 * big_l**0.5, l0 * big_l
        z0, z1, z2 = self._state
        for i, f in enumerate(z.tolist()):
            e0 = z0 - f
            v0 = -c2 * abs(e0) ** (2.0 / 3.0) * math.copysign(1.0, e0) + z1
            e1 = z1 - v0
            v1 = -c1 * abs(e1) ** 0.5 * math.copysign(1.0, e1) + z2
            z2 = z2 - dt * c0 * math.copysign(1.0, z2 - v1)
            z1 = z1 + dt * v1
            z0 = z0 + dt * v0
            out[i] = (z0, z1, z2)  # z1 -> L', z2 -> L'' (Levant's estimates, not the injection terms)
        self._state = (z0, z1, z2)
        self._count += z.size
        return Derivatives(out[:, 0], out[:, 1], out[:, 2])


DIFFERENTIATORS = ("kalman_kinematic", "super_twisting", "finite_difference")


def make_differentiator(name: str, dt: float, noise_std: float = 5e-5, bandwidth_hz: float = 30.0,
                        jerk_bound: float = 300.0) -> Differentiator:
    """Build the differentiator called ``name`` (one of :data:`DIFFERENTIATORS`)."""
    if name == "kalman_kinematic":
        return KalmanDifferentiator(dt, noise_std=noise_std, bandwidth_hz=bandwidth_hz)
    if name == "super_twisting":
        return SuperTwistingDifferentiator(dt, jerk_bound=jerk_bound)
    if name == "finite_difference":
        return FiniteDifference(dt)
    raise ParameterError("estimator.name", name, "one of " + ", ".join(DIFFERENTIATORS))
