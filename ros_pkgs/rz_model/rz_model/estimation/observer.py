"""The normal-reaction observer: R_z from the suspension travel as it arrives (eqs 15, 19), with its 1-sigma.

Both Kalman estimators put the inverse dynamics inside a Kalman filter.  With
F = R_z - R_z,s, eq 19 reads ``L'' = (F - (1 + m_u/m_s)(K_s L - F_sd)) / m_u`` (eq 15 with
F_sd = -C_s L' for the passive damper), which is a linear model of the travel driven by the
unknown tire force.  A filter's state is ``[L, L', F, F']`` with F'' white noise; it
measures L, takes the applied F_sd as a known input, and needs neither the tire nor the
ground stiffness.

``adaptive`` (the default) serves every road class without tuning.  The one tuning knob of
that filter, the PSD q of F'', wants ~1e9 on class C and ~3e11 on class G (the per-class best
on training seeds 11 and 12; q follows the road's force spectrum, which grows ~3x per class).
So ``bank_size`` (7) steady-state filters run side by side, q log-spaced from
``bank_min_noise`` (1e9) to ``bank_max_noise`` (1e12), and are weighted by their innovation
likelihoods over an exponentially forgotten window of ``bank_window`` (0.2 s)
(multiple-model adaptive estimation, :mod:`rz_model.estimation.kalman_bank`).  Why a bank rather than
one filter whose q adapts from its innovations (a covariance-matching or Sage-Husa filter):
each member stays a fixed-gain linear recurrence, so a bag still runs vectorised and equals
the live per-sample path to rounding; the weights are recomputed from a forgotten window
each sample, so no member is locked out, and the mixture's variance is the sigma the filter
knows, including the members' disagreement.  Its cost is ~7x the single filter per sample.

A wheel in the air has R_z = 0, so F = -R_z,s and eq 19 then drives the travel with no
unknown force at all: that hypothesis (:class:`~rz_model.estimation.kalman_bank.FlightModel`, a
2-state filter with its own small acceleration noise ``flight_noise``) is weighed against the
bank over a short window ``flight_window`` (10 ms), and the estimate moves to 0 N as soon as
the travel shows it (about 3-5 ms after lift-off: the travel's departure, R_z,s / m_u x t^2 /
2, needs that long to exceed sigma_L).  **The adaptive estimator never publishes R_z < 0**:
a tire cannot pull, so the mean is clamped at 0 N, which can only shrink the error against a
physical (unilateral) truth; the sigma is the unclamped mixture's, and the observer pipeline's
plausibility check judges the unclamped mean (an absurd -1e9 N is refused, not published as
0 N).  ``kalman``, the single
filter at ``force_process_noise``, is kept as it was (no clamp), for comparison and for the
paper's linear-plant identities.

The published 1-sigma is ``sqrt(mixture variance + (model_error_floor R_z,s)^2 +
model_error_gain^2 <F^2>)`` with <F^2> the dynamic load's mean square forgotten over
``model_error_window`` (1 s): model error (masses, stiffness, damping, sensor rate) grows
with the load the corner carries, so the allowance scales with it.  Floor 0.003 and gain
0.04 were fitted on training seeds 11 and 12 only (classes C-F, both modes, nominal plant,
sensor bias, drift, 500 and 200 Hz), as the values that put the most cases inside 93-97 %
coverage of +-2 sigma; ``bench/bench_rough.py`` measures the coverage on evaluation seeds.

**A payload the observer was not told about.** With the travel measured from the nominal-load
ride height (as vehicles calibrate it), a payload shows as static deflection, and the Kalman
estimators find the static load online (:mod:`rz_model.estimation.static_load`, ``static_load_window``
10 s): its excess over the nominal, Delta R, enters eq 19 as a known input on top of F_sd, what the
body's extra mass changes in the wheel's acceleration: at rest ``(m_u / (m_s + m_u)) Delta R``, and
while the suspension force S = K_s L - F_sd swings (passive: K_s L + C_s L', L' from a kinematic
filter of the travel), that times ``(S + m_s g) / (m_s g + Delta R)``, since the heavier body moves
less under S (``_payload_force``; class E, seed 101, the at-rest form alone cost 1.31x the nominal RMS
at -20 % under a saturating 10 kN actuator, and 1.07x passive at +30 %; now 1.01x and 0.99x).  Its
1-sigma adds ``(m_u / m_s) sigma(Delta R)`` in quadrature (what an error in Delta R moves R_z
by), and the model-error allowance scales with the dynamic load F - Delta R.  The
differentiator estimators do not use it.

**An asymmetric passive damper** (``corner.damping_rebound_ratio`` r = C_r / C_c, mean C_s): its
force is ``-C_s L' - C_d |L'|`` with ``C_d = (C_c - C_r) / 2``; the model keeps C_s, and the Kalman
estimators apply the remainder ``-C_d |L'|`` as a known F_sd, with L' from one more filter of the
symmetric model (at ``force_process_noise``) that is driven by its own last such force.  That is a
nonlinear recurrence, so a block then steps it sample by sample (~2 us a sample more).  The same
filter applies the suspension identified from a body accelerometer
(:mod:`rz_model.estimation.identification`) and gives the declared tolerances' share of the sigma
(:mod:`rz_model.estimation.tolerance`).

The other estimators differentiate L (:mod:`rz_model.estimation.estimators`), apply eq 15 or 19 and give
no sigma: ``kalman_kinematic``, ``super_twisting`` (Levant's) and ``finite_difference`` (the baseline).

With ``fusion`` enabled (:mod:`rz_model.estimation.fusion`), an unsprung-mass accelerometer sample
passed with the travel gives the fused estimate instead; a sample without one (or while
the fused filter settles) gets the estimator's, which keeps running beside it.  The fused
estimate is clamped at 0 N as the adaptive one is.  Its 1-sigma is the fused filter's plus
``fusion.model_error_gain`` x the forgotten RMS of the fused dynamic load (0.009 with the passive
damper, whose C_s L' the readout carries; 0.0015 with an applied F_sd), fitted on training seeds
11 and 12 (classes C-F, 20 s) to 94-97 % coverage of +-2 sigma; ``bench/bench_fusion.py``
measures it on the evaluation seeds.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from rz_model.estimation.estimator_params import ESTIMATORS, EstimatorParams
from rz_model.estimation.estimators import KalmanDifferentiator, make_differentiator
from rz_model.estimation.fusion import FusedKalman, FusionParams
from rz_model.estimation.identification import IdentificationParams, Identified, SuspensionIdentifier, SuspensionInput
from rz_model.estimation.kalman import SteadyStateKalman, discretise
from rz_model.estimation.kalman_bank import FlightModel, KalmanBank
from rz_model.estimation.static_load import StaticLoadEstimator
from rz_model.estimation.tolerance import Tolerances, ToleranceVariance
from rz_model.parameters.params import CornerParams, SuspensionMode
from rz_model.physics.coupling import static_normal_reaction
from rz_model.physics.inverse import normal_reaction_active, normal_reaction_passive
from rz_model.physics.recurrence import first_order

__all__ = ["ESTIMATORS", "BlockEstimate", "EstimatorParams", "NormalReactionObserver", "StepEstimate"]



def _unilateral(r_z: float) -> float:
    """A unilateral contact's R_z: never below 0 N, and a NaN stays NaN (``max(0.0, nan)`` is 0.0);
    ``np.maximum`` alike."""
    return 0.0 if r_z < 0.0 else r_z


class StepEstimate(NamedTuple):
    """One sample's estimate: ``value`` [N] is what is published (clamped at 0 N by the estimators
    that clamp), ``unclipped`` [N] the estimator's own number, which a plausibility check must judge
    (an absurd negative estimate clamps to a believable 0 N); ``sigma`` [N] its 1-sigma (NaN: none);
    ``trusted`` False while the estimator settles after a reset."""

    value: float
    unclipped: float
    sigma: float
    trusted: bool


class BlockEstimate(NamedTuple):
    """:class:`StepEstimate` for a block of consecutive samples, each field an array of shape ``(N,)``,
    and ``fused``: whether each is the fused estimate (the pipeline uncounts those it estimates again)."""

    value: np.ndarray
    unclipped: np.ndarray
    sigma: np.ndarray
    trusted: np.ndarray
    fused: np.ndarray  # bool


class NormalReactionObserver:
    """Streaming R_z estimate for one corner.

    Args:
        corner: Masses and suspension stiffness and damping (no tire or ground values are used).
        mode: Suspension mode; passive uses eq 15 with the constant C_s, the
            others eq 19 with the applied force.
        estimator: Estimator choice and tuning.
        rate_hz: Sample rate of the travel [Hz].
        fusion: Accelerometer fusion; None or not enabled: the travel alone, exactly as without it.
        identification: Online identification from a body accelerometer
            (:mod:`rz_model.estimation.identification`); None or not enabled: the nominal suspension.
    """

    def __init__(self, corner: CornerParams, mode: SuspensionMode, estimator: EstimatorParams,
                 rate_hz: float, fusion: FusionParams | None = None,
                 identification: IdentificationParams | None = None) -> None:
        self.corner = corner
        self.mode = SuspensionMode.parse(mode)
        self.estimator = estimator
        self.rate_hz = float(rate_hz)
        self.dt = 1.0 / self.rate_hz
        self.static_reaction = static_normal_reaction(corner)
        self._passive = self.mode is SuspensionMode.PASSIVE
        self._kalman: SteadyStateKalman | None = None
        self._bank: KalmanBank | None = None
        self._differentiator = None
        if estimator.name == "kalman":
            self._kalman = self._force_kalman(estimator.force_process_noise)
            self.settle_samples = self._kalman.settle_samples
        elif estimator.name == "adaptive":
            noises = np.geomspace(estimator.bank_min_noise, estimator.bank_max_noise, int(estimator.bank_size))
            self._bank = KalmanBank([self._force_kalman(float(q)) for q in noises], estimator.noise_std**2,
                                    math.exp(-self.dt / estimator.bank_window), component=2,
                                    flight=self._flight_model() if estimator.flight_window > 0.0 else None)
            self.settle_samples = self._bank.settle_samples
        else:
            self._differentiator = make_differentiator(
                estimator.name, self.dt, noise_std=estimator.noise_std, bandwidth_hz=estimator.bandwidth_hz,
                jerk_bound=estimator.jerk_bound)
            self.settle_samples = self._differentiator.settle_samples
        #: The static load found online (the Kalman estimators, ``static_load_window`` > 0), else None.
        self.static_load = (StaticLoadEstimator.from_estimator(corner, self.rate_hz, estimator)
                            if estimator.static_load_window > 0.0 and self.has_sigma else None)
        c_compression, c_rebound = corner.damper_coefficients()
        # An asymmetric passive damper's known remainder, -C_d |L'| with C_d = (C_c - C_r) / 2, and the identified
        # suspension's departure from the nominal are an applied input; None: neither (F_sd as it comes).
        asymmetry = 0.5 * (c_compression - c_rebound) if self._passive else 0.0
        identifier = (SuspensionIdentifier(corner, self.mode, identification, self.rate_hz)
                      if identification is not None and identification.enabled and self.has_sigma else None)
        tolerance = (ToleranceVariance(corner, self._passive, estimator.static_load_window > 0.0)
                     if Tolerances.of(corner).any else None)  # the declared tolerances, in the sigma
        self._input = (SuspensionInput(self._force_kalman(estimator.force_process_noise), self._passive, asymmetry,
                                       identifier, tolerance)
                       if (asymmetry != 0.0 or identifier is not None or tolerance is not None) and self.has_sigma
                       else None)
        # The passive damper's C_s L' in the payload's input (_payload_force): L' from a kinematic filter of L, at
        # estimator.bandwidth_hz or a fifth of the rate if that is lower (a slow sensor is not refused for it).
        self._travel_rate = (KalmanDifferentiator(self.dt, estimator.noise_std,
                                                  min(estimator.bandwidth_hz, 0.2 * self.rate_hz))
                             if self._passive and self.static_load is not None else None)
        total = corner.sprung_mass + corner.unsprung_mass
        self._payload_input = corner.unsprung_mass / total  # eq 19's applied input per N of Delta R, at rest
        self._sprung_weight = corner.sprung_mass * corner.gravity
        # d R_z / d Delta R at rest; while S swings it varies by (S + m_s g) / (m_s g + Delta R) about this, which
        # the sigma does not follow (the static load's share of it is small)
        self._payload_gain = corner.unsprung_mass / corner.sprung_mass
        self._load_forget = math.exp(-self.dt / estimator.model_error_window)
        self._floor_var = (estimator.model_error_floor * self.static_reaction) ** 2
        self._gain_sq = estimator.model_error_gain**2
        self._load_ms = 0.0  # forgotten mean square of the dynamic load F, behind model_error_gain
        self._count = 0
        self._fused = (FusedKalman(corner, self.mode, fusion, estimator.noise_std, self.rate_hz)
                       if fusion is not None and fusion.enabled else None)
        self.fused_samples = 0  # estimates given by the fused filter since construction
        gain = (fusion.model_error_gain if self._passive else fusion.model_error_gain_applied) if fusion else 0.0
        self._fused_gain_sq = gain**2
        self._fused_load_ms = 0.0  # forgotten mean square of the fused F, behind the fused allowance
        self.last_fused = False  # whether the last estimate was the fused one

    @property
    def identified(self) -> Identified | None:
        """The suspension identified online so far, or None without identification."""
        return None if self.identifier is None else self.identifier.result

    @property
    def identifier(self) -> SuspensionIdentifier | None:
        """The online identification, if enabled (and the estimator a Kalman one, which can apply it)."""
        return None if self._input is None else self._input.identifier

    @property
    def bank(self) -> KalmanBank | None:
        """The adaptive estimator's bank of filters, or None (another estimator)."""
        return self._bank

    @property
    def fused(self) -> FusedKalman | None:
        """The accelerometer-fused filter, if fusion is enabled."""
        return self._fused

    def _force_kalman(self, process_noise: float) -> SteadyStateKalman:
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
        phi, gamma, qd = discretise(a, b, g, process_noise, self.dt)
        return SteadyStateKalman(phi, gamma, qd, self.estimator.noise_std**2)

    def _flight_model(self) -> FlightModel:
        """The wheel in the air: R_z = 0, so F = -R_z,s and eq 19 drives the travel with no unknown force."""
        c = self.corner
        ratio = 1.0 + c.unsprung_mass / c.sprung_mass
        c_s = c.suspension_damping if self._passive else 0.0
        a = np.array([[0.0, 1.0], [-ratio * c.suspension_stiffness / c.unsprung_mass,  # eq 19 with R_z = 0
                                   -ratio * c_s / c.unsprung_mass]])
        b = np.array([0.0, ratio / c.unsprung_mass])
        phi, gamma, qd = discretise(a, b, np.array([0.0, 1.0]), self.estimator.flight_noise, self.dt)
        return FlightModel(SteadyStateKalman(phi, gamma, qd, self.estimator.noise_std**2),
                           -self.static_reaction / ratio, -self.static_reaction,
                           math.exp(-self.dt / self.estimator.flight_window))

    @property
    def force_sigma(self) -> float | None:
        """The steady-state 1-sigma of F = R_z - R_z,s [N] of a kalman filter at ``force_process_noise``: that
        filter's for ``kalman``, for ``adaptive`` the fixed value the alarms fall back on without a per-sample
        sigma, None for the differentiators; the fused filter's after a fused estimate.  What the model believes.
        """
        if self._fused is not None and self.last_fused:
            return self._fused.force_sigma
        if self._kalman is None and self._bank is None:
            return None
        kalman = self._kalman or self._force_kalman(self.estimator.force_process_noise)
        return float(np.sqrt(kalman.covariance[2, 2]))

    @property
    def has_sigma(self) -> bool:
        """Whether this estimator gives a per-sample 1-sigma (``adaptive`` and ``kalman``)."""
        return self._kalman is not None or self._bank is not None

    @property
    def samples_since_reset(self) -> int:
        """Samples taken since the last reset."""
        return self._count

    def bridge(self, steps: int) -> bool:
        """Predict through ``steps`` samples that never came (a short dropout), instead of restarting.

        Returns:
            Whether the estimator can: the Kalman estimators can; the differentiators and the fused
            filter cannot, and the caller restarts instead.
        """
        if self._fused is not None or (self._bank is None and self._kalman is None):
            return False
        if self._bank is not None:
            self._bank.predict(steps)
        if self._kalman is not None:
            self._kalman.predict(steps)
        if self._input is not None:
            self._input.predict(steps)
        if self._travel_rate is not None:
            self._travel_rate.predict(steps)
        return True

    def reset(self, keep_bias: bool = True) -> None:
        """Restart the estimate (after a gap or a rate change).

        ``keep_bias`` False forgets the fused filter's accelerometer bias, the static load and the identified
        suspension too, for a
        restart after an implausible estimate: either may be what went wrong (an absurd sample learnt
        into it), and a kept one would spoil every restart after it.  Otherwise the static load is
        kept: a dropout does not change the payload.
        """
        if self._kalman is not None:
            self._kalman.reset()
        if self._bank is not None:
            self._bank.reset()
        if self._differentiator is not None:
            self._differentiator.reset()
        if self._travel_rate is not None:
            self._travel_rate.reset()
        if self._input is not None:
            self._input.reset(forget=not keep_bias)
        if self._fused is not None:
            if keep_bias:
                self._fused.reset()
            else:
                self._fused.forget_bias()
        if self.static_load is not None and not keep_bias:
            self.static_load.reset()
        self._load_ms = 0.0
        self._fused_load_ms = 0.0
        self._count = 0

    def step(self, travel: float, damper_force: float = 0.0, accel: float = math.nan,
             body_accel: float = math.nan) -> StepEstimate:
        """One sample in plain floats, for a live node; equal to :meth:`run` up to rounding.

        Args:
            travel: L [m].
            damper_force: F_sd [N] applied from this sample on (ignored in passive mode).
            accel: The accelerometer's f_z [m/s^2] of this sample (NaN: none), used only with fusion.
            body_accel: The body accelerometer's f_z [m/s^2] (NaN: none), used only with identification.

        Returns:
            The published R_z [N], the unclamped one, its 1-sigma [N] (NaN for the differentiators)
            and whether it is trusted (False while the estimator settles after a reset).
        """
        r_z, sigma, trusted = self._travel_step(travel, damper_force, body_accel)
        if self._fused is not None:
            fused = self._fused.step(travel, 0.0 if self._passive else damper_force, accel)
            self.last_fused = fused is not None
            if fused is not None:
                self.fused_samples += 1
                lam = self._load_forget
                self._fused_load_ms = lam * self._fused_load_ms + (1.0 - lam) * fused * fused
                sigma = math.sqrt(self._fused_variance(self._fused_load_ms))
                raw = self.static_reaction + fused
                return StepEstimate(_unilateral(raw), raw, sigma, True)
        return StepEstimate(_unilateral(r_z) if self._bank is not None else r_z, r_z, sigma, trusted)

    def _travel_step(self, travel: float, damper_force: float, body_accel: float) -> tuple[float, float, bool]:
        """The travel estimator's unclamped estimate."""
        force = 0.0 if self._passive else damper_force
        if self._input is not None:  # the asymmetric damper's remainder and the identified departure, known
            force = self._input.step(travel, damper_force, body_accel)
        excess, static_var = 0.0, 0.0 if self._input is None else self._input.variance
        rate = 0.0
        if self.static_load is not None:
            excess = self.static_load.step(travel, force)
            static_var += (self._payload_gain * self.static_load.sigma) ** 2
            if self._travel_rate is not None:
                rate = self._travel_rate.step(travel)
        if self._bank is not None:
            mean, variance = self._bank.step(travel, force + self._payload_force(excess, travel, force, rate))
            self._count += 1
            lam = self._load_forget
            load = mean - excess  # the dynamic load
            self._load_ms = lam * self._load_ms + (1.0 - lam) * load * load
            sigma = math.sqrt(self._variance(variance, self._load_ms, static_var))
            return self.static_reaction + mean, sigma, self._count > self.settle_samples
        if self._kalman is None:
            r_z, sigmas, trusted = self._travel_run(np.array([travel]), np.array([force]), None)
            return float(r_z[0]), float(sigmas[0]), bool(trusted[0])
        state = self._kalman.step(travel, force + self._payload_force(excess, travel, force, rate))
        self._count += 1
        sigma = math.sqrt(self._variance(self._kalman.covariance[2, 2], 0.0, static_var))
        return self.static_reaction + state[2], sigma, self._count > self.settle_samples

    def _payload_force(self, excess: Any, travel: Any, force: Any, rate: Any = 0.0) -> Any:
        """Eq 19's known input for a payload Delta R = ``excess`` (float for a sample, else arrays).

        With the sprung mass m_s' = m_s + Delta m the wheel's equation reads ``m_u L'' = F - (1 + m_u/m_s') S +
        (m_u/m_s') Delta m g`` (S = K_s L - F_sd, F = R_z less the nominal R_z,s), which is the model's
        ``(1 + m_u/m_s)`` form plus ``(m_u/m_s')(Delta m/m_s)(S + m_s g)``: as the model's input, whose gain is
        ``(1 + m_u/m_s) / m_u``, that is ``(m_u/(m_s+m_u)) Delta R (S + m_s g) / (m_s g + Delta R)``.  At rest
        S = Delta R (the travel shows the payload's deflection) and it is the static share
        ``(m_u/(m_s+m_u)) Delta R``; while a saturated actuator leaves S large, its dynamic share matters.  The
        passive damper's force C_s L', which the model carries inside (not as an input), is part of S too:
        ``rate`` is L' from a kinematic filter of the travel (passive only).  The body's weight is taken as at
        least a tenth of the nominal (no estimate comes near that).
        """
        weight = self._sprung_weight
        suspension = self.corner.suspension_stiffness * travel - force
        if self._passive:
            suspension = suspension + self.corner.suspension_damping * rate
        if isinstance(excess, np.ndarray):
            return self._payload_input * excess * (suspension + weight) / np.maximum(weight + excess, 0.1 * weight)
        return self._payload_input * excess * (suspension + weight) / max(weight + excess, 0.1 * weight)

    def _variance(self, estimate: float | np.ndarray, load_ms: float | np.ndarray,
                  static_var: float | np.ndarray) -> Any:
        """The published variance: the estimator's, the model-error allowance (floor, and the gain on the dynamic
        load's forgotten mean square; no gain for the plain Kalman filter, which passes 0) and the static load's."""
        return estimate + self._floor_var + self._gain_sq * load_ms + static_var  # float for a sample, else an array

    def _fused_variance(self, load_ms: float | np.ndarray) -> Any:
        """The fused estimate's variance: its filter's and its own allowance on the fused dynamic load."""
        assert self._fused is not None
        return self._fused.force_sigma**2 + self._fused_gain_sq * load_ms

    def run(self, travel: np.ndarray, damper_force: np.ndarray | None = None,
            accel: np.ndarray | None = None, body_accel: np.ndarray | None = None) -> BlockEstimate:
        """Estimate R_z at each of a block of consecutive samples; equal to :meth:`step` on each up to rounding.

        Args:
            travel: L [m].
            damper_force: F_sd [N] applied from each sample on (ignored in passive mode).
            accel: The accelerometer's f_z [m/s^2] at each sample, NaN where there is none
                (used only with fusion; None: none at all).
            body_accel: The body accelerometer's f_z [m/s^2] at each sample, NaN where there is none
                (used only with identification; None: none at all).

        Returns:
            Per sample: the published R_z [N], the unclamped one, its 1-sigma [N] (NaN for the
            differentiators), whether it is trusted (False while the estimator is still settling
            after a reset) and whether it is the fused estimate.
        """
        travel = np.asarray(travel, dtype=float)
        force = np.zeros_like(travel) if (damper_force is None or self._passive) else np.asarray(damper_force, float)
        r_z, sigma, trusted = self._travel_run(travel, force, body_accel)
        value = np.maximum(0.0, r_z) if self._bank is not None else r_z
        if self._fused is None:
            return BlockEstimate(value, r_z, sigma, trusted, np.zeros(travel.size, dtype=bool))
        a = np.full(travel.size, math.nan) if accel is None else np.asarray(accel, dtype=float)
        fused, ok = self._fused.run(travel, force, a)
        if travel.size:
            self.last_fused = bool(ok[-1])
        self.fused_samples += int(ok.sum())
        fused_sigma = np.zeros(travel.size)
        if ok.any():  # the allowance's mean square runs over the fused samples only, as in step
            lam = self._load_forget
            with np.errstate(over="ignore"):  # an absurd accelerometer sample: refused as implausible downstream
                load_ms = first_order(lam, fused[ok] ** 2, self._fused_load_ms, 1.0 - lam)
            self._fused_load_ms = float(load_ms[-1])
            fused_sigma[ok] = np.sqrt(self._fused_variance(load_ms))
        raw = self.static_reaction + fused
        return BlockEstimate(np.where(ok, np.maximum(0.0, raw), value), np.where(ok, raw, r_z),
                             np.where(ok, fused_sigma, sigma), trusted | ok, ok)

    def _travel_run(self, travel: np.ndarray, force: np.ndarray,
                    body_accel: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The travel estimator's unclamped estimates."""
        index = self._count + np.arange(travel.size)
        self._count += travel.size
        trusted = index >= self.settle_samples
        if self._input is not None:  # the known remainder and departure: a nonlinear recurrence, sample by sample
            body = [math.nan] * travel.size if body_accel is None else np.asarray(body_accel, float).tolist()
            known = self._input
            forces, variances = [], []
            for z, f, a in zip(travel.tolist(), force.tolist(), body, strict=True):
                forces.append(known.step(z, f, a))
                variances.append(known.variance)
            force = np.array(forces)
        excess: np.ndarray | float = 0.0
        static_var: np.ndarray | float = (np.array(variances) if self._input is not None
                                          and self._input.tolerance is not None else 0.0)
        rate: np.ndarray | float = 0.0
        if self.static_load is not None:
            excess, static_sigma = self.static_load.run(travel, force)
            static_var = static_var + (self._payload_gain * static_sigma) ** 2
            if self._travel_rate is not None:
                rate = self._travel_rate.run(travel).rate
        if self._bank is not None:
            out = self._bank.run(travel, force + self._payload_force(excess, travel, force, rate))
            lam = self._load_forget
            if travel.size:
                load_ms = first_order(lam, (out.mean - excess) ** 2, self._load_ms, 1.0 - lam)
                self._load_ms = float(load_ms[-1])
            else:
                load_ms = np.zeros(0)
            sigma = np.sqrt(self._variance(out.variance, load_ms, static_var))
            return self.static_reaction + out.mean, sigma, trusted
        if self._kalman is not None:
            states = self._kalman.run(travel, force + self._payload_force(excess, travel, force, rate))
            sigma = np.sqrt(self._variance(np.full(travel.size, self._kalman.covariance[2, 2]), 0.0, static_var))
            return self.static_reaction + states[:, 2], sigma, trusted
        assert self._differentiator is not None
        nan = np.full(travel.size, np.nan)
        d = self._differentiator.run(travel)
        if self._passive:
            return normal_reaction_passive(self.corner, d.value, d.rate, d.accel), nan, trusted  # eq 15
        return normal_reaction_active(self.corner, d.value, d.accel, force), nan, trusted  # eq 19
