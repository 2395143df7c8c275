"""Inverse dynamics: R_z from the suspension travel alone (eqs 14-16, 19-20).

No tire or ground stiffness appears here; that is the point of the method.
Sign conventions are those of :mod:`rz_model.parameters.conventions`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rz_model.parameters.params import CornerParams
from rz_model.physics.coupling import static_normal_reaction

__all__ = [
    "RequiredDamping",
    "normal_reaction_active",
    "normal_reaction_passive",
    "required_damping",
    "travel",
]


def travel(z_s: np.ndarray, z_u: np.ndarray) -> np.ndarray:
    """L = z_s - z_u [m] in paper coordinates (compression positive)."""
    length: np.ndarray = z_s - z_u  # eq 14
    return length


def normal_reaction_passive(corner: CornerParams, travel_m: np.ndarray, travel_rate: np.ndarray,
                            travel_accel: np.ndarray, damping: np.ndarray | float | None = None) -> np.ndarray:
    """R_z [N] from L, L', L'' with a damper of coefficient C_s (passive or semi-active).

    Args:
        corner: Masses and K_s; C_s defaults to the passive ``suspension_damping``.
        travel_m: L [m].
        travel_rate: L' [m/s].
        travel_accel: L'' [m/s^2].
        damping: The damping coefficient in force at each sample [N s/m] (semi-active).
    """
    c_s = corner.suspension_damping if damping is None else damping
    m_s, m_u, k_s = corner.sprung_mass, corner.unsprung_mass, corner.suspension_stiffness
    r_z: np.ndarray = (static_normal_reaction(corner) + m_u * travel_accel
                       + (m_u / m_s + 1.0) * (c_s * travel_rate + k_s * travel_m))  # eq 15
    return r_z


def normal_reaction_active(corner: CornerParams, travel_m: np.ndarray, travel_accel: np.ndarray,
                           damper_force: np.ndarray) -> np.ndarray:
    """R_z [N] from L, L'' and the applied suspension force F_sd (active, or any measured force).

    With ``F_sd = -C_s L'`` this is eq 15 again, so it serves every mode when the
    applied force is known.
    """
    m_s, m_u, k_s = corner.sprung_mass, corner.unsprung_mass, corner.suspension_stiffness
    r_z: np.ndarray = (static_normal_reaction(corner) + m_u * travel_accel
                       + (m_u / m_s + 1.0) * (k_s * travel_m - damper_force))  # eq 19
    return r_z


@dataclass(frozen=True)
class RequiredDamping:
    """What it takes to hold the sprung mass still (the data of Figs. 6-8).

    Attributes:
        damping: C_s of eq 16 with z_s'' = 0 [N s/m]; NaN where L' = 0 (undefined).
        force: F_sd of eq 20 [N].
        damping_histogram: (counts, bin edges) of the finite damping values.
        force_histogram: (counts, bin edges) of the force.
    """

    damping: np.ndarray
    force: np.ndarray
    damping_histogram: tuple[np.ndarray, np.ndarray]
    force_histogram: tuple[np.ndarray, np.ndarray]


def required_damping(corner: CornerParams, travel_m: np.ndarray, travel_rate: np.ndarray,
                     sprung_accel: np.ndarray | float = 0.0, damping_bins: np.ndarray | int = 50,
                     force_bins: np.ndarray | int = 50) -> RequiredDamping:
    """C_s (eq 16) and F_sd (eq 20) that give the sprung mass the acceleration ``sprung_accel`` (0: held still).

    ``damping_bins`` and ``force_bins`` are passed to :func:`numpy.histogram`.
    """
    k_s, m_s = corner.suspension_stiffness, corner.sprung_mass
    with np.errstate(divide="ignore", invalid="ignore"):
        damping = np.where(travel_rate != 0.0,
                           (np.asarray(sprung_accel) * m_s - k_s * travel_m) / travel_rate, np.nan)  # eq 16
    force = k_s * np.asarray(travel_m) + m_s * np.asarray(sprung_accel)  # eq 20 (eq 17 solved for F_sd)
    finite = damping[np.isfinite(damping)]
    return RequiredDamping(
        damping=damping, force=force,
        damping_histogram=np.histogram(finite, bins=damping_bins),
        force_histogram=np.histogram(force, bins=force_bins))
