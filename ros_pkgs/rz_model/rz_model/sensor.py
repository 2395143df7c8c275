"""The suspension-travel sensor: the paper's "virtual sensor" made real with noise and quantisation."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from rz_model.errors import ParameterError
from rz_model.params import ValidatedParams, ranged

__all__ = ["SensorParams", "TravelSensor"]


@dataclass(frozen=True)
class SensorParams(ValidatedParams):
    """Travel-sensor imperfections (an LVDT or linear potentiometer on the damper)."""

    PREFIX: ClassVar[str] = "sensor"

    noise_std: float = ranged(5e-5, 0.0, 0.01, unit="m", doc="white noise sigma_L")
    resolution: float = ranged(0.0, 0.0, 0.01, unit="m", doc="quantisation step, 0 = none (12 bit on 100 mm: 2.4e-5)")
    seed: int = 1

    def cross_check(self) -> None:
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError("sensor.seed", self.seed, "an integer >= 0")


class TravelSensor:
    """Adds seeded white noise to the true travel, then quantises it."""

    def __init__(self, params: SensorParams) -> None:
        self.params = params
        self._rng = np.random.default_rng(params.seed)

    def measure(self, travel: np.ndarray) -> np.ndarray:
        """The sensor reading [m] for true travel ``travel`` [m]."""
        reading = np.asarray(travel, dtype=float) + self._rng.normal(0.0, self.params.noise_std, np.shape(travel))
        if self.params.resolution > 0.0:
            reading = np.round(reading / self.params.resolution) * self.params.resolution
        return reading
