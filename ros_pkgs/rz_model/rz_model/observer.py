"""The normal-reaction observer: R_z from the suspension travel as it arrives (eqs 15, 19).

The default estimator, ``kalman``, is the inverse dynamics inside a Kalman
filter.  With F = R_z - R_z,s, eq 19 reads
``L'' = (F - (1 + m_u/m_s)(K_s L - F_sd)) / m_u`` (eq 15 with F_sd = -C_s L'
for the passive damper), which is a linear model of the travel driven by the
unknown tire force.  The filter's state is ``[L, L', F, F']`` with F'' white
noise; it measures L, takes the applied F_sd as a known input, and needs
neither the tire nor the ground stiffness.

The other estimators differentiate L (:mod:`rz_model.estimators`) and apply
eq 15 or eq 19 to the result: ``kalman_kinematic`` (white-jerk Kalman),
``super_twisting`` (Levant's sliding-mode differentiator) and
``finite_difference`` (the baseline).

Tuning of ``kalman`` comes from the noise model and the physics, not from a
benchmark: the measurement variance is sigma_L^2; the process noise of F'' is
of the order of ``(2 pi f)^4 sigma_F^2 / B`` for a dynamic load of standard
deviation sigma_F ~ 0.1 R_z,s concentrated around the wheel-hop and body
frequencies f ~ 1-2 Hz with a spread B ~ 5 Hz, which gives 1e10 N^2/s^3.  It
was checked on one training seed (class D, seed 0) and is evaluated elsewhere.

With ``fusion`` enabled (:mod:`rz_model.fusion`), an unsprung-mass accelerometer sample
passed with the travel gives the fused estimate instead; a sample without one (or while
the fused filter settles) gets the estimator's, which keeps running beside it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from rz_model.coupling import static_normal_reaction
from rz_model.errors import ParameterError
from rz_model.estimators import DIFFERENTIATORS, make_differentiator
from rz_model.fusion import FusedKalman, FusionParams
from rz_model.inverse import normal_reaction_active, normal_reaction_passive
from rz_model.kalman import SteadyStateKalman, discretise
from rz_model.params import CornerParams, SuspensionMode, ValidatedParams, ranged

__all__ = ["ESTIMATORS", "EstimatorParams", "NormalReactionObserver"]

ESTIMATORS = ("kalman", *DIFFERENTIATORS)


@dataclass(frozen=True)
class EstimatorParams(ValidatedParams):
    """Which estimator the observer uses, and its tuning."""

    PREFIX: ClassVar[str] = "estimator"

    name: str = "kalman"
    noise_std: float = ranged(5e-5, 1e-8, 0.01, unit="m", doc="sigma_L assumed for the travel sensor")
    force_process_noise: float = ranged(1e10, 1.0, 1e16, unit="N^2/s^3", doc="PSD of F'' in the kalman estimator")
    bandwidth_hz: float = ranged(30.0, 0.1, 1e4, unit="Hz", doc="pole radius of kalman_kinematic")
    jerk_bound: float = ranged(300.0, 1e-3, 1e9, unit="m/s^3", doc="|L'''| bound of super_twisting")

    def cross_check(self) -> None:
        if self.name not in ESTIMATORS:
            raise ParameterError("estimator.name", self.name, "one of " + ", ".join(ESTIMATORS))


class NormalReactionObserver:
    """Streaming R_z estimate for one corner.

    Args:
        corner: Masses and suspension stiffness and damping (no tire or ground values are used).
        mode: Suspension mode; passive uses eq 15 with the constant C_s, the
            others eq 19 with the applied force.
        estimator: Estimator choice and tuning.
        rate_hz: Sample rate of the travel [Hz].
        fusion: Accelerometer fusion; None or not enabled: the travel alone, exactly as without it.
    """

    def __init__(self, corner: CornerParams, mode: SuspensionMode, estimator: EstimatorParams,
                 rate_hz: float, fusion: FusionParams | None = None) -> None:
        self.corner = corner
        self.mode = SuspensionMode.parse(mode)
        self.estimator = estimator
        self.rate_hz = float(rate_hz)
        self.dt = 1.0 / self.rate_hz
        self.static_reaction = static_normal_reaction(corner)
        self._passive = self.mode is SuspensionMode.PASSIVE
        if estimator.name == "kalman":
            self._kalman: SteadyStateKalman | None = self._force_kalman()
            self._differentiator = None
            self.settle_samples = self._kalman.settle_samples
        else:
            self._kalman = None
            self._differentiator = make_differentiator(
                estimator.name, self.dt, noise_std=estimator.noise_std, bandwidth_hz=estimator.bandwidth_hz,
                jerk_bound=estimator.jerk_bound)
            self.settle_samples = self._differentiator.settle_samples
        self._count = 0
        self._fused = (FusedKalman(corner, self.mode, fusion, estimator.noise_std, self.rate_hz)
                       if fusion is not None and fusion.enabled else None)
        self.fused_samples = 0  # estimates given by the fused filter since construction
        self.last_fused = False  # whether the last estimate was the fused one

    @property
    def fused(self) -> FusedKalman | None:
        """The accelerometer-fused filter, if fusion is enabled."""
        return self._fused

    def _force_kalman(self) -> SteadyStateKalman:
        c = self.corner
        ratio = 1.0 + c.unsprung_mass / c.sprung_mass
        c_s = c.suspension_damping if self._passive else 0.0
        a = np.zeros((4, 4))
        a[0, 1] = 1.0
        a[1, 0] = -ratio * c.suspension_stiffness / c.unsprung_mass  # eq 19 solved for L''
        a[1, 1] = -ratio * c_s / c.unsprung_mass  # eq 15's C_s L' term, passive only
        a[1, 2] = 1.0 / c.unsprung_mass
        a[2, 3] = 1.0
        b = np.array([0.0, ratio / c.unsprung_mass, 0.0, 0.0])  # the applied F_sd
        g = np.array([0.0, 0.0, 0.0, 1.0])
        phi, gamma, qd = discretise(a, b, g, self.estimator.force_process_noise, self.dt)
        return SteadyStateKalman(phi, gamma, qd, self.estimator.noise_std**2)

    @property
    def force_sigma(self) -> float | None:
        """The kalman filter's steady-state 1-sigma of F = R_z - R_z,s [N]; None for the other estimators.

        This is what the model itself believes; the true error adds whatever the model leaves out.
        With fusion, and the last estimate a fused one, it is the fused filter's
        (:attr:`rz_model.fusion.FusedKalman.force_sigma`).
        """
        if self._fused is not None and self.last_fused:
            return self._fused.force_sigma
        if self._kalman is None:
            return None
        return float(np.sqrt(self._kalman.covariance[2, 2]))

    @property
    def samples_since_reset(self) -> int:
        """Samples taken since the last reset."""
        return self._count

    def reset(self) -> None:
        """Restart the estimate (after a gap or a rate change)."""
        if self._kalman is not None:
            self._kalman.reset()
        if self._differentiator is not None:
            self._differentiator.reset()
        if self._fused is not None:
            self._fused.reset()
        self._count = 0

    def step(self, travel: float, damper_force: float = 0.0, accel: float = math.nan) -> tuple[float, bool]:
        """One sample in plain floats, for a live node; equal to :meth:`update` up to rounding.

        ``accel`` is the accelerometer's f_z [m/s^2] of this sample (NaN: none), used only with fusion.

        Returns:
            (R_z [N], trusted).
        """
        if self._fused is not None:
            r_z, trusted = self._travel_step(travel, damper_force)
            fused = self._fused.step(travel, 0.0 if self._passive else damper_force, accel)
            self.last_fused = fused is not None
            if fused is None:
                return r_z, trusted
            self.fused_samples += 1
            return self.static_reaction + fused, True
        return self._travel_step(travel, damper_force)

    def _travel_step(self, travel: float, damper_force: float) -> tuple[float, bool]:
        if self._kalman is None:
            r_z, trusted = self._travel_update(np.array([travel]), np.array([0.0 if self._passive else damper_force]))
            return float(r_z[0]), bool(trusted[0])
        force = 0.0 if self._passive else damper_force
        state = self._kalman.step(travel, force)
        self._count += 1
        return self.static_reaction + state[2], self._count > self.settle_samples

    def update(self, travel: np.ndarray, damper_force: np.ndarray | None = None,
               accel: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Estimate R_z at each of a block of consecutive samples.

        Args:
            travel: L [m].
            damper_force: F_sd [N] applied from each sample on (ignored in passive mode).
            accel: The accelerometer's f_z [m/s^2] at each sample, NaN where there is none
                (used only with fusion; None: none at all).

        Returns:
            (R_z [N], trusted) where ``trusted`` is False while the estimator is
            still settling after a reset.
        """
        travel = np.asarray(travel, dtype=float)
        force = np.zeros_like(travel) if (damper_force is None or self._passive) else np.asarray(damper_force, float)
        if self._fused is not None:
            r_z, trusted = self._travel_update(travel, force)
            a = np.full(travel.size, math.nan) if accel is None else np.asarray(accel, dtype=float)
            fused, ok = self._fused.update(travel, force, a)
            if travel.size:
                self.last_fused = bool(ok[-1])
            self.fused_samples += int(ok.sum())
            return np.where(ok, self.static_reaction + fused, r_z), trusted | ok
        return self._travel_update(travel, force)

    def _travel_update(self, travel: np.ndarray, force: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        index = self._count + np.arange(travel.size)
        self._count += travel.size
        trusted = index >= self.settle_samples
        if self._kalman is not None:
            states = self._kalman.update(travel, force)
            return self.static_reaction + states[:, 2], trusted
        assert self._differentiator is not None
        d = self._differentiator.update(travel)
        if self._passive:
            return normal_reaction_passive(self.corner, d.value, d.rate, d.accel), trusted  # eq 15
        return normal_reaction_active(self.corner, d.value, d.accel, force), trusted  # eq 19
