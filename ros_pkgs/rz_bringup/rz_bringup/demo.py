"""``rz demo``: the model end to end for the paper's corner, printed as a table."""

from __future__ import annotations

import dataclasses

import numpy as np

from rz_model.monitoring.boundaries import BoundaryTable, margins
from rz_model.parameters.params import SuspensionMode
from rz_model.physics.drive import drive
from rz_model.physics.inverse import normal_reaction_active
from rz_model.physics.scenario import Scenario, terrain_for
from rz_model.reference.spectrum import dominant_peaks

__all__ = ["run_demo"]


def run_demo(base: Scenario, duration: float = 20.0) -> str:
    """Simulate each suspension mode over the same terrain and report R_z against its boundaries."""
    profile = terrain_for(base)
    table = BoundaryTable(base.corner, base.tire, base.soil, base.traction)
    mean_mu = float(profile.peak_friction.mean())
    w_s, r_min = table.static_boundaries(mean_mu)
    lines = [
        f"corner: R_z,s = {table.static_reaction:.1f} N, soil {base.soil.name}, terrain class "
        f"{base.terrain.terrain_class}, {base.speed * 3.6:.0f} km/h, {duration:g} s at {base.rate_hz:g} Hz",
        f"static boundaries: W_s = {w_s:.0f} N, R_z^min = {r_min:.0f} N (mean mu_px {mean_mu:.3f}), "
        f"steering 0.2 R_z,s = {table.steering:.0f} N",
        f"{'mode':<12}{'R_z mean':>10}{'R_z std':>9}{'R_z min':>9}{'R_z max':>9}"
        f"{'>W_s s':>8}{'<Rmin s':>8}{'<steer s':>9}{'peak Hz':>9}{'|eq19-eq5| max':>16}",
    ]
    for mode in SuspensionMode:
        scenario = dataclasses.replace(base, suspension=dataclasses.replace(base.suspension, mode=mode))
        run = drive(scenario, duration, profile=profile)
        traj = run.trajectory
        r_z = traj.normal_reaction
        m = margins(r_z, table.boundaries(r_z, run.peak_friction))
        dt = traj.dt
        recovered = normal_reaction_active(scenario.corner, traj.travel, traj.travel_acceleration, traj.damper_force)
        peak = dominant_peaks(r_z, scenario.rate_hz, count=1, resolution_hz=max(0.05, 1.0 / duration))[0]
        lines.append(
            f"{mode.value:<12}{r_z.mean():>10.0f}{r_z.std():>9.0f}{r_z.min():>9.0f}{r_z.max():>9.0f}"
            f"{np.sum(m.bearing < 0) * dt:>8.2f}{np.sum(m.traction < 0) * dt:>8.2f}{np.sum(m.steering < 0) * dt:>9.2f}"
            f"{peak.frequency:>9.2f}{np.abs(recovered - r_z).max():>16.2e}")
    return "\n".join(lines)


