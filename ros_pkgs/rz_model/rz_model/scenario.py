"""A corner driven over a terrain at constant speed: the model end to end, without ROS.

This is the one place that turns a terrain profile into a ground history for the
dynamics, so the live simulator, offline analysis and batch sweeps drive the
corner the same way.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rz_model.conventions import paper_from_height
from rz_model.dynamics import CornerModel, Trajectory
from rz_model.errors import ParameterError
from rz_model.params import CornerParams, SoilParams, SuspensionParams, TireParams, TractionParams
from rz_model.sinkage import solve_sinkage
from rz_model.coupling import static_normal_reaction
from rz_model.terrain import TerrainParams, TerrainProfile, generate_terrain
from rz_model.traction import mohr_coulomb_peak_friction

__all__ = ["Drive", "Scenario", "drive", "terrain_for"]


@dataclass(frozen=True)
class Scenario:
    """Everything that defines one simulated run of one corner."""

    corner: CornerParams = field(default_factory=CornerParams)
    tire: TireParams = field(default_factory=TireParams)
    suspension: SuspensionParams = field(default_factory=SuspensionParams)
    soil: SoilParams = field(default_factory=SoilParams)
    traction: TractionParams = field(default_factory=TractionParams)
    terrain: TerrainParams = field(default_factory=TerrainParams)
    speed: float = 40.0 / 3.6
    rate_hz: float = 1000.0

    def __post_init__(self) -> None:
        if not 0.0 < self.speed <= 60.0:
            raise ParameterError("speed", self.speed, "in (0, 60] m/s")


@dataclass(frozen=True)
class Drive:
    """A simulated run: the trajectory, and the terrain under the tire at each sample."""

    trajectory: Trajectory
    position: np.ndarray
    height: np.ndarray
    peak_friction: np.ndarray


def terrain_for(scenario: Scenario) -> TerrainProfile:
    """Generate the scenario's terrain; a friction mean of 0 takes the soil's Mohr-Coulomb estimate."""
    static = static_normal_reaction(scenario.corner)
    contact = solve_sinkage(static, scenario.soil, scenario.tire, scenario.corner.tire_stiffness)
    mean = mohr_coulomb_peak_friction(scenario.soil, contact.contact_length * scenario.tire.width, static)
    return generate_terrain(scenario.terrain, mean)


def drive(scenario: Scenario, duration: float, offset: float = 0.0, profile: TerrainProfile | None = None,
          model: CornerModel | None = None) -> Drive:
    """Simulate ``duration`` seconds of the scenario's corner.

    Args:
        scenario: Corner, control, soil and terrain.
        duration: Simulated time [s].
        offset: Track position of the tire at t = 0 [m]; a rear corner uses
            ``-wheelbase`` to run over the front corner's track.
        profile: Terrain to use instead of generating the scenario's.
        model: A pre-built model of the scenario (saves the discretisation in sweeps).
    """
    if not duration > 0.0:
        raise ParameterError("duration", duration, "> 0 s")
    profile = terrain_for(scenario) if profile is None else profile
    model = CornerModel(scenario.corner, scenario.suspension, scenario.rate_hz) if model is None else model
    n = int(round(duration * scenario.rate_hz))
    position = offset + scenario.speed * np.arange(n + 1) / scenario.rate_hz
    height = profile.height_at(position)
    trajectory = model.simulate(paper_from_height(height))
    return Drive(trajectory=trajectory, position=position[:-1], height=height[:-1],
                 peak_friction=profile.friction_at(position[:-1]))
