"""Margin alarms: levels per boundary with thresholds, hysteresis and debounce.

Levels follow ``diagnostic_msgs/DiagnosticStatus``: OK, WARN, ERROR and STALE
(0-3).  For each boundary the margin m is the signed distance to it [N]
(:class:`~rz_model.boundaries.Margins`):

* ERROR when m < 0 (the boundary is crossed);
* WARN when m < the warning margin;
* OK otherwise.

A level is raised only after the higher candidate has held for
``raise_debounce`` seconds, and lowered only after the lower candidate has held
for ``clear_hold`` seconds; leaving a level also needs the margin to clear the
threshold by ``hysteresis``.  STALE is decided by the caller (no input).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum
from typing import ClassVar

import numpy as np

from rz_model.params import ValidatedParams, ranged

__all__ = ["BOUNDARIES", "AlarmParams", "BoundaryAlarm", "Level", "describe"]


class Level(IntEnum):
    """Diagnostic level, as in ``diagnostic_msgs/DiagnosticStatus``."""

    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3


BOUNDARIES = ("bearing", "traction", "steering")

_MESSAGES = {
    ("bearing", Level.OK): "bearing capacity margin ok",
    ("bearing", Level.WARN): "bearing capacity margin low",
    ("bearing", Level.ERROR): "bearing capacity exceeded: the wheel sinks",
    ("traction", Level.OK): "traction margin ok",
    ("traction", Level.WARN): "traction margin low",
    ("traction", Level.ERROR): "traction lost: R_z below R_z^min",
    ("steering", Level.OK): "steering margin ok",
    ("steering", Level.WARN): "steering margin low",
    ("steering", Level.ERROR): "steering lost: R_z below 0.2 R_z,s",
}


def describe(boundary: str, level: Level) -> str:
    """The status message naming the boundary and its state."""
    return _MESSAGES[(boundary, Level(level))]


@dataclass(frozen=True)
class AlarmParams(ValidatedParams):
    """Thresholds, hysteresis, debounce and staleness of the margin alarms."""

    PREFIX: ClassVar[str] = "alarm"

    bearing_warn_fraction: float = ranged(0.05, 0.0, 1.0, unit="1", doc="WARN below this bearing margin, x R_z,s")
    traction_warn_fraction: float = ranged(0.05, 0.0, 1.0, unit="1", doc="WARN below this traction margin, x R_z,s")
    steering_warn_fraction: float = ranged(0.05, 0.0, 1.0, unit="1", doc="WARN below this steering margin, x R_z,s")
    hysteresis_fraction: float = ranged(0.01, 0.0, 0.5, unit="1", doc="margin to clear a threshold by, x R_z,s")
    raise_debounce: float = ranged(0.003, 0.0, 1.0, unit="s", doc="time a higher level must hold before it is raised")
    clear_hold: float = ranged(0.1, 0.0, 10.0, unit="s", doc="time a lower level must hold before it is lowered")
    stale_timeout: float = ranged(0.2, 0.01, 10.0, unit="s", doc="no input for this long -> STALE")

    def warn_margin(self, boundary: str, static_reaction: float) -> float:
        """WARN threshold of ``boundary`` [N]."""
        fraction: float = getattr(self, f"{boundary}_warn_fraction")
        return fraction * static_reaction


class BoundaryAlarm:
    """The level of one boundary, updated sample by sample.

    Args:
        warn_margin: Margin below which the level is WARN [N].
        hysteresis: Extra margin needed to leave a level [N].
        raise_samples: Consecutive samples a higher candidate must hold.
        clear_samples: Consecutive samples a lower candidate must hold.
    """

    def __init__(self, warn_margin: float, hysteresis: float, raise_samples: int, clear_samples: int) -> None:
        self.warn_margin = warn_margin
        self.hysteresis = hysteresis
        self.raise_samples = max(1, raise_samples)
        self.clear_samples = max(1, clear_samples)
        self.level = Level.OK
        self._up = 0
        self._down = 0

    @classmethod
    def for_boundary(cls, boundary: str, params: AlarmParams, static_reaction: float, rate_hz: float) -> BoundaryAlarm:
        """The alarm of ``boundary`` with thresholds scaled by R_z,s and debounce in samples at ``rate_hz``."""
        return cls(params.warn_margin(boundary, static_reaction), params.hysteresis_fraction * static_reaction,
                   math.ceil(params.raise_debounce * rate_hz), math.ceil(params.clear_hold * rate_hz))

    def _candidate(self, margin: float) -> Level:
        h = self.hysteresis
        level = self.level
        if margin < 0.0 or (level is Level.ERROR and margin < h):
            return Level.ERROR
        if margin < self.warn_margin or (level >= Level.WARN and margin < self.warn_margin + h):
            return Level.WARN
        return Level.OK

    def update(self, margin: float) -> Level:
        """Feed one sample's margin [N]; return the level after it."""
        candidate = self._candidate(margin)
        if candidate > self.level:
            self._up += 1
            self._down = 0
            if self._up >= self.raise_samples:
                self.level, self._up = candidate, 0
        elif candidate < self.level:
            self._down += 1
            self._up = 0
            if self._down >= self.clear_samples:
                self.level, self._down = candidate, 0
        else:
            self._up = self._down = 0
        return self.level

    def run(self, margins: np.ndarray) -> np.ndarray:
        """Levels after each of a series of margins; the same as calling :meth:`update` on each.

        Samples clear of every threshold (margin >= warn + hysteresis) can only hold OK or count
        down towards it, so such stretches are filled in one step; only the samples near a
        threshold go through :meth:`update`.
        """
        m = np.asarray(margins, dtype=float)
        levels = np.empty(m.size, dtype=np.int8)
        quiet = m >= self.warn_margin + self.hysteresis
        edges = np.flatnonzero(np.diff(np.concatenate([[False], quiet, [False]]).view(np.int8)))
        starts, stops = edges[0::2], edges[1::2]
        position = 0
        for start, stop in zip(starts.tolist(), stops.tolist(), strict=True):
            for k in range(position, start):  # near a threshold: sample by sample
                levels[k] = self.update(float(m[k]))
            self._quiet(levels, start, stop)
            position = stop
        for k in range(position, m.size):
            levels[k] = self.update(float(m[k]))
        return levels

    def _quiet(self, levels: np.ndarray, start: int, stop: int) -> None:
        """A stretch where the candidate is OK throughout."""
        if self.level is Level.OK:
            levels[start:stop] = Level.OK
            self._up = self._down = 0
            return
        self._up = 0
        switch = start + self.clear_samples - self._down - 1  # the sample at which the level drops to OK
        if switch >= stop:
            levels[start:stop] = self.level
            self._down += stop - start
            return
        levels[start:switch] = self.level
        levels[switch:stop] = Level.OK
        self.level, self._down = Level.OK, 0

    def reset(self) -> None:
        """Back to OK with no pending change."""
        self.level = Level.OK
        self._up = self._down = 0
