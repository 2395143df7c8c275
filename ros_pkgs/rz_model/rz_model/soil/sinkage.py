"""Sinkage of a flexible tire in Bekker soil (eqs 6-9).

Closure for the tire deflection, which the paper leaves open: the tire is the
spring K_t of Table 1 in series with the ground (eq 1), so under a load R_z it
deflects ``delta_t = R_z / K_t``.  With delta_t fixed, eq 9 gives the flat
contact length, and eq 7 (with eqs 6 and 8) becomes one equation in the
sinkage z_w, solved by bisection on [0, radius] down to one ulp (for a whole
grid of loads at once in :func:`solve_sinkage_grid`).

The curved-portion reaction W_cu of eq 8 is used exactly as the paper prints
it, with the contact length l_t as the leading factor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rz_model.errors import NonPhysicalInputError, SinkageError
from rz_model.parameters.params import SoilParams, TireParams

__all__ = [
    "ContactState",
    "SinkageGrid",
    "contact_length",
    "curved_portion_reaction",
    "ground_pressure",
    "solve_sinkage",
    "solve_sinkage_grid",
    "tire_deflection",
]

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
    sinkage = float(solve_sinkage_grid(np.array([normal_reaction]), soil, tire, tire_stiffness).sinkage[0])
    residual = _residual(sinkage, normal_reaction, deflection, length, soil, tire)
    if abs(residual) > 1e-9 * normal_reaction:
        raise SinkageError(f"sinkage solve did not converge at R_z={normal_reaction:.6g} N: residual {residual:.3g} N")
    return ContactState(
        normal_reaction=normal_reaction, sinkage=sinkage, deflection=deflection, contact_length=length,
        ground_pressure=ground_pressure(sinkage, soil, tire),
        curved_reaction=curved_portion_reaction(sinkage, deflection, length, soil, tire))


@dataclass(frozen=True)
class SinkageGrid:
    """Eqs 6-9 solved on a grid of loads (:func:`solve_sinkage_grid`).

    Attributes:
        sinkage: z_w [m] per load, for the loads before :attr:`buried`.
        contact_length: l_t [m] per load, likewise.
        buried: Index of the first load the tire cannot carry (deflection past the radius, or
            the wheel deeper than its radius: :class:`SinkageError` in :func:`solve_sinkage`);
            the number of loads if it carries them all.
    """

    sinkage: np.ndarray
    contact_length: np.ndarray
    buried: int


_BISECTIONS = 1100  # halvings of [0, radius] that bring any bracket, down to the smallest double, to one ulp


def solve_sinkage_grid(loads: np.ndarray, soil: SoilParams, tire: TireParams, tire_stiffness: float) -> SinkageGrid:
    """Eqs 6-9 for increasing loads at once, bisected in arrays.

    Each bracket is halved until it is two adjacent doubles: :func:`solve_sinkage` is this for one load,
    and agrees with ``scipy.optimize.brentq`` (rtol 1e-15) to the rounding of eq 7 on every soil of the table:
    about eps times the root's condition, which a low exponent n and eq 8's cancelling bracket (z << delta)
    raise to ~95 on heavy clay (numpy's array powers differ from scalar ones in the last bits, most where
    numpy uses AVX-512: 1.2e-14 there, 3e-15 without). 801 loads
    take about 15 ms, 5 times less than one bracketed solve per load, and no ``scipy.optimize`` (0.6 s of
    CPU to import, in every node that builds a :class:`~rz_model.monitoring.boundaries.BoundaryTable`).

    Raises:
        NonPhysicalInputError: If a load is negative or not finite, or the loads do not increase.
    """
    r = np.asarray(loads, dtype=float)
    if r.ndim != 1 or not np.all(np.isfinite(r)) or (r.size and r[0] < 0.0) or np.any(np.diff(r) <= 0.0):
        raise NonPhysicalInputError("loads must be finite, >= 0 N and increasing")
    radius, d, n, modulus = 0.5 * tire.diameter, tire.diameter, soil.n, _modulus(soil, tire)
    deflection = r / tire_stiffness
    length = 2.0 * np.sqrt(np.maximum(d * deflection - deflection * deflection, 0.0))  # eq 9

    def residual(z: np.ndarray) -> np.ndarray:  # eq 7 with eqs 6 and 8, as _residual
        total = z + deflection
        bracket = (3.0 - n) * total**1.5 - (3.0 - n) * deflection**1.5 - 3.0 * z * np.sqrt(deflection)
        with np.errstate(divide="ignore", invalid="ignore"):
            curved = np.where(total > 0.0, length * modulus * math.sqrt(d) * total ** (n - 1.0) * bracket / 3.0, 0.0)
        out: np.ndarray = modulus * z**n * length * tire.width + curved - r
        return out

    carried = (deflection < radius) & ((r == 0.0) | (residual(np.full(r.size, radius)) >= 0.0))
    buried = int(np.argmin(carried)) if not carried.all() else r.size
    deflection, length, r = deflection[:buried], length[:buried], r[:buried]
    low, high = np.zeros(buried), np.where(r == 0.0, 0.0, radius)  # no load, no sinkage: nothing to bisect
    for _ in range(_BISECTIONS):  # until every bracket is two adjacent doubles (tiny sinkages take the longest)
        mid = 0.5 * (low + high)
        if np.all((mid == low) | (mid == high)):
            break
        above = residual(mid) >= 0.0
        high, low = np.where(above, mid, high), np.where(above, low, mid)
    return SinkageGrid(sinkage=high, contact_length=np.where(r == 0.0, 0.0, length), buried=buried)
