"""One simulated corner's samples, one at a time, as the simulator publishes them (no rclpy).

The corner is simulated a block at a time (:data:`BLOCK` samples) and handed out sample by
sample, so that serializing a whole block never stalls the 1 kHz stream. For each sample it
gives what every stream carries: the travel reading (None where a slower sensor takes no
sample), the damper force, the true R_z, the peak-friction window the sample closes, the
ground-truth state at its own rate, and the accelerometer's reading. Heights and rates follow
REP 103 (z up): the paper's downward displacements are negated here.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rz_model.parameters.conventions import height_from_paper
from rz_model.physics.accelerometer import Accelerometer
from rz_model.physics.dynamics import Trajectory
from rz_model.physics.sensor import TravelSensor
from rz_model.physics.stream import CornerStream

__all__ = ["BLOCK", "CornerSample", "CornerSamples"]

BLOCK = 250  # samples simulated at a time: small enough not to stall the 1 kHz stream

State = tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]


class CornerSample(NamedTuple):
    """Everything one sample of one corner publishes."""

    reading: float | None  # measured L [m], None where the sensor takes no sample
    effort: float | None  # applied F_sd [N], None when passive
    truth: float  # true R_z [N]
    friction: tuple[float, float, float] | None  # (min, mean, max) mu_px of the window this sample closes
    state: State | None  # (heights, rates, accelerations) of the sprung mass, the unsprung mass and the ground
    accel: float | None  # the unsprung accelerometer's f_z [m/s^2], None without one
    body_accel: float | None = None  # the body accelerometer's f_z [m/s^2], None without one


class _Block(NamedTuple):
    first: int
    length: int
    trajectory: Trajectory
    height: np.ndarray
    measured: list[float | None]
    truth: list[float]
    effort: list[float] | list[None]
    friction: list[float]
    accel: list[float] | None
    body_accel: list[float] | None


class CornerSamples:
    """The samples of one corner's drive, in order.

    Args:
        stream: The corner's simulation, block by block.
        sensor: The travel sensor that reads it.
        accelerometer: The unsprung-mass accelerometer, or None.
        body_accelerometer: The body (sprung-side) accelerometer, or None.
        with_effort: Whether the suspension applies a force the driver reports (semi-active, active).
        state_every: Samples between ground-truth states.
        friction_every: Samples per peak-friction window.
    """

    def __init__(self, stream: CornerStream, sensor: TravelSensor, accelerometer: Accelerometer | None,
                 with_effort: bool, state_every: int, friction_every: int,
                 body_accelerometer: Accelerometer | None = None) -> None:
        self.stream, self.sensor, self.accelerometer = stream, sensor, accelerometer
        self.body_accelerometer = body_accelerometer
        self.with_effort, self.state_every, self.friction_every = with_effort, state_every, friction_every
        self._window: list[float] = []
        # The first block now: its simulation loads what it needs (scipy.linalg) before any sample is due.
        self._block = self._simulate()
        self._index = 0
        self._next: _Block | None = None  # the block after, simulated ahead (prefetch)

    @property
    def remaining(self) -> int:
        """Samples left in the current block (0: the next sample needs the next block)."""
        return self._block.length - self._index

    @property
    def prefetched(self) -> bool:
        """Whether the next block is already simulated."""
        return self._next is not None

    def prefetch(self) -> None:
        """Simulate the next block now, ahead of the sample that needs it (the same blocks, so the same samples).

        A simulator of several corners calls it for one corner per wake-up, so that their blocks, which
        fall due at the same sample, are not all simulated in the wake-up that publishes it.
        """
        if self._next is None:
            self._next = self._simulate()

    def next(self, k: int) -> CornerSample:
        """Sample ``k``, which must be the one after the last."""
        if self._index >= self._block.length:
            self._block, self._index = self._next or self._simulate(), 0
            self._next = None
        b, i = self._block, self._index
        if b.first + i != k:
            raise ValueError(f"sample {k} asked for, sample {b.first + i} is next: samples go in order")
        self._index += 1
        self._window.append(b.friction[i])
        friction = None
        if (k + 1) % self.friction_every == 0:
            w, self._window = self._window, []
            friction = (min(w), sum(w) / len(w), max(w))
        state: State | None = None
        if k % self.state_every == 0:
            up, t = height_from_paper, b.trajectory
            state = ((up(float(t.z_s[i])), up(float(t.z_u[i])), float(b.height[i])),
                     (up(float(t.v_s[i])), up(float(t.v_u[i])), up(float(t.zg_dot[i]))),
                     (up(float(t.a_s[i])), up(float(t.a_u[i])), 0.0))
        return CornerSample(b.measured[i], b.effort[i], b.truth[i], friction, state,
                            None if b.accel is None else b.accel[i],
                            None if b.body_accel is None else b.body_accel[i])

    def _simulate(self) -> _Block:
        block = self.stream.next_block(BLOCK)
        traj = block.trajectory
        # The sensor's samples only (every plant sample unless sensor.rate_hz is slower), at their own times.
        read_at, readings = self.sensor.run(traj.travel, block.first_index)
        measured: list[float | None] = [None] * traj.travel.size
        for j, value in zip(read_at.tolist(), readings.tolist(), strict=True):
            measured[j] = value
        truth = traj.normal_reaction.tolist()
        effort = traj.damper_force.tolist() if self.with_effort else [None] * len(truth)
        accel = self.accelerometer.measure(traj.a_u).tolist() if self.accelerometer is not None else None
        body = self.body_accelerometer.measure(traj.a_s).tolist() if self.body_accelerometer is not None else None
        return _Block(block.first_index, len(truth), traj, block.height, measured, truth, effort,
                      block.peak_friction.tolist(), accel, body)
