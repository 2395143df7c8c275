"""Sinkage of a flexible tire in Bekker soil (eqs 6-9).

Closure for the tire deflection, which the paper leaves open: the tire is the
spring K_t of Table 1 in series with the ground (eq 1), so under a load R_z it
deflects ``delta_t = R_z / K_t``.  With delta_t fixed, eq 9 gives the flat
contact length, and eq 7 (with eqs 6 and 8) becomes one equation in the
sinkage z_w, solved by bracketed root finding.

The curved-portion reaction W_cu of eq 8 is used exactly as the paper prints
it, with the contact length l_t as the leading factor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from rz_model.errors import NonPhysicalInputError, SinkageError
from rz_model.params import SoilParams, TireParams

__all__ = [
    "ContactState",
    "contact_length",
    "curved_portion_reaction",
    "ground_pressure",
    "solve_sinkage",
    "tire_deflection",
]

_RELATIVE_TOLERANCE = 1e-15


@dataclass(frozen=True)
class ContactState:
    """Solution of eqs 6-9 for one load.

    Attributes:
        normal_reaction: R_z [N] the solution carries.
        sinkage: z_w [m].
        deflection: delta_t [m].
        contact_length: l_t [m].
        ground_pressure: p_gr [Pa] on the flat portion.
        curved_reaction: W_cu [N].
    """

    normal_reaction: float
    sinkage: float
    deflection: float
    contact_length: float
    ground_pressure: float
    curved_reaction: float


def _modulus(soil: SoilParams, tire: TireParams) -> float:
    return soil.k_c / tire.width + soil.k_phi


def ground_pressure(sinkage: float, soil: SoilParams, tire: TireParams) -> float:
    """p_gr [Pa] that sinks a plate of the tire's width by ``sinkage`` (eq 6 inverted)."""
    pressure: float = _modulus(soil, tire) * sinkage ** soil.n  # eq 6
    return pressure


def tire_deflection(normal_reaction: float, stiffness: float) -> float:
    """delta_t [m] of the tire spring under R_z (the closure of this module)."""
    return normal_reaction / stiffness


def contact_length(deflection: float, tire: TireParams) -> float:
    """l_t [m] of the flat portion for a deflection delta_t."""
    d = tire.diameter
    return 2.0 * math.sqrt(max(d * deflection - deflection * deflection, 0.0))  # eq 9


def curved_portion_reaction(sinkage: float, deflection: float, length: float, soil: SoilParams,
                            tire: TireParams) -> float:
    """W_cu [N], the vertical reaction on the curved part of the contact."""
    n = soil.n
    total = sinkage + deflection
    if total <= 0.0:
        return 0.0
    bracket = ((3.0 - n) * total ** 1.5 - (3.0 - n) * deflection ** 1.5 - 3.0 * sinkage * math.sqrt(deflection))
    load: float = length * _modulus(soil, tire) * math.sqrt(tire.diameter) * total ** (n - 1.0) * bracket / 3.0  # eq 8
    return load


def _residual(sinkage: float, load: float, deflection: float, length: float, soil: SoilParams,
              tire: TireParams) -> float:
    flat = ground_pressure(sinkage, soil, tire) * length * tire.width
    return flat + curved_portion_reaction(sinkage, deflection, length, soil, tire) - load  # eq 7


def solve_sinkage(normal_reaction: float, soil: SoilParams, tire: TireParams, tire_stiffness: float) -> ContactState:
    """Solve eqs 6-9 for the sinkage of a flexible tire carrying ``normal_reaction``.

    Args:
        normal_reaction: R_z [N], at least 0.  Zero means the wheel just touches.
        soil: Bekker parameters.
        tire: Diameter and width.
        tire_stiffness: K_t [N/m], which sets the deflection.

    Returns:
        The contact state; eq 7 holds to a relative error below 1e-9.

    Raises:
        NonPhysicalInputError: If the load is negative or not finite.
        SinkageError: If the tire would deflect past its radius, or the wheel
            would sink deeper than its radius before eq 7 balances (buried).
    """
    if not math.isfinite(normal_reaction) or normal_reaction < 0.0:
        raise NonPhysicalInputError(f"normal_reaction must be finite and >= 0 N, got {normal_reaction!r}")
    deflection = tire_deflection(normal_reaction, tire_stiffness)
    radius = 0.5 * tire.diameter
    if deflection >= radius:
        raise SinkageError(
            f"tire deflection {deflection:.4g} m at R_z={normal_reaction:.6g} N reaches the tire radius {radius:g} m")
    length = contact_length(deflection, tire)
    if normal_reaction == 0.0:
        return ContactState(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    if _residual(radius, normal_reaction, deflection, length, soil, tire) < 0.0:
        raise SinkageError(
            f"no sinkage up to the tire radius {radius:g} m carries R_z={normal_reaction:.6g} N on soil "
            f"{soil.name!r}: the wheel is buried")
    from scipy.optimize import brentq  # here, not at import: only the boundaries solve eqs 6-9

    sinkage = brentq(_residual, 0.0, radius, args=(normal_reaction, deflection, length, soil, tire),
                     xtol=1e-300, rtol=_RELATIVE_TOLERANCE, maxiter=500)
    residual = _residual(sinkage, normal_reaction, deflection, length, soil, tire)
    if abs(residual) > 1e-9 * normal_reaction:
        raise SinkageError(f"sinkage solve did not converge at R_z={normal_reaction:.6g} N: residual {residual:.3g} N")
    return ContactState(
        normal_reaction=normal_reaction, sinkage=sinkage, deflection=deflection, contact_length=length,
        ground_pressure=ground_pressure(sinkage, soil, tire),
        curved_reaction=curved_portion_reaction(sinkage, deflection, length, soil, tire))
