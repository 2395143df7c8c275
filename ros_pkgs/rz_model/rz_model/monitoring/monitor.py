"""Per-sample comparison of R_z with its live boundaries, and the alarm levels.

This is what the monitor node runs on each R_z message and what offline
analysis runs over a whole bag: one code path.
"""

from __future__ import annotations

import math
import sys
from collections import deque
from dataclasses import dataclass, field
from operator import mul
from typing import NamedTuple

import numpy as np

from rz_model.levels import Level
from rz_model.monitoring.alarms import BOUNDARIES, AlarmParams, BoundaryAlarm
from rz_model.monitoring.boundaries import BoundaryTable
from rz_model.monitoring.boundaries import margins as margins_of

__all__ = ["MarginMonitor", "MarginRate", "MonitorSample", "WorstCase"]


class MonitorSample(NamedTuple):
    """The monitor's reading of one R_z sample [N] (a named tuple: built at every sample of the live path)."""

    normal_reaction: float
    bearing_capacity: float
    minimum_reaction: float
    steering_limit: float
    peak_friction: float
    margins: tuple[float, float, float]  # bearing, traction, steering
    levels: tuple[Level, Level, Level]
    rates: tuple[float, float, float] = (0.0, 0.0, 0.0)  # the margins' least-squares rates [N/s]


#: Before CPython 3.12 ``sum()`` of floats adds left to right, as :meth:`MarginRate.run` does (from 3.12 it
#: compensates, so the slow loop keeps live and bulk rates equal to the last bit).
_SEQUENTIAL_SUM = sys.version_info < (3, 12)


class MarginRate:
    """The least-squares slope of a margin over its last ``n`` samples [N/s]; 0 until ``n`` have arrived.

    :meth:`step` and :meth:`run` keep the same history, so a series fed in blocks or one at a
    time gives the same rates.
    """

    def __init__(self, n: int, rate_hz: float) -> None:
        self.n = max(2, n)
        k = np.arange(self.n, dtype=float)
        k -= k.mean()
        self.weights = k * rate_hz / float(np.sum(k * k))
        self._weights = self.weights.tolist()
        self.history: deque[float] = deque(maxlen=self.n)

    def step(self, margin: float) -> float:
        """Take one margin [N]; return the slope of the window that ends with it."""
        history = self.history
        history.append(margin)
        if len(history) < self.n:
            return 0.0
        if _SEQUENTIAL_SUM:  # the same additions, in run()'s order, at C speed
            return float(sum(map(mul, self._weights, history)))
        slope = 0.0
        for w, x in zip(self._weights, history, strict=True):  # the order run() sums in (not sum(): from
            slope += w * x  # CPython 3.12 it compensates, and live and bulk rates would differ in the last bit)
        return slope

    def run(self, margins: np.ndarray) -> np.ndarray:
        """The slope at each of a series of margins; the same as :meth:`step` on each."""
        m = np.asarray(margins, dtype=float)
        before = len(self.history)
        full = np.concatenate([np.fromiter(self.history, float, before), m])
        out = np.zeros(m.size)
        if full.size >= self.n:
            count = full.size - self.n + 1  # windows that end at each sample from the n-th on
            slopes = np.zeros(count)
            for k, w in enumerate(self._weights):  # term by term, in step()'s order: the same rounding
                slopes += w * full[k:k + count]
            first = self.n - 1 - before  # the first sample of m whose window is full
            out[max(0, first):] = slopes[max(0, -first):]
        self.history.extend(m[-self.n:].tolist())
        return out

    def reset(self) -> None:
        """Forget the history."""
        self.history.clear()


class MarginMonitor:
    """Boundaries, margins, their rates and alarm levels of one corner, sample by sample.

    Args:
        table: Boundary table of the corner, tire, soil and traction parameters.
        alarm: Alarm thresholds.
        rate_hz: Sample rate of R_z [Hz], which converts debounce times to samples.
        sigma: 1-sigma uncertainty of the R_z estimate [N] (0: the point estimate is taken as exact).
    """

    def __init__(self, table: BoundaryTable, alarm: AlarmParams, rate_hz: float, sigma: float = 0.0) -> None:
        self.table = table
        self.alarm_params = alarm
        self.rate_hz = rate_hz
        self.sigma = sigma
        self.alarms = {b: BoundaryAlarm.for_boundary(b, alarm, table.static_reaction, rate_hz, sigma)
                       for b in BOUNDARIES}
        n = math.ceil(alarm.rate_window * rate_hz)
        self.rates = {b: MarginRate(n, rate_hz) for b in BOUNDARIES}
        self._in_order = tuple((self.rates[b], self.alarms[b]) for b in BOUNDARIES)  # the live path's
        self._z = alarm.z  # the confidence's quantile, once (the live path's)

    def restart(self) -> None:
        """After silence: the alarms restart (a latched ERROR stays) and the rates forget their history."""
        for b in BOUNDARIES:
            self.alarms[b].restart()
            self.rates[b].reset()

    @property
    def levels(self) -> tuple[Level, Level, Level]:
        """Current level of each boundary."""
        return tuple(self.alarms[b].level for b in BOUNDARIES)  # type: ignore[return-value]

    def step(self, normal_reaction: float, peak_friction: float, sigma: float | None = None) -> MonitorSample:
        """Evaluate one sample; ``sigma`` [N] is its own 1-sigma (None: the fixed ``sigma``)."""
        w_s, r_min = self.table.at(normal_reaction, peak_friction)
        steer = self.table.steering
        bearing = w_s - normal_reaction
        buried = self.table.buried_load
        if buried is not None and normal_reaction >= buried:  # eqs 6-9 put the wheel deeper than its radius
            bearing = min(bearing, buried - normal_reaction - 1.0)
        traction, steering = normal_reaction - r_min, normal_reaction - steer
        (rate_b, alarm_b), (rate_t, alarm_t), (rate_s, alarm_s) = self._in_order
        v_b, v_t, v_s = rate_b.step(bearing), rate_t.step(traction), rate_s.step(steering)
        band = None if sigma is None else self._z * sigma
        levels = (alarm_b.step(bearing, v_b, band), alarm_t.step(traction, v_t, band),
                  alarm_s.step(steering, v_s, band))
        return MonitorSample(normal_reaction, w_s, r_min, steer, peak_friction, (bearing, traction, steering), levels,
                             (v_b, v_t, v_s))

    def run(self, normal_reaction: np.ndarray, peak_friction: np.ndarray,
            sigma: np.ndarray | None = None, static_load: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Evaluate a whole series (``sigma``: each sample's own 1-sigma [N]; ``static_load``: R_z,s at each
        sample, None: the table's); returns boundaries, margins, levels."""
        r = np.asarray(normal_reaction, dtype=float)
        mu = np.broadcast_to(np.asarray(peak_friction, dtype=float), r.shape)
        bounds = self.table.boundaries(r, mu, static_load)
        m = margins_of(r, bounds)
        bearing = m.bearing
        if self.table.buried_load is not None:
            bearing = np.where(r >= self.table.buried_load,
                               np.minimum(bearing, self.table.buried_load - r - 1.0), bearing)
        margins = {"bearing": bearing, "traction": m.traction, "steering": m.steering}
        out: dict[str, np.ndarray] = {"bearing_capacity": bounds.bearing_capacity,
                                      "minimum_reaction": bounds.minimum_reaction}
        for b in BOUNDARIES:
            rates = self.rates[b].run(margins[b])
            out[f"{b}_margin"] = margins[b]
            out[f"{b}_rate"] = rates
            band = None if sigma is None else self.alarm_params.z * np.asarray(sigma, dtype=float)
            out[f"{b}_level"] = self.alarms[b].run(margins[b], rates, band)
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
