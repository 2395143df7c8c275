"""A corner driven over its terrain at constant speed for a given time: the batch path, without ROS.

It runs the same :class:`~rz_model.physics.stream.CornerStream` as the live simulator, the one
place that turns a terrain profile into a ground history for the dynamics, in one block;
so a batch drive and a live one drive the corner the same way.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rz_model.errors import ParameterError
from rz_model.physics.dynamics import CornerModel, Trajectory
from rz_model.physics.plant import PlantParams
from rz_model.physics.scenario import Scenario, terrain_for
from rz_model.physics.stream import CornerStream
from rz_model.physics.terrain import TerrainProfile

__all__ = ["Drive", "drive"]


@dataclass(frozen=True)
class Drive:
    """A simulated run: the trajectory, and the terrain under the tire at each sample."""

    trajectory: Trajectory
    position: np.ndarray
    height: np.ndarray
    peak_friction: np.ndarray


def drive(scenario: Scenario, duration: float, offset: float = 0.0, profile: TerrainProfile | None = None,
          model: CornerModel | None = None, plant: PlantParams | None = None) -> Drive:
    """Simulate ``duration`` seconds of the scenario's corner.

    Args:
        scenario: Corner, control, soil and terrain.
        duration: Simulated time [s].
        offset: Track position of the tire at t = 0 [m]; a rear corner uses
            ``-wheelbase`` to run over the front corner's track.
        profile: Terrain to use instead of generating the scenario's.
        model: A pre-built model of the scenario (saves the discretisation in sweeps).
        plant: The simulated plant's departures from ``scenario.corner``
            (:class:`~rz_model.physics.plant.PlantParams`: mass, stiffness and damping mismatch, an
            asymmetric damper, bump stops); the observer keeps the scenario's nominal values.
            Ignored when ``model`` is given (build it with the plant).
    """
    if not duration > 0.0:
        raise ParameterError("duration", duration, "> 0 s")
    profile = terrain_for(scenario) if profile is None else profile
    stream = CornerStream(scenario, profile, offset, model=model, plant=plant)
    n = round(duration * scenario.rate_hz)
    block = stream.next_block(n)
    position = offset + scenario.speed * np.arange(n) / scenario.rate_hz
    return Drive(trajectory=block.trajectory, position=position, height=block.height,
                 peak_friction=block.peak_friction)
