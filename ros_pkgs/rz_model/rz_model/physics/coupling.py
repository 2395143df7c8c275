"""Tire and ground in series (eqs 1-2) and the static normal reaction."""

from __future__ import annotations

from rz_model.parameters.params import CornerParams

__all__ = ["series", "static_normal_reaction", "tire_ground_damping", "tire_ground_stiffness"]


def series(a: float, b: float) -> float:
    """Combine two springs (or two dampers) joined in series."""
    return a * b / (a + b)


def tire_ground_stiffness(corner: CornerParams) -> float:
    """K_tg [N/m] of the tire and the ground in series."""
    return series(corner.tire_stiffness, corner.ground_stiffness)  # eq 1


def tire_ground_damping(corner: CornerParams) -> float:
    """C_tg [N s/m] of the tire and the ground in series."""
    return series(corner.tire_damping, corner.ground_damping)  # eq 2


def static_normal_reaction(corner: CornerParams) -> float:
    """R_z,s [N]: the weight of the wheel module, (m_s + m_u) g."""
    return (corner.sprung_mass + corner.unsprung_mass) * corner.gravity
