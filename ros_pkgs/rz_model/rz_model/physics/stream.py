"""A corner simulated block by block, as a live simulator needs it.

The same :class:`~rz_model.physics.dynamics.CornerModel` and terrain as the batch
path; the state and the track position carry over from block to block, so
consecutive blocks equal one long run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rz_model.parameters.conventions import paper_from_height
from rz_model.physics.dynamics import CornerModel, Trajectory
from rz_model.physics.plant import PlantParams
from rz_model.physics.scenario import Scenario
from rz_model.physics.terrain import TerrainProfile

__all__ = ["Block", "CornerStream"]


@dataclass(frozen=True)
class Block:
    """One block of consecutive samples.

    Attributes:
        first_index: Sample index of the first sample since the stream began.
        trajectory: Model outputs at the block's samples (paper coordinates).
        height: Terrain height under the tire [m], REP 103.
        peak_friction: mu_px under the tire.
    """

    first_index: int
    trajectory: Trajectory
    height: np.ndarray
    peak_friction: np.ndarray


class CornerStream:
    """Simulate a scenario's corner in blocks.

    Args:
        scenario: Corner, control and speed.
        profile: The terrain (already enveloped) the tire runs over.
        offset: Track position at the first sample [m]; a rear corner uses ``-wheelbase``.
        model: A pre-built model of the scenario (saves the discretisation in sweeps).
        plant: The true plant's departures from the scenario's corner (ignored with ``model``).
    """

    def __init__(self, scenario: Scenario, profile: TerrainProfile, offset: float = 0.0,
                 model: CornerModel | None = None, plant: PlantParams | None = None) -> None:
        self.scenario = scenario
        self.profile = profile
        self.offset = offset
        self.model = CornerModel(scenario.corner, scenario.suspension, scenario.rate_hz, plant) \
            if model is None else model
        self._next = 0
        self._state: np.ndarray | None = None

    @property
    def samples_done(self) -> int:
        """Samples produced so far."""
        return self._next

    def next_block(self, count: int) -> Block:
        """Simulate the next ``count`` samples."""
        k = self._next + np.arange(count + 1)
        position = self.offset + self.scenario.speed * k / self.scenario.rate_hz
        height = self.profile.height_at(position)
        traj = self.model.simulate(paper_from_height(height), self._state)
        self._state = traj.final_state
        first = self._next
        self._next += count
        return Block(first_index=first, trajectory=traj, height=height[:-1],
                     peak_friction=self.profile.friction_at(position[:-1]))
