"""Soil bearing capacity under the tire (eqs 10-11), Terzaghi general shear."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from rz_model.errors import NonPhysicalInputError
from rz_model.parameters.params import SoilParams, TireParams

__all__ = ["N_GAMMA_DEFINITION", "BearingFactors", "bearing_capacity", "terzaghi_factors"]

N_GAMMA_DEFINITION = "Terzaghi (1943): N_gamma = tan(phi)/2 * (K_pgamma / cos^2(phi) - 1), K_pgamma from Bowles (1996)"

# Passive earth-pressure coefficient K_pgamma against friction angle, as tabulated by
# J. E. Bowles, Foundation Analysis and Design, 5th ed. (1996), Table 4-1, for Terzaghi's N_gamma.
# Interpolated linearly in phi between the tabulated angles.
_KPG_PHI_DEG = np.array([0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0, 45.0, 50.0])
_KPG = np.array([10.8, 12.2, 14.7, 18.6, 25.0, 35.0, 52.0, 82.0, 141.0, 298.0, 800.0])


class BearingFactors(NamedTuple):
    """Terzaghi's dimensionless bearing-capacity factors."""

    n_c: float
    n_q: float
    n_gamma: float


def terzaghi_factors(friction_angle_deg: float) -> BearingFactors:
    """N_c, N_q and N_gamma of Terzaghi's general-shear theory.

    N_q and N_c are the closed forms (Terzaghi 1943; e.g. Das, Principles of
    Foundation Engineering, eqs 3.4-3.5):
    ``N_q = exp((3 pi / 2 - phi) tan phi) / (2 cos^2(45 deg + phi / 2))`` and
    ``N_c = (N_q - 1) cot phi``, whose limit at phi = 0 is ``3 pi / 2 + 1``.
    N_gamma has no closed form; see :data:`N_GAMMA_DEFINITION`.
    """
    if not 0.0 <= friction_angle_deg <= 50.0:
        raise NonPhysicalInputError(f"friction angle must be in [0, 50] deg, got {friction_angle_deg!r}")
    phi = math.radians(friction_angle_deg)
    n_q = math.exp((1.5 * math.pi - phi) * math.tan(phi)) / (2.0 * math.cos(math.radians(45.0) + phi / 2.0) ** 2)
    n_c = 1.5 * math.pi + 1.0 if phi == 0.0 else (n_q - 1.0) / math.tan(phi)
    k_pg = float(np.interp(friction_angle_deg, _KPG_PHI_DEG, _KPG))
    n_gamma = 0.5 * math.tan(phi) * (k_pg / math.cos(phi) ** 2 - 1.0)
    return BearingFactors(n_c, n_q, n_gamma)


def bearing_capacity(contact_length: np.ndarray | float, sinkage: np.ndarray | float, soil: SoilParams,
                     tire: TireParams) -> np.ndarray | float:
    """W_s [N]: the load the contact patch carries without plastic failure of the soil.

    Args:
        contact_length: l_t [m]; the contact area is A = l_t b.
        sinkage: z_w [m], which sets the surcharge q = gamma z_w of the bulldozed soil.
        soil: Strength parameters and unit weight.
        tire: Width b.
    """
    f = terzaghi_factors(soil.friction_angle_deg)
    area = np.multiply(contact_length, tire.width)
    surcharge = soil.unit_weight * np.asarray(sinkage)  # eq 11
    # eq 10
    capacity = area * (soil.cohesion * f.n_c + surcharge * f.n_q + 0.5 * soil.unit_weight * tire.width * f.n_gamma)
    return float(capacity) if np.ndim(capacity) == 0 else capacity
