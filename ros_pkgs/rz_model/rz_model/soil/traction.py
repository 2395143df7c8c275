"""Lower limits of the normal reaction: traction (eqs 12-13) and steerability."""

from __future__ import annotations

from typing import overload

import numpy as np

from rz_model.parameters.params import SoilParams, TireParams, TractionParams

__all__ = ["compaction_resistance", "minimum_normal_reaction", "motion_resistance", "steering_limit"]


def compaction_resistance(sinkage: np.ndarray | float, soil: SoilParams, tire: TireParams) -> np.ndarray | float:
    """Bekker's compaction resistance R_c [N] of a wheel of width b sunk by z_w.

    ``R_c = b (k_c / b + k_phi) z^(n + 1) / (n + 1)`` (Bekker, Theory of Land
    Locomotion, 1956; Wong, Theory of Ground Vehicles, ch. 2).
    """
    z = np.asarray(sinkage, dtype=float)
    out = tire.width * (soil.k_c / tire.width + soil.k_phi) * z ** (soil.n + 1.0) / (soil.n + 1.0)
    return float(out) if out.ndim == 0 else out


def motion_resistance(sinkage: np.ndarray | float, soil: SoilParams, tire: TireParams, traction: TractionParams,
                      corner_mass: float, gravity: float) -> np.ndarray | float:
    """R_mSigma [N]: compaction resistance plus the grade and inertia of the corner's mass."""
    extra = corner_mass * (gravity * np.sin(traction.grade) + traction.longitudinal_acceleration)
    out = np.asarray(compaction_resistance(sinkage, soil, tire)) + extra
    return float(out) if out.ndim == 0 else out


@overload
def minimum_normal_reaction(motion_resistance_n: float, peak_friction: float) -> float: ...


@overload
def minimum_normal_reaction(motion_resistance_n: np.ndarray | float,
                            peak_friction: np.ndarray | float) -> np.ndarray | float: ...


def minimum_normal_reaction(motion_resistance_n: np.ndarray | float,
                            peak_friction: np.ndarray | float) -> np.ndarray | float:
    """R_z^min [N] that lets the wheel develop R_mSigma at peak friction mu_px.

    From eq 13, ``mu_px R_z^min = R_mSigma``.  A negative resistance (downhill)
    needs no traction, so the limit is floored at 0.
    """
    if isinstance(motion_resistance_n, float) and isinstance(peak_friction, float):  # the per-sample path
        return max(motion_resistance_n, 0.0) / peak_friction  # eq 13
    # eq 13
    out = np.maximum(np.asarray(motion_resistance_n, dtype=float), 0.0) / np.asarray(peak_friction, dtype=float)
    return float(out) if out.ndim == 0 else out


def steering_limit(static_reaction: float, traction: TractionParams) -> float:
    """The steerability limit 0.2 R_z,s [N] (the fraction is a parameter, default 0.2)."""
    return traction.steering_fraction * static_reaction


def mohr_coulomb_peak_friction(soil: SoilParams, contact_area: float, load: float) -> float:
    """Peak traction coefficient the soil's shear strength allows: (A c + W tan phi) / W.

    This is the maximum thrust of a contact patch of area A under load W
    (Bekker 1956; Wong, Theory of Ground Vehicles, ch. 2), divided by the load.
    """
    friction: float = (contact_area * soil.cohesion + load * np.tan(soil.friction_angle)) / load
    return friction
