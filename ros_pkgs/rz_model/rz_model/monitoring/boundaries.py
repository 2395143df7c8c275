"""The live boundaries of R_z as a lookup table, for per-sample use.

Solving eqs 6-9 costs a root search; a monitor running at 1 kHz cannot afford
one per sample.  :class:`BoundaryTable` solves them once on a grid of loads,
whenever the parameters change, and interpolates: W_s (eqs 10-11) and the
compaction part of R_mSigma are smooth in R_z, so linear interpolation on a
fine grid is accurate to well below the model's own uncertainty (a test bounds
the error against the direct solve).

**A wheel in the air has lost traction and steering.**  Both lower limits are at least the
contact load ``traction.contact_load_fraction`` x R_z,s (:attr:`BoundaryTable.contact_load`):
R_z^min = max(R_mSigma / mu_px, contact load) (eq 13) and the steering limit
max(0.2 R_z,s, contact load).  At R_z = 0 the traction margin is then -contact load < 0 rather
than 0, so flight counts as crossed for both; the monitor, ``rz analyze`` and the sweeps all
read these limits from here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rz_model.parameters.params import CornerParams, SoilParams, TireParams, TractionParams
from rz_model.physics.coupling import static_normal_reaction
from rz_model.soil.bearing import bearing_capacity
from rz_model.soil.sinkage import solve_sinkage, solve_sinkage_grid
from rz_model.soil.traction import minimum_normal_reaction, motion_resistance, steering_limit

__all__ = ["Boundaries", "BoundaryTable", "Margins", "margins"]


@dataclass(frozen=True)
class Boundaries:
    """Boundaries of R_z at a set of samples [N]."""

    bearing_capacity: np.ndarray
    minimum_reaction: np.ndarray
    steering_limit: float | np.ndarray  # one value, or one per sample under a static load found online


@dataclass(frozen=True)
class Margins:
    """Signed distances to each boundary [N]; negative means the boundary is crossed.

    Attributes:
        bearing: W_s - R_z.
        traction: R_z - R_z^min.
        steering: R_z - 0.2 R_z,s.
    """

    bearing: np.ndarray
    traction: np.ndarray
    steering: np.ndarray


class BoundaryTable:
    """W_s and R_mSigma tabulated against R_z for one corner, tire, soil and traction set.

    Args:
        corner: Corner (masses, K_t, gravity).
        tire: Tire geometry.
        soil: Soil parameters.
        traction: Grade, acceleration and steering fraction.
        max_load_factor: The table spans R_z in [0, max_load_factor R_z,s]; loads
            above it are clamped to the last entry (reported by :meth:`covers`).
        points: Grid size.

    Loads at which eqs 6-9 put the wheel deeper than its radius are "buried":
    :attr:`buried_load` is the first such grid load (None if there is none), and
    the entries from there on repeat the last solvable one.
    """

    def __init__(self, corner: CornerParams, tire: TireParams, soil: SoilParams, traction: TractionParams,
                 max_load_factor: float = 4.0, points: int = 801) -> None:
        self.corner, self.tire, self.soil, self.traction = corner, tire, soil, traction
        self.static_reaction = static_normal_reaction(corner)
        self.loads = np.linspace(0.0, max_load_factor * self.static_reaction, points)
        grid = solve_sinkage_grid(self.loads, soil, tire, corner.tire_stiffness)
        valid = grid.buried  # deeper than the radius from there on: keep the last valid entry
        self.buried_load: float | None = float(self.loads[valid]) if valid < points else None
        self.sinkage = np.concatenate([grid.sinkage, np.full(points - valid, grid.sinkage[-1])])
        self.contact_length = np.concatenate([grid.contact_length, np.full(points - valid, grid.contact_length[-1])])
        self.bearing = np.asarray(bearing_capacity(self.contact_length, self.sinkage, soil, tire))
        mass = corner.sprung_mass + corner.unsprung_mass
        self.resistance = np.asarray(motion_resistance(self.sinkage, soil, tire, traction, mass, corner.gravity))
        self._per_kg = corner.gravity * np.sin(traction.grade) + traction.longitudinal_acceleration
        self.set_static_load(self.static_reaction)
        self._bearing_list: list[float] = self.bearing.tolist()
        self._resistance_list: list[float] = self.resistance.tolist()
        # The scalar path's constants as plain floats (the same values: numpy's float64 arithmetic is IEEE's too).
        self._step = float(self.loads[1] - self.loads[0])
        self._max_load = float(self.loads[-1])
        self._last_index = points - 2

    def set_static_load(self, static_reaction: float) -> None:
        """Use ``static_reaction`` [N] (R_z,s with a payload found online) for the limits that scale with it.

        They are the steering limit (0.2 R_z,s), the contact load (``contact_load_fraction`` x R_z,s)
        and the grade and inertia terms of R_mSigma (the payload's mass, (R_z,s' - R_z,s) / g, is
        pulled up the grade and accelerated too).  The tabulated sinkage and W_s depend on the
        instantaneous R_z only.  :attr:`static_reaction` stays the nominal R_z,s, the alarms' scale.
        """
        self.static_load = float(static_reaction)
        self.contact_load = self.traction.contact_load_fraction * self.static_load
        self.steering = max(steering_limit(self.static_load, self.traction), self.contact_load)
        self._resistance_offset = float((self.static_load - self.static_reaction) / self.corner.gravity * self._per_kg)

    @property
    def max_load(self) -> float:
        """Largest tabulated R_z [N]."""
        return float(self.loads[-1])

    def covers(self, normal_reaction: np.ndarray | float) -> np.ndarray:
        """True where R_z lies inside the tabulated span and the wheel is not buried."""
        r = np.asarray(normal_reaction)
        if self.buried_load is None:
            return (r >= 0.0) & (r <= self.max_load)
        return (r >= 0.0) & (r < self.buried_load)

    def sinkage_at(self, normal_reaction: np.ndarray | float) -> np.ndarray:
        """z_w [m] at R_z (0 for a lifted wheel)."""
        sinkage: np.ndarray = np.interp(normal_reaction, self.loads, self.sinkage)
        return sinkage

    def at(self, normal_reaction: float, peak_friction: float) -> tuple[float, float]:
        """(W_s, R_z^min) [N] at one sample: the scalar fast path of :meth:`boundaries`, same interpolation."""
        pos = min(max(normal_reaction, 0.0), self._max_load) / self._step
        i = min(int(pos), self._last_index)
        frac = pos - i
        bearing, resistance = self._bearing_list, self._resistance_list
        w_s = bearing[i] * (1.0 - frac) + bearing[i + 1] * frac
        r_m = resistance[i] * (1.0 - frac) + resistance[i + 1] * frac + self._resistance_offset
        return w_s, max(minimum_normal_reaction(r_m, peak_friction), self.contact_load)

    def boundaries(self, normal_reaction: np.ndarray | float, peak_friction: np.ndarray | float,
                   static_load: np.ndarray | None = None) -> Boundaries:
        """W_s and R_z^min at each sample; a lifted wheel (R_z <= 0) uses the zero-load entry.

        R_z^min is at least :attr:`contact_load`, so a wheel in the air has a negative traction margin.
        ``static_load``: R_z,s at each sample (:meth:`set_static_load`'s, per sample); None: the one set.
        """
        r = np.asarray(normal_reaction, dtype=float)
        capacity = np.interp(r, self.loads, self.bearing)
        resistance = np.interp(r, self.loads, self.resistance)
        contact: float | np.ndarray = self.contact_load
        steering: float | np.ndarray = self.steering
        if static_load is None:
            resistance = resistance + self._resistance_offset
        else:
            loaded = np.asarray(static_load, dtype=float)
            contact = self.traction.contact_load_fraction * loaded
            steering = np.maximum(self.traction.steering_fraction * loaded, contact)  # steering_limit, per sample
            resistance = resistance + (loaded - self.static_reaction) / self.corner.gravity * self._per_kg
        return Boundaries(
            bearing_capacity=capacity,
            minimum_reaction=np.maximum(np.asarray(minimum_normal_reaction(resistance, peak_friction)), contact),
            steering_limit=steering)

    def static_boundaries(self, peak_friction: float) -> tuple[float, float]:
        """(W_s, R_z^min) [N] at the static load R_z,s, solved directly rather than interpolated."""
        state = solve_sinkage(self.static_reaction, self.soil, self.tire, self.corner.tire_stiffness)
        w_s = float(bearing_capacity(state.contact_length, state.sinkage, self.soil, self.tire))
        mass = self.corner.sprung_mass + self.corner.unsprung_mass
        r_m = float(motion_resistance(state.sinkage, self.soil, self.tire, self.traction, mass, self.corner.gravity))
        return w_s, max(float(minimum_normal_reaction(r_m, peak_friction)), self.contact_load)


def margins(normal_reaction: np.ndarray, bounds: Boundaries) -> Margins:
    """Distances of R_z to its three boundaries [N]."""
    r = np.asarray(normal_reaction, dtype=float)
    return Margins(
        bearing=bounds.bearing_capacity - r,
        traction=r - bounds.minimum_reaction,
        steering=r - bounds.steering_limit)
