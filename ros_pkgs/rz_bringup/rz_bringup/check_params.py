"""``rz check-params FILE [--corner c]``: validate a vehicle's parameter file and print its static figures.

The file is read as rcl reads it and each corner is checked as its observer and monitor check
it (:func:`rz_bringup.vehicle_params.check_corner`); a bad value is refused with exit status 2
and the parameter named. For a good file each corner's static figures are printed
(:func:`rz_model.reference.static_figures.static_figures`), before anything runs.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from rz_bringup.vehicle_params import CORNERS, check_corner, corner_section, corner_values, read_vehicle_file
from rz_model.reference.static_figures import static_figures

__all__ = ["check_params"]


def check_params(path: Path, corners: tuple[str, ...] | None = None, out: Any = None) -> int:
    """Check ``path`` for ``corners`` (default: each corner the file names, or ``fl``); print the figures.

    Raises:
        ParameterError: The file or a value in it is refused (``rz`` prints it and exits with 2).
    """
    out = sys.stdout if out is None else out  # at call time, so that a redirected stdout is used
    sections = read_vehicle_file(path)
    chosen = corners or tuple(c for c in CORNERS if corner_section(c) in sections) or ("fl",)
    print(f"rz check-params: {path}", file=out)
    for corner in chosen:
        values = corner_values(sections, corner)
        scenario = check_corner(values, corner)
        figures = static_figures(scenario, float(values.get("peak_friction_default", 0.0)))
        source = "peak_friction_default" if values.get("peak_friction_default") else (
            "terrain.friction_mean" if scenario.terrain.friction_mean else f"soil {scenario.soil.name}, Mohr-Coulomb")
        print(f"{corner}: ok ({scenario.suspension.mode.value}, {scenario.rate_hz:g} Hz, "
              f"joint {values.get('joint_name', f'{corner}_suspension')})", file=out)
        rows = (
            ("R_z,s  static normal reaction (m_s + m_u) g", figures.static_reaction / 1e3, "kN"),
            ("W_s    bearing capacity at R_z,s", figures.bearing_capacity / 1e3, "kN"),
            ("mu_px  peak friction behind R_z^min", figures.peak_friction, f"-   ({source})"),
            ("R_z^min traction limit at R_z,s", figures.minimum_reaction / 1e3, "kN"),
            (f"{scenario.traction.steering_fraction:g} R_z,s steering limit", figures.steering_limit / 1e3, "kN"),
            ("body frequency", figures.body_frequency, "Hz"),
            ("wheel-hop frequency", figures.wheel_hop_frequency, "Hz"),
        )
        for label, value, unit in rows:
            print(f"  {label:<44} {value:10.4g} {unit}", file=out)
        if figures.bearing_capacity <= figures.static_reaction:
            print(f"  note: W_s is below R_z,s: the bearing alarm is raised at rest on soil {scenario.soil.name}",
                  file=out)
    return 0
