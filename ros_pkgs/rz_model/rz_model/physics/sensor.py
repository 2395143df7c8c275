"""The suspension-travel sensor: the paper's "virtual sensor" made real.

A reading is the true travel plus, in this order: a constant zero error (``bias``), a slow
random-walk drift (``drift``, [m/sqrt(s)]: after t seconds its standard deviation is
``drift sqrt(t)``), seeded white noise (``noise_std``) and quantisation (``resolution``).
A sensor slower than the simulation (``rate_hz`` below the plant's rate) reads the travel at
every ``plant rate / rate_hz``-th plant sample, point-sampled (no anti-alias filter), and the
reading carries that sample's time.  Bias, drift and the sensor rate are plant imperfections
the observer does not know; the defaults (all 0) leave the sensor as it was: noise and
quantisation at every plant sample.

The drift's random walk is its own seeded stream (``seed`` + 1), so switching it on does not
change the white noise; both carry over from one call of :meth:`TravelSensor.measure` to the
next, so a sensor read block by block equals one read whole.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numpy as np

from rz_model.errors import ParameterError
from rz_model.parameters.params import ValidatedParams, ranged

__all__ = ["SensorParams", "SensorSamples", "TravelSensor"]


@dataclass(frozen=True)
class SensorParams(ValidatedParams):
    """Travel-sensor imperfections (an LVDT or linear potentiometer on the damper)."""

    PREFIX: ClassVar[str] = "sensor"

    noise_std: float = ranged(5e-5, 0.0, 0.01, unit="m", doc="white noise sigma_L")
    resolution: float = ranged(0.0, 0.0, 0.01, unit="m", doc="quantisation step, 0 = none (12 bit on 100 mm: 2.4e-5)")
    seed: int = 1
    bias: float = ranged(0.0, -0.1, 0.1, unit="m", doc="constant zero error added to L (compression positive)")
    drift: float = ranged(0.0, 0.0, 0.01, unit="m/sqrt(s)", doc="random-walk drift of the zero, 0 = none")
    rate_hz: float = ranged(0.0, 0.0, 1e5, unit="Hz",
                            doc="sensor sample rate, 0 = the plant's rate_hz; must divide rate_hz")

    def cross_check(self) -> None:
        """Refuse a negative or non-integer ``seed``."""
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError("sensor.seed", self.seed, "an integer >= 0")

    def decimation(self, plant_rate_hz: float) -> int:
        """Plant samples per sensor sample (1 when ``rate_hz`` is 0).

        Raises:
            ParameterError: ``rate_hz`` is above the plant's rate or does not divide it.
        """
        if self.rate_hz == 0.0:
            return 1
        ratio = plant_rate_hz / self.rate_hz
        step = round(ratio)
        if step < 1 or abs(ratio - step) > 1e-9 * ratio:
            raise ParameterError("sensor.rate_hz", self.rate_hz,
                                 f"0 or rate_hz / n for a whole n >= 1 (rate_hz = {plant_rate_hz:g})")
        return step


class SensorSamples(NamedTuple):
    """The sensor's own samples in a stretch of plant samples (:meth:`TravelSensor.run`): ``at``, the plant
    sample indices read (int, relative to the stretch's first sample), and ``reading``, the readings [m]
    there."""

    at: np.ndarray
    reading: np.ndarray


class TravelSensor:
    """The travel sensor of :class:`SensorParams` on a plant sampled at ``plant_rate_hz``.

    Args:
        params: The sensor's imperfections.
        plant_rate_hz: The rate of the travel it is given [Hz]: the drift's time step, and
            what ``params.rate_hz`` must divide.
        zero_offset: What it reads with the plant at rest [m]: the true plant's static deflection
            beyond the sensor's calibrated zero (:meth:`rz_model.physics.plant.PlantParams.travel_offset`).

    Raises:
        ParameterError: ``params.rate_hz`` does not divide ``plant_rate_hz``.
    """

    def __init__(self, params: SensorParams, plant_rate_hz: float = 1000.0, zero_offset: float = 0.0) -> None:
        self.params = params
        self.zero_offset = float(zero_offset)
        self.plant_rate_hz = float(plant_rate_hz)
        self.decimation = params.decimation(self.plant_rate_hz)  # plant samples per sensor sample
        self._rng = np.random.default_rng(params.seed)
        self._drift_rng = np.random.default_rng(params.seed + 1)
        self._drift: np.ndarray | float = 0.0  # the drift at the last plant sample seen (per leading index)

    def measure(self, travel: np.ndarray) -> np.ndarray:
        """The reading [m] at every plant sample of ``travel`` [m] (shape kept, last axis = time).

        Successive calls continue the drift, so they must keep the shape of the leading axes.

        At a slower sensor rate only every :attr:`decimation`-th entry is a real sample
        (:meth:`run` picks them); the others are what the sensor would have read then.
        """
        true = np.asarray(travel, dtype=float)
        zero = self.zero_offset + self.params.bias
        reading: np.ndarray = true + zero + self._rng.normal(0.0, self.params.noise_std, np.shape(true))
        if self.params.drift > 0.0 and true.size:
            steps = self._drift_rng.normal(0.0, self.params.drift / math.sqrt(self.plant_rate_hz), np.shape(true))
            walk = self._drift + np.cumsum(steps, axis=-1)
            self._drift = walk[..., -1]
            reading = reading + walk
        if self.params.resolution > 0.0:
            reading = np.round(reading / self.params.resolution) * self.params.resolution
        return reading

    def run(self, travel: np.ndarray, first_index: int = 0) -> SensorSamples:
        """The sensor's own samples in a stretch of plant samples.

        Args:
            travel: True travel [m] at plant samples ``first_index``, ``first_index + 1``, ... (1-D).
            first_index: Plant sample index of ``travel[0]`` since the start; the sensor
                samples at the plant indices that are multiples of :attr:`decimation`.

        Returns:
            The plant sample indices read, relative to ``travel[0]``, and the readings [m].
        """
        reading = self.measure(travel)
        keep = np.flatnonzero((first_index + np.arange(reading.shape[-1])) % self.decimation == 0)
        return SensorSamples(keep, reading[..., keep])
