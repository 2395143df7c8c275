"""What the declared tolerances of the vehicle's parameters add to the published 1-sigma of R_z.

A datasheet gives each value with a tolerance: a spring rate of 200 kN/m +- 10 %.  The corner's
``*_tolerance`` fields (:class:`~rz_model.parameters.params.CornerParams`; 0, the default, is a value
known exactly) declare them as the +- bound of a 95 % interval, so a parameter p is taken as off by
a normal error of 1-sigma ``tolerance / 2`` x p.  The observer's R_z (eq 19,
``R_z = R_z,s + m_u L'' + (1 + m_u/m_s)(K_s L - F_sd)``, F_sd = -C_s L' for the passive damper) then
errs by ``dR/dp`` times that error, to first order, with L'' from the travel (not the model):

* K_s: ``(1 + m_u/m_s) L``; C_s (passive): ``(1 + m_u/m_s) L'``;
* m_u: ``L'' + S / m_s + g``, with S = K_s L - F_sd the model's suspension force (the last term is
  the static load m_u g, which no travel shows);
* m_s: ``-(m_u / m_s^2) S``, and ``g`` when the static load is not found online (its own 1-sigma
  covers it when it is).

L, L' and L'' are those of a filter of the nominal model run on the travel. The errors of different
parameters are taken as independent, so their variances add.  Once the suspension is identified
(:mod:`rz_model.estimation.identification`), K_s and C_s take the identification's own 1-sigma
instead of their tolerance's: what it has learnt and applies no longer counts as unknown (m_s keeps
its tolerance: the observer applies the static load found from the travel, not the identified
mass).  The fused estimate's sigma (:mod:`rz_model.estimation.fusion`) leaves them out: its
readout's sensitivities are others, not modelled here.
"""

from __future__ import annotations

from typing import NamedTuple

from rz_model.parameters.params import CornerParams

__all__ = ["ToleranceVariance", "Tolerances"]


class Tolerances(NamedTuple):
    """Relative 1-sigmas of the corner's parameters (half the declared 95 % tolerances)."""

    sprung_mass: float
    unsprung_mass: float
    stiffness: float
    damping: float

    @classmethod
    def of(cls, corner: CornerParams) -> Tolerances:
        """From the corner's declared ``*_tolerance`` fields."""
        return cls(0.5 * corner.sprung_mass_tolerance, 0.5 * corner.unsprung_mass_tolerance,
                   0.5 * corner.suspension_stiffness_tolerance, 0.5 * corner.suspension_damping_tolerance)

    @property
    def any(self) -> bool:
        """Whether any tolerance is declared."""
        return any(t > 0.0 for t in self)


class ToleranceVariance:
    """The variance [N^2] the tolerances add to one sample's R_z (module docstring).

    Args:
        corner: The nominal corner and its tolerances.
        passive: Whether the damper is the passive C_s (else F_sd is applied and C_s plays no part).
        static_load: Whether the static load is found online (then m_s's static weight is its business).
    """

    def __init__(self, corner: CornerParams, passive: bool, static_load: bool) -> None:
        self.tolerances = Tolerances.of(corner)
        c = corner
        self._m_s, self._m_u, self._k, self._g = c.sprung_mass, c.unsprung_mass, c.suspension_stiffness, c.gravity
        self._c = c.suspension_damping if passive else 0.0
        self._ratio = 1.0 + c.unsprung_mass / c.sprung_mass
        self._static = 0.0 if static_load else c.gravity

    def variance(self, state: list[float], applied: float, learnt: tuple[float, float] | None = None) -> float:
        """For the filter state ``[L, L', F, F']`` and the input applied beyond the model's damper [N];
        ``learnt``: the identified 1-sigmas of (K_s, C_s) [N/m, N s/m], once identified and applied."""
        travel, rate, force = state[0], state[1], state[2]
        m_s, m_u = self._m_s, self._m_u
        suspension = self._k * travel + self._c * rate - applied  # S = K_s L - F_sd, F_sd = -C_s L' + applied
        accel = (force - self._ratio * suspension) / m_u  # L'' of the model, eq 19
        t = self.tolerances
        stiffness, damping = learnt if learnt is not None else (t.stiffness * self._k, t.damping * self._c)
        terms = (stiffness * self._ratio * travel,
                 damping * self._ratio * rate * (self._c > 0.0),
                 t.unsprung_mass * m_u * (accel + suspension / m_s + self._g),
                 t.sprung_mass * m_s * (self._static - m_u / (m_s * m_s) * suspension))
        return sum(x * x for x in terms)
