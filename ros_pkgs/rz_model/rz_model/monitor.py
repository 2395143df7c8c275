"""Per-sample comparison of R_z with its live boundaries, and the alarm levels.

This is what the monitor node runs on each R_z message and what offline
analysis runs over a whole bag: one code path.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rz_model.alarms import BOUNDARIES, AlarmParams, BoundaryAlarm, Level
from rz_model.boundaries import BoundaryTable
from rz_model.boundaries import margins as margins_of

__all__ = ["MarginMonitor", "MonitorSample", "WorstCase"]


@dataclass(frozen=True)
class MonitorSample:
    """The monitor's reading of one R_z sample [N]."""

    normal_reaction: float
    bearing_capacity: float
    minimum_reaction: float
    steering_limit: float
    peak_friction: float
    margins: tuple[float, float, float]  # bearing, traction, steering
    levels: tuple[Level, Level, Level]


class MarginMonitor:
    """Boundaries, margins and alarm levels of one corner, sample by sample.

    Args:
        table: Boundary table of the corner, tire, soil and traction parameters.
        alarm: Alarm thresholds.
        rate_hz: Sample rate of R_z [Hz], which converts debounce times to samples.
    """

    def __init__(self, table: BoundaryTable, alarm: AlarmParams, rate_hz: float) -> None:
        self.table = table
        self.alarm_params = alarm
        self.rate_hz = rate_hz
        self.alarms = {b: BoundaryAlarm.for_boundary(b, alarm, table.static_reaction, rate_hz) for b in BOUNDARIES}

    @property
    def levels(self) -> tuple[Level, Level, Level]:
        """Current level of each boundary."""
        return tuple(self.alarms[b].level for b in BOUNDARIES)  # type: ignore[return-value]

    def step(self, normal_reaction: float, peak_friction: float) -> MonitorSample:
        """Evaluate one sample."""
        w_s, r_min = self.table.at(normal_reaction, peak_friction)
        steer = self.table.steering
        bearing = w_s - normal_reaction
        buried = self.table.buried_load
        if buried is not None and normal_reaction >= buried:  # eqs 6-9 put the wheel deeper than its radius
            bearing = min(bearing, buried - normal_reaction - 1.0)
        margins = (bearing, normal_reaction - r_min, normal_reaction - steer)
        levels = tuple(self.alarms[b].update(m) for b, m in zip(BOUNDARIES, margins, strict=True))
        return MonitorSample(normal_reaction, w_s, r_min, steer, peak_friction, margins, levels)  # type: ignore[arg-type]

    def run(self, normal_reaction: np.ndarray, peak_friction: np.ndarray) -> dict[str, np.ndarray]:
        """Evaluate a whole series; returns arrays of boundaries, margins and levels."""
        r = np.asarray(normal_reaction, dtype=float)
        mu = np.broadcast_to(np.asarray(peak_friction, dtype=float), r.shape)
        bounds = self.table.boundaries(r, mu)
        m = margins_of(r, bounds)
        bearing = m.bearing
        if self.table.buried_load is not None:
            bearing = np.where(r >= self.table.buried_load,
                               np.minimum(bearing, self.table.buried_load - r - 1.0), bearing)
        margins = {"bearing": bearing, "traction": m.traction, "steering": m.steering}
        out: dict[str, np.ndarray] = {"bearing_capacity": bounds.bearing_capacity,
                                      "minimum_reaction": bounds.minimum_reaction}
        for b in BOUNDARIES:
            out[f"{b}_margin"] = margins[b]
            out[f"{b}_level"] = self.alarms[b].run(margins[b])
        return out


@dataclass
class WorstCase:
    """The worst (smallest) margins over a publishing window, with the boundaries at those samples."""

    margins: list[float] = field(default_factory=lambda: [np.inf, np.inf, np.inf])
    limits: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    count: int = 0

    def add(self, sample: MonitorSample) -> None:
        """Fold one sample in."""
        limits = (sample.bearing_capacity, sample.minimum_reaction, sample.steering_limit)
        for i, m in enumerate(sample.margins):
            if m < self.margins[i]:
                self.margins[i] = m
                self.limits[i] = limits[i]
        self.count += 1

    def take(self) -> tuple[list[float], list[float]]:
        """Return (margins, limits) of the window and start a new one."""
        out = (self.margins, self.limits)
        self.margins, self.limits, self.count = [np.inf, np.inf, np.inf], [0.0, 0.0, 0.0], 0
        return out
