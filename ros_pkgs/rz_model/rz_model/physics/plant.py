"""The simulated plant's departures from the model the observer assumes.

The observer is built from the nominal :class:`~rz_model.parameters.params.CornerParams`; the simulator
(``corner_sim``, and the offline benches through :func:`rz_model.physics.drive.drive`) may run a
different true plant, described by :class:`PlantParams` (ROS parameters ``plant.*``, read by
the simulator only).  The defaults are the nominal plant: every scale 1, a symmetric damper,
no bump stops.

* **Mismatch.** The true m_s, m_u, K_s and C_s are the nominal ones times the ``*_scale``
  factors.  The true static load is then (m_s' + m_u') g.
* **Travel zero** (``travel_zero``). ``nominal_load`` (the default) is how vehicles calibrate a
  height sensor: once, at the nominal load, at rest.  The travel is then measured from the ride
  height the true spring takes under the nominal sprung weight, so a payload shows as a static
  deflection, ``(m_s' - m_s) g / K_s'`` (:meth:`PlantParams.travel_offset`).  ``true_ride_height``
  zeroes the sensor at the true plant's own static ride height, loaded as it is: the static
  load is then invisible in the travel.  ``sensor.bias`` models a zero error on top of either.
* **Controllers** keep the nominal values: eq 20's gain is the nominal K_s, the semi-active law
  of eq 16 uses the nominal K_s.
* **Asymmetric damper** (passive mode): compression and rebound coefficients in the ratio
  1 : ``damper_rebound_ratio`` x ``corner.damping_rebound_ratio`` (the one the observer knows) with
  their mean equal to the true C_s, so C_compression = 2 C_s / (1 + r) and C_rebound = r
  C_compression (:meth:`~rz_model.parameters.params.CornerParams.damper_coefficients`).  Compression is L' > 0.
* **Bump stops** at the travel limits: beyond ``bump_stop_compression`` (L > limit) or
  ``bump_stop_rebound`` (L < -limit) a spring of ``bump_stop_stiffness`` acts between the
  masses, in parallel with K_s.  A limit of 0 means no stop on that side.

:meth:`PlantParams.true_corner` gives the true corner parameters.  The dynamics integrate the
piecewise-linear plant exactly, locating each switch (damper direction, stop contact) inside
its sample interval (:mod:`rz_model.physics.dynamics`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import ClassVar

from rz_model.parameters.params import CornerParams, ValidatedParams, choice, ranged

__all__ = ["PlantParams"]


@dataclass(frozen=True)
class PlantParams(ValidatedParams):
    """How the simulated plant differs from the nominal corner (all defaults: it does not)."""

    PREFIX: ClassVar[str] = "plant"

    sprung_mass_scale: float = ranged(1.0, 0.1, 10.0, unit="1", doc="true m_s / nominal m_s")
    unsprung_mass_scale: float = ranged(1.0, 0.1, 10.0, unit="1", doc="true m_u / nominal m_u")
    stiffness_scale: float = ranged(1.0, 0.1, 10.0, unit="1", doc="true K_s / nominal K_s")
    damping_scale: float = ranged(1.0, 0.0, 10.0, unit="1", doc="true C_s / nominal C_s (passive damper)")
    damper_rebound_ratio: float = ranged(
        1.0, 0.1, 10.0, unit="1", doc="C_rebound / C_compression of the passive damper, mean = C_s")
    bump_stop_compression: float = ranged(0.0, 0.0, 1.0, unit="m", doc="compression travel limit, 0 = no stop")
    bump_stop_rebound: float = ranged(0.0, 0.0, 1.0, unit="m", doc="rebound travel limit (L < -limit), 0 = no stop")
    bump_stop_stiffness: float = ranged(5e5, 0.0, 1e8, low_open=True, unit="N/m", doc="stiffness of a bump stop")
    travel_zero: str = choice("nominal_load", ("nominal_load", "true_ride_height"),
                              doc="where the travel sensor reads 0: the ride height at the nominal load (as vehicles "
                                  "calibrate it; a payload shows as static deflection) or the true plant's own")

    @property
    def nominal(self) -> bool:
        """True when the plant is the nominal corner (nothing to simulate differently)."""
        return self == PlantParams()

    def true_corner(self, corner: CornerParams) -> CornerParams:
        """The true corner: the nominal one with m_s, m_u, K_s and C_s scaled."""
        return dataclasses.replace(
            corner, sprung_mass=corner.sprung_mass * self.sprung_mass_scale,
            unsprung_mass=corner.unsprung_mass * self.unsprung_mass_scale,
            suspension_stiffness=corner.suspension_stiffness * self.stiffness_scale,
            suspension_damping=corner.suspension_damping * self.damping_scale)

    def travel_offset(self, corner: CornerParams) -> float:
        """L [m] the sensor reads with the true plant at rest: its static deflection beyond the zero.

        ``(m_s' - m_s) g / K_s'`` with ``travel_zero`` nominal_load (compression positive: a payload
        compresses the spring), 0 with true_ride_height.
        """
        if self.travel_zero == "true_ride_height":
            return 0.0
        true = self.true_corner(corner)
        return (true.sprung_mass - corner.sprung_mass) * corner.gravity / true.suspension_stiffness

