"""Reading a run: excursions beyond a boundary, estimator error, and alarm detection quality.

Pure numpy over sample series, shared by ``rz analyze``, the benchmarks and the sweeps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Detection", "Excursions", "detection_quality", "excursions", "level_changes", "runs", "significant",
           "warning_leads"]


def runs(mask: np.ndarray) -> np.ndarray:
    """Start and stop indices ``(k, 2)`` of the runs of True in ``mask`` (stop exclusive)."""
    m = np.asarray(mask, dtype=bool)
    edges = np.diff(np.concatenate([[0], m.view(np.int8), [0]]))
    return np.stack([np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)], axis=1)


@dataclass(frozen=True)
class Excursions:
    """Time spent beyond a boundary: total [s], count, and each excursion's duration [s]."""

    time: float
    count: int
    durations: list[float]

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form: totals, max and median duration, and every duration."""
        d = np.asarray(self.durations)
        return {"time_s": self.time, "count": self.count,
                "max_duration_s": float(d.max()) if d.size else 0.0,
                "median_duration_s": float(np.median(d)) if d.size else 0.0,
                "durations_s": [round(x, 6) for x in self.durations]}


def excursions(margin: np.ndarray, dt: float) -> Excursions:
    """Excursions where ``margin`` < 0, for samples ``dt`` seconds apart."""
    r = runs(np.asarray(margin) < 0.0)
    durations = ((r[:, 1] - r[:, 0]) * dt).tolist()
    return Excursions(float(sum(durations)), len(durations), durations)


@dataclass(frozen=True)
class Detection:
    """Alarms against the true crossings of one boundary.

    Attributes:
        true_crossings: True excursions at least ``min_duration`` long.
        detected: Of those, how many an alarm overlapped.
        alarms: Alarm episodes (runs of the alarm level).
        false_alarms: Alarm episodes that overlap no true excursion (of any length).
        recall: detected / true_crossings (1 when there is none).
        precision: (alarms - false_alarms) / alarms (1 when there is none).
        delays: Delay from each detected crossing's start to the alarm's start [s].
    """

    true_crossings: int
    detected: int
    alarms: int
    false_alarms: int
    recall: float
    precision: float
    delays: list[float]

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form with median and 95th-percentile delays."""
        d = np.asarray(self.delays)
        return {"true_crossings": self.true_crossings, "detected": self.detected, "alarms": self.alarms,
                "false_alarms": self.false_alarms, "recall": self.recall, "precision": self.precision,
                "delay_median_s": float(np.median(d)) if d.size else None,
                "delay_p95_s": float(np.quantile(d, 0.95)) if d.size else None}


def significant(true_margin: np.ndarray, dt: float, min_duration: float, min_depth: float = 0.0) -> np.ndarray:
    """The true excursions (runs of margin < 0) that hold margin < -``min_depth`` for ``min_duration`` on end."""
    m = np.asarray(true_margin)
    truth = runs(m < 0.0)
    deep = runs(m < -min_depth)
    deep = deep[(deep[:, 1] - deep[:, 0]) * dt >= min_duration]
    if not deep.size:
        return truth[:0]
    at = np.searchsorted(truth[:, 0], deep[:, 0], side="right") - 1  # the excursion holding each deep run
    out: np.ndarray = truth[np.unique(at)]
    return out


def detection_quality(true_margin: np.ndarray, alarmed: np.ndarray, dt: float,
                      min_duration: float = 0.02, min_depth: float = 0.0, tolerance: float = 0.0) -> Detection:
    """Compare alarm episodes with the true boundary crossings of the same samples.

    Args:
        true_margin: The margin computed from the true R_z (negative = crossed).
        alarmed: True where the alarm for this boundary is at ERROR.
        dt: Sample interval [s].
        min_duration: True crossings shallower than ``min_depth`` [N] for this long are not
            required to be caught (a grey zone: neither a miss nor, if alarmed, false).
        min_depth: See ``min_duration``.
        tolerance: An alarm episode is true if the truth crossed at any depth within it +- this [s].
    """
    truth = runs(np.asarray(true_margin) < 0.0)
    alarm = runs(np.asarray(alarmed, dtype=bool))
    long_enough = significant(true_margin, dt, min_duration, min_depth)
    pad = round(tolerance / dt)
    delays = []
    for start, stop in long_enough:
        hits = alarm[(alarm[:, 1] > start) & (alarm[:, 0] < stop + round(0.1 / dt))]
        if hits.size:
            delays.append(max(0.0, (hits[0, 0] - start) * dt))
    false_alarms = sum(1 for a, b in alarm if not ((truth[:, 1] > a - pad) & (truth[:, 0] < b + pad)).any())
    n_true, n_alarm = len(long_enough), len(alarm)
    return Detection(n_true, len(delays), n_alarm, false_alarms,
                     len(delays) / n_true if n_true else 1.0,
                     (n_alarm - false_alarms) / n_alarm if n_alarm else 1.0, delays)


def warning_leads(crossings: np.ndarray, warned: np.ndarray, dt: float) -> list[float]:
    """For each crossing (start, stop): how long before its start the warning then on had begun [s].

    0 when no warning was on at the crossing's start (a late or missing warning gives no lead).
    """
    w = np.asarray(warned, dtype=bool)
    episodes = runs(w)
    leads = []
    for start, _ in np.asarray(crossings).reshape(-1, 2).tolist():
        on = episodes[(episodes[:, 0] <= start) & (episodes[:, 1] > start)]
        leads.append(float((start - on[0, 0]) * dt) if on.size else 0.0)
    return leads


def level_changes(levels: np.ndarray) -> int:
    """How many times a level series changes value."""
    lv = np.asarray(levels)
    return int(np.count_nonzero(lv[1:] != lv[:-1]))
