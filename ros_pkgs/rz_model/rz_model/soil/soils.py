"""Library of soils by snake_case name.

Bekker and Mohr-Coulomb values are from J. Y. Wong, Theory of Ground Vehicles
(4th ed., 2008), Table 2.3, converted to SI.  That table gives no unit weight;
the values below are typical bulk unit weights for the soil type and moisture
(sands and clays: B. M. Das, Principles of Geotechnical Engineering, typical
unit weights table; snow: bulk densities of 200-300 kg/m^3 for settled snow),
and are our choice.  ``norfolk_sandy_loam`` is the paper's Table 2.
"""

from __future__ import annotations

from rz_model.errors import ParameterError
from rz_model.parameters.params import SoilParams

__all__ = ["DEFAULT_SOIL", "SOILS", "soil_by_name"]

DEFAULT_SOIL = "norfolk_sandy_loam"


def _wong(name: str, n: float, k_c_kn: float, k_phi_kn: float, c_kpa: float, phi_deg: float,
          gamma_kn: float) -> SoilParams:
    """Build a soil from the table's kN-based units."""
    return SoilParams(name=name, n=n, k_c=k_c_kn * 1e3, k_phi=k_phi_kn * 1e3, cohesion=c_kpa * 1e3,
                      friction_angle_deg=phi_deg, unit_weight=gamma_kn * 1e3)


SOILS: dict[str, SoilParams] = {
    # The paper's Table 2 (from its ref [18]); gamma 11.8701 kN/m^3 as printed.
    "norfolk_sandy_loam": SoilParams(),
    # Wong Table 2.3 rows, gamma ours:
    "dry_sand": _wong("dry_sand", 1.1, 0.99, 1528.43, 1.04, 28.0, 15.7),  # LLL dry sand
    "sandy_loam": _wong("sandy_loam", 0.7, 5.27, 1515.04, 1.72, 29.0, 16.5),  # LLL, 15 % moisture
    "sandy_loam_michigan": _wong("sandy_loam_michigan", 0.4, 11.42, 808.96, 9.65, 35.0, 17.5),  # 23 % moisture
    "clayey_soil_38": _wong("clayey_soil_38", 0.5, 13.19, 692.15, 4.14, 13.0, 17.0),  # Thailand, 38 % moisture
    "clayey_soil_55": _wong("clayey_soil_55", 0.7, 16.03, 1262.53, 2.07, 10.0, 16.0),  # Thailand, 55 % moisture
    "heavy_clay_25": _wong("heavy_clay_25", 0.13, 12.70, 1555.95, 68.95, 34.0, 19.0),  # WES, 25 % moisture
    "heavy_clay_40": _wong("heavy_clay_40", 0.11, 1.84, 103.27, 20.69, 6.0, 17.5),  # WES, 40 % moisture (wet clay)
    "lean_clay_22": _wong("lean_clay_22", 0.2, 16.43, 1724.69, 68.95, 20.0, 19.5),  # WES, 22 % moisture
    "lean_clay_32": _wong("lean_clay_32", 0.15, 1.52, 119.61, 13.79, 11.0, 18.5),  # WES, 32 % moisture
    "snow_us": _wong("snow_us", 1.6, 4.37, 196.72, 1.03, 19.7, 2.5),  # U.S. snow
    "snow_sweden": _wong("snow_sweden", 1.44, 10.55, 66.08, 6.0, 20.7, 3.0),  # Swedish snow
}


def soil_by_name(name: str) -> SoilParams:
    """Return the soil called ``name`` or raise :class:`ParameterError` listing the known names."""
    try:
        return SOILS[name]
    except KeyError:
        raise ParameterError("soil.name", name, "one of " + ", ".join(sorted(SOILS))) from None
