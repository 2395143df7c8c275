"""A two-corner vehicle's parameter file for the rz vehicle tests: its own joint names, a lighter rear body."""

from __future__ import annotations

RATE = 500.0
SPRUNG = {"fl": 1221.7, "rr": 1000.0}  # the rear corner's own sprung mass, from its section
UNSPRUNG, G = 180.0, 9.81

PARAMS = f"""\
/**:
  ros__parameters:
    rate_hz: {RATE}
    soil:
      name: norfolk_sandy_loam
/fl/**:
  ros__parameters:
    joint_name: fl_shock
    peak_friction_default: 0.5
/rr/**:
  ros__parameters:
    joint_name: rr_shock
    corner:
      sprung_mass: {SPRUNG["rr"]}
"""
