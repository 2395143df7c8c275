"""The unsprung-mass accelerometer: a MEMS sensor on the wheel carrier, read along REP 103 z (up).

An accelerometer measures *specific force*, the acceleration minus gravity: with z up and
gravity ``-g`` along z, ``f_z = a_z,up + g``.  In paper coordinates (z down, see
:mod:`rz_model.parameters.conventions`) the unsprung mass' acceleration is ``z_u''``, so
``a_z,up = -z_u''`` and

    f_z = g - z_u'' + bias + noise,

which reads **+g at rest** (the sensor holds the wheel carrier up against gravity) and
less than g while the wheel drops away (``z_u'' > 0``, down); in free fall it reads 0.

Noise: white, of one-sided density ``noise_density`` [m/s^2/sqrt(Hz)] over the band up
to the Nyquist frequency of the output rate (the sensor's anti-alias filter set to half
the output data rate), so the per-sample standard deviation is
``noise_density * sqrt(rate_hz / 2)`` (:func:`sample_sigma`).  100 ug/sqrt(Hz)
(9.80665e-4 m/s^2/sqrt(Hz)), typical of a MEMS accelerometer in the +-8 g range, gives
0.0219 m/s^2 at 1 kHz.  The bias is a constant offset (a MEMS zero-g offset is tens of mg
before calibration, a few mg after).

The same :class:`Accelerometer` serves the simulator node and the offline benchmarks, so
both produce the same samples for the same seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from rz_model.errors import ParameterError
from rz_model.parameters.params import ValidatedParams, ranged

__all__ = ["STANDARD_GRAVITY", "Accelerometer", "AccelerometerParams", "BodyAccelerometerParams", "sample_sigma"]

STANDARD_GRAVITY = 9.80665
"""g_n [m/s^2]: what the unit "g" (and ug) of a data sheet means."""


def sample_sigma(noise_density: float, rate_hz: float) -> float:
    """Per-sample 1-sigma [m/s^2] of white noise of one-sided density ``noise_density`` sampled at ``rate_hz``.

    The band is the Nyquist band, ``rate_hz / 2``: sigma = density * sqrt(rate_hz / 2).
    """
    return float(noise_density) * math.sqrt(0.5 * float(rate_hz))


@dataclass(frozen=True)
class AccelerometerParams(ValidatedParams):
    """The simulated unsprung-mass accelerometer (off by default)."""

    PREFIX: ClassVar[str] = "accelerometer"

    enabled: bool = False
    noise_density: float = ranged(100e-6 * STANDARD_GRAVITY, 0.0, 0.1, unit="m/s^2/sqrt(Hz)",
                                  doc="white-noise density (100 ug/sqrt(Hz) = 9.80665e-4)")
    bias: float = ranged(0.0, -20.0, 20.0, unit="m/s^2", doc="constant offset added to linear_acceleration.z")
    seed: int = 2

    def cross_check(self) -> None:
        """Refuse an ``enabled`` that is not a boolean and a negative or non-integer ``seed``."""
        if not isinstance(self.enabled, bool):
            raise ParameterError(self._qualified("enabled"), self.enabled, "true or false")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError(self._qualified("seed"), self.seed, "an integer >= 0")


@dataclass(frozen=True)
class BodyAccelerometerParams(AccelerometerParams):
    """The simulated body accelerometer (off by default): the same sensor on the sprung side, above the corner,
    reading ``g - z_s''``; its own noise seed."""

    PREFIX: ClassVar[str] = "body_accelerometer"

    seed: int = 3


class Accelerometer:
    """Specific force along REP 103 z of a mass (the unsprung, or the sprung above the corner), with seeded
    white noise and a constant bias.

    Args:
        params: Noise density, bias and seed.
        rate_hz: Output rate [Hz]; sets the per-sample noise.
        gravity: g [m/s^2] of the simulated world (the corner's).
    """

    def __init__(self, params: AccelerometerParams, rate_hz: float, gravity: float) -> None:
        self.params = params
        self.rate_hz = float(rate_hz)
        self.gravity = float(gravity)
        self.sigma = sample_sigma(params.noise_density, rate_hz)
        self._rng = np.random.default_rng(params.seed)

    @property
    def variance(self) -> float:
        """Per-sample noise variance [(m/s^2)^2]: the diagonal of ``linear_acceleration_covariance``."""
        return self.sigma**2

    def measure(self, unsprung_acceleration: np.ndarray) -> np.ndarray:
        """``f_z`` [m/s^2] for the true ``z_u''`` (or ``z_s''``) [m/s^2] (paper coordinates, down positive)."""
        a = np.asarray(unsprung_acceleration, dtype=float)
        noise = self._rng.normal(0.0, self.sigma, np.shape(a)) if self.sigma > 0.0 else np.zeros(np.shape(a))
        reading: np.ndarray = self.gravity - a + self.params.bias + noise
        return reading
