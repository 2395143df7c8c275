"""The observer's estimator choice and tuning, ``estimator.*`` (one frozen dataclass, each field's range once).

:mod:`rz_model.estimation.observer` says what each estimator does with them; :mod:`rz_model.estimation.static_load`
reads the ``static_load_*`` and ``payload_sigma`` fields.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from rz_model.errors import ParameterError
from rz_model.estimation.estimators import DIFFERENTIATORS
from rz_model.parameters.params import ValidatedParams, ranged

__all__ = ["ESTIMATORS", "EstimatorParams"]

ESTIMATORS = ("adaptive", "kalman", *DIFFERENTIATORS)


@dataclass(frozen=True)
class EstimatorParams(ValidatedParams):
    """Which estimator the observer uses, and its tuning."""

    PREFIX: ClassVar[str] = "estimator"

    name: str = "adaptive"
    noise_std: float = ranged(5e-5, 1e-8, 0.01, unit="m", doc="sigma_L assumed for the travel sensor")
    force_process_noise: float = ranged(1e10, 1.0, 1e16, unit="N^2/s^3", doc="PSD of F'' in the kalman estimator")
    bank_min_noise: float = ranged(1e9, 1.0, 1e16, unit="N^2/s^3", doc="lowest PSD of F'' in the adaptive bank")
    bank_max_noise: float = ranged(1e12, 1.0, 1e16, unit="N^2/s^3", doc="highest PSD of F'' in the adaptive bank")
    bank_size: float = ranged(7, 1, 32, unit="1", doc="filters in the adaptive bank (a whole number), log-spaced "
                              "in PSD")
    bank_window: float = ranged(0.2, 1e-3, 60.0, unit="s", doc="forgetting time of the bank's innovation "
                                "likelihoods")
    flight_window: float = ranged(0.01, 0.0, 1.0, unit="s", doc="forgetting time of the lift-off test (the wheel "
                                  "in the air, R_z = 0, against the bank); 0 = no lift-off test")
    flight_noise: float = ranged(0.1, 1e-6, 1e6, unit="m^2/s^3", doc="PSD of the travel's unmodelled acceleration "
                                 "in the lift-off hypothesis's filter")
    model_error_floor: float = ranged(0.003, 0.0, 1.0, unit="1", doc="model-error allowance in the published sigma, "
                                      "x R_z,s (adaptive)")
    model_error_gain: float = ranged(0.04, 0.0, 10.0, unit="1", doc="model-error allowance in the published sigma, "
                                     "x the forgotten RMS of the dynamic load (adaptive)")
    model_error_window: float = ranged(1.0, 1e-3, 600.0, unit="s", doc="forgetting time of the dynamic load's RMS "
                                       "behind model_error_gain")
    static_load_window: float = ranged(10.0, 0.0, 3600.0, unit="s", doc="forgetting time of the static load found "
                                       "online from the travel (adaptive, kalman); 0 = the nominal R_z,s, no payload")
    static_load_settle: float = ranged(1.5, 1e-3, 60.0, low_open=True, unit="s", doc="travel before the static "
                                       "load's data count (before: its prior, the nominal load)")
    payload_sigma: float = ranged(0.15, 0.0, 10.0, unit="1", doc="prior 1-sigma of the payload, x the nominal "
                                  "sprung weight m_s g; 0 = the nominal static load, no payload")
    static_load_converged: float = ranged(0.01, 0.0, 1.0, low_open=True, unit="1", doc="the static load counts as "
                                          "converged once its 1-sigma is at most this x R_z,s")
    bandwidth_hz: float = ranged(30.0, 0.1, 1e4, unit="Hz", doc="pole radius of kalman_kinematic")
    jerk_bound: float = ranged(300.0, 1e-3, 1e9, unit="m/s^3", doc="|L'''| bound of super_twisting")

    def cross_check(self) -> None:
        """Refuse an unknown estimator, a fractional bank size and a noise band whose ends are reversed."""
        if self.name not in ESTIMATORS:
            raise ParameterError("estimator.name", self.name, "one of " + ", ".join(ESTIMATORS))
        if self.bank_size != int(self.bank_size):
            raise ParameterError("estimator.bank_size", self.bank_size, "a whole number in [1, 32]")
        if self.bank_max_noise < self.bank_min_noise:
            raise ParameterError("estimator.bank_max_noise", self.bank_max_noise,
                                 f">= estimator.bank_min_noise = {self.bank_min_noise:g}")
