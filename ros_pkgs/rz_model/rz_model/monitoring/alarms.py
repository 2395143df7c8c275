"""Margin alarms: levels per boundary with confidence, look-ahead, hysteresis, delays and a latch.

Levels follow ``diagnostic_msgs/DiagnosticStatus``: OK, WARN, ERROR and STALE
(0-3).  For each boundary the margin m is the signed distance to it [N]
(:class:`~rz_model.monitoring.boundaries.Margins`) and dm/dt its rate [N/s].  With sigma the
1-sigma uncertainty of the estimated R_z and z the one-sided normal quantile of
``alarm.confidence``:

* ERROR when m < -z sigma: the boundary is crossed, with confidence;
Sigma is either one fixed value or given with each sample (the observer's per-sample 1-sigma).

* WARN when m < max(warn margin, z sigma) (near the boundary, or within the estimate's
  uncertainty of it), or when m + dm/dt T < 0 with T = ``alarm.lead_time`` (a crossing is
  expected within T);
* OK otherwise.

A level is raised only after the higher candidate has held for ``raise_debounce``
seconds (the on-delay), and lowered only after the lower candidate has held for
``clear_hold`` seconds (the off-delay) and the level has been on for ``min_on_time``;
leaving a level also needs the margin to clear its threshold by ``hysteresis`` (the
deadband).  With ``latch`` an ERROR stays until :meth:`BoundaryAlarm.release`.
STALE is decided by the caller (no input).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from statistics import NormalDist
from typing import ClassVar

import numpy as np

from rz_model.errors import ParameterError
from rz_model.levels import Level
from rz_model.parameters.params import ValidatedParams, ranged

__all__ = ["BOUNDARIES", "AlarmParams", "BoundaryAlarm", "describe"]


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


def describe(boundary: str, level: Level, lead_time: float | None = None) -> str:
    """The status message naming the boundary and its state.

    ``lead_time`` [s], given with a WARN that the margin's rate raised, adds "crossing expected within T".
    """
    text = _MESSAGES[(boundary, Level(level))]
    if lead_time is not None and Level(level) is Level.WARN:
        text += f"; crossing expected within {lead_time:.2f} s"
    return text


@dataclass(frozen=True)
class AlarmParams(ValidatedParams):
    """Thresholds, confidence, look-ahead, hysteresis, delays, latch and staleness of the margin alarms.

    The defaults and how they were measured are in docs/diagnostics.md "Alarm policy".
    """

    PREFIX: ClassVar[str] = "alarm"

    bearing_warn_fraction: float = ranged(0.05, 0.0, 1.0, unit="1", doc="WARN below this bearing margin, x R_z,s")
    traction_warn_fraction: float = ranged(0.05, 0.0, 1.0, unit="1", doc="WARN below this traction margin, x R_z,s")
    steering_warn_fraction: float = ranged(0.05, 0.0, 1.0, unit="1", doc="WARN below this steering margin, x R_z,s")
    hysteresis_fraction: float = ranged(0.01, 0.0, 0.5, unit="1", doc="margin to clear a threshold by, x R_z,s")
    raise_debounce: float = ranged(0.003, 0.0, 1.0, unit="s", doc="on-delay: time a higher level must hold before "
                                   "it is raised")
    clear_hold: float = ranged(2.0, 0.0, 60.0, unit="s", doc="off-delay: time a lower level must hold before it is "
                               "lowered")
    min_on_time: float = ranged(0.5, 0.0, 60.0, unit="s", doc="a raised level stays at least this long")
    stale_timeout: float = ranged(0.2, 0.01, 10.0, unit="s", doc="no input for this long -> STALE")
    confidence: float = ranged(0.9, 0.5, 0.999999, unit="1", doc="one-sided confidence that an ERROR boundary is "
                               "crossed: ERROR below -z sigma, z its normal quantile")
    reaction_sigma: float = ranged(0.0, 0.0, 1e6, unit="N", doc="1-sigma uncertainty of the R_z estimate; 0 = the "
                                   "kalman filter's steady-state sigma (estimator.*) with the model-error allowance")
    model_error_fraction: float = ranged(0.0175, 0.0, 1.0, unit="1", doc="model-error allowance added in quadrature "
                                         "to the filter's sigma when reaction_sigma is 0, x R_z,s")
    lead_time: float = ranged(0.05, 0.0, 10.0, unit="s", doc="predictive WARN when the margin at its current rate "
                              "crosses within this time; 0 = off")
    rate_window: float = ranged(0.02, 0.0, 1.0, unit="s", doc="least-squares window of the margin rate")
    latch: bool = False  # an ERROR stays until the reset service (~/reset_alarms) is called

    def cross_check(self) -> None:
        """Refuse a ``latch`` that is not a boolean."""
        if not isinstance(self.latch, bool):
            raise ParameterError("alarm.latch", self.latch, "true or false")

    @property
    def z(self) -> float:
        """The one-sided normal quantile of ``confidence``."""
        return NormalDist().inv_cdf(self.confidence)

    def warn_margin(self, boundary: str, static_reaction: float) -> float:
        """WARN threshold of ``boundary`` [N]."""
        fraction: float = getattr(self, f"{boundary}_warn_fraction")
        return fraction * static_reaction


_LEVELS = tuple(sorted(Level))  # indexed by value


class BoundaryAlarm:
    """The level of one boundary, updated sample by sample.

    Args:
        warn_margin: Margin below which the level is WARN [N].
        hysteresis: Extra margin needed to leave a level [N] (the deadband).
        raise_samples: Consecutive samples a higher candidate must hold (the on-delay).
        clear_samples: Consecutive samples a lower candidate must hold (the off-delay).
        error_margin: z sigma [N]: ERROR below -error_margin, WARN at least up to +error_margin.
        lead_time: Predictive WARN when margin + rate x lead_time < 0 [s]; 0 = off.
        min_on_samples: Samples a level stays on at least once entered.
        latch: An ERROR stays until :meth:`release`.
    """

    def __init__(self, warn_margin: float, hysteresis: float, raise_samples: int, clear_samples: int,
                 error_margin: float = 0.0, lead_time: float = 0.0, min_on_samples: int = 0,
                 latch: bool = False) -> None:
        self.base_warn_margin = warn_margin
        self.error_margin = error_margin
        self.warn_margin = max(warn_margin, error_margin)
        self.hysteresis = hysteresis
        self.raise_samples = max(1, raise_samples)
        self.clear_samples = max(1, clear_samples)
        self.lead_time = lead_time
        self.min_on_samples = max(0, min_on_samples)
        self.latch = latch
        self.level = Level.OK
        self.predicting = False  # the last candidate was WARN only because of the look-ahead
        self._up = 0
        self._down = 0
        self._on = 0
        self._latched = False

    @classmethod
    def for_boundary(cls, boundary: str, params: AlarmParams, static_reaction: float, rate_hz: float,
                     sigma: float = 0.0) -> BoundaryAlarm:
        """The alarm of ``boundary`` with thresholds scaled by R_z,s, delays in samples at ``rate_hz`` and the
        confidence band z ``sigma`` [N]."""
        return cls(params.warn_margin(boundary, static_reaction), params.hysteresis_fraction * static_reaction,
                   math.ceil(params.raise_debounce * rate_hz), math.ceil(params.clear_hold * rate_hz),
                   params.z * sigma if sigma > 0.0 else 0.0, params.lead_time,
                   math.ceil(params.min_on_time * rate_hz), params.latch)

    def _enter(self, level: Level) -> None:
        self.level = level
        self._up = self._down = self._on = 0
        self._latched = self.latch and level is Level.ERROR

    def set_error_margin(self, error_margin: float) -> None:
        """The confidence band z sigma [N] from this sample on (a per-sample sigma)."""
        self.error_margin = error_margin
        self.warn_margin = max(self.base_warn_margin, error_margin)

    def step(self, margin: float, rate: float = 0.0, error_margin: float | None = None) -> Level:
        """Feed one sample's margin [N] and its rate [N/s] (and its z sigma [N], if per sample); return the level."""
        self._steps((margin,), (rate,), None if error_margin is None else (error_margin,))
        return self.level

    def quiet(self, margins: np.ndarray, rates: np.ndarray, error_margins: np.ndarray | None = None) -> np.ndarray:
        """Where the candidate is OK whatever the current level: clear of every threshold and of the look-ahead."""
        warn = self.warn_margin if error_margins is None else np.maximum(self.base_warn_margin, error_margins)
        clear = warn + self.hysteresis
        out: np.ndarray = (margins >= clear) & (margins + np.minimum(rates, 0.0) * self.lead_time >= self.hysteresis)
        return out

    def run(self, margins: np.ndarray, rates: np.ndarray | None = None,
            error_margins: np.ndarray | None = None) -> np.ndarray:
        """Levels after each of a series of margins (and rates, and per-sample z sigma); the same as calling
        :meth:`step` on each.

        Samples where the candidate is OK whatever the level (:meth:`quiet`) can only hold OK
        or count down towards it, so such stretches are filled in one step; only the samples
        near a threshold go through :meth:`step`.
        """
        m = np.asarray(margins, dtype=float)
        v = np.zeros_like(m) if rates is None else np.asarray(rates, dtype=float)
        levels = np.empty(m.size, dtype=np.int8)
        em = None if error_margins is None else np.asarray(error_margins, dtype=float).tolist()
        quiet = self.quiet(m, v, None if error_margins is None else np.asarray(error_margins, dtype=float))
        edges = np.flatnonzero(np.diff(np.concatenate([[False], quiet, [False]]).view(np.int8)))
        starts, stops = edges[0::2], edges[1::2]
        position = 0
        for start, stop in [*zip(starts.tolist(), stops.tolist(), strict=True), (m.size, m.size)]:
            if position < start:  # near a threshold: sample by sample
                levels[position:start] = self._steps(m[position:start].tolist(), v[position:start].tolist(),
                                                     None if em is None else em[position:start])
            if start < stop:
                self._quiet(levels, start, stop)
            position = stop
        if em:  # the band of the last sample holds on, as after step()
            self.set_error_margin(em[-1])
        return levels

    def _steps(self, margins: Sequence[float], rates: Sequence[float], bands: Sequence[float] | None) -> list[int]:
        """The levels after each sample, one at a time: the candidate level from the margin (with the
        hysteresis, the band z sigma, and the look-ahead on the rate), then the on- and off-delays, the
        minimum on-time and the latch. The one implementation of :meth:`step` and of :meth:`run`'s samples
        near a threshold (most of a bulk run's time), on local plain floats and ints."""
        base, error_margin, warn_margin = self.base_warn_margin, self.error_margin, self.warn_margin
        h, lead, latch = self.hysteresis, self.lead_time, self.latch
        raise_samples, clear_samples, min_on = self.raise_samples, self.clear_samples, self.min_on_samples
        level, up, down, on, latched = int(self.level), self._up, self._down, self._on, self._latched
        predicting = self.predicting
        out = []
        for i, margin in enumerate(margins):
            if bands is not None:
                error_margin = bands[i]
                warn_margin = error_margin if error_margin > base else base  # max(base, error_margin)
            predicting = False
            if margin < -error_margin or (level == 2 and margin < h - error_margin):
                candidate = 2
            else:
                held = level >= 1
                rate = rates[i]
                if margin < warn_margin or (held and margin < warn_margin + h):
                    candidate = 1
                elif rate < 0.0 and margin + rate * lead < (h if held else 0.0):
                    predicting = True
                    candidate = 1
                else:
                    candidate = 0
            on += 1
            if candidate > level:
                up += 1
                down = 0
                if up >= raise_samples:
                    level, up, down, on, latched = candidate, 0, 0, 0, latch and candidate == 2
            elif candidate < level:
                down += 1
                up = 0
                if down >= clear_samples and on >= min_on and not latched:
                    level, up, down, on, latched = candidate, 0, 0, 0, latch and candidate == 2
            else:
                up = down = 0
            out.append(level)
        self.error_margin, self.warn_margin = error_margin, warn_margin
        self.level, self._up, self._down, self._on, self._latched = _LEVELS[level], up, down, on, latched
        self.predicting = predicting
        return out

    def _quiet(self, levels: np.ndarray, start: int, stop: int) -> None:
        """A stretch where the candidate is OK throughout."""
        n = stop - start
        self.predicting = False
        self._up = 0
        if self.level is Level.OK:
            levels[start:stop] = Level.OK
            self._down = 0
            self._on += n
            return
        # the first sample of the stretch at which both delays are met
        wait = max(self.clear_samples - self._down - 1, self.min_on_samples - self._on - 1, 0)
        if self._latched or wait >= n:
            levels[start:stop] = self.level
            self._down += n
            self._on += n
            return
        levels[start:start + wait] = self.level
        levels[start + wait:stop] = Level.OK
        self._enter(Level.OK)
        self._on = n - wait - 1

    def release(self) -> bool:
        """Reset a latched ERROR: it may now clear as usual. Returns whether one was latched."""
        was, self._latched = self._latched, False
        return was

    def restart(self) -> None:
        """After silence: back to OK with no pending change, except that a latched ERROR stays latched."""
        if self._latched:
            self._up = self._down = 0  # the off-delay counts afresh; the time on is kept
            return
        self.reset()

    def reset(self) -> None:
        """Back to OK with no pending change (a latch released too)."""
        self._enter(Level.OK)
        self.predicting = False
