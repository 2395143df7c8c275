"""What a recorded drive says: samples, losses, estimator error, time beyond each boundary, alarms."""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from rz_bag.series import DiagnosticEvent, Series
from rz_model.levels import Level
from rz_model.monitoring.alarms import BOUNDARIES, AlarmParams
from rz_model.physics.coupling import static_normal_reaction
from rz_model.physics.scenario import Scenario
from rz_model.pipelines.monitor_pipeline import MonitorPipeline

__all__ = ["CornerSummary", "DriveSummary", "dropped_from_stamps", "summarise"]


def dropped_from_stamps(stamps_ns: np.ndarray) -> int:
    """Messages missing from a topic published on a fixed stamp grid (the sequence gaps).

    Publishers stamp sample k at ``t0 + k * period``, so a stamp step of n
    periods means n - 1 messages were lost.  The period is the most common step.
    """
    if stamps_ns.size < 3:
        return 0
    steps = np.diff(np.sort(stamps_ns))
    steps = steps[steps > 0]
    if steps.size == 0:
        return 0
    values, counts = np.unique(steps, return_counts=True)
    period = values[np.argmax(counts)]
    return int(np.sum(np.maximum(np.rint(steps / period).astype(np.int64) - 1, 0)))


@dataclass
class CornerSummary:
    """One corner's figures."""

    corner: str
    samples: int
    error_rms: float
    error_peak: float
    static_reaction: float
    time_beyond: dict[str, float]
    alarm_transitions: Counter[int] = field(default_factory=Counter)


@dataclass
class DriveSummary:
    """The whole drive's figures."""

    corners: list[CornerSummary]
    dropped: dict[str, int]
    counts: dict[str, int]

    def lines(self) -> list[str]:
        """The summary as printable lines."""
        out = []
        for c in self.corners:
            pct = 100.0 / c.static_reaction
            beyond = ", ".join(f"{k} {v:.3f} s" for k, v in c.time_beyond.items())
            alarms = ", ".join(f"{Level(k).name} {v}" for k, v in sorted(c.alarm_transitions.items())) or "none"
            if math.isfinite(c.error_rms):
                out.append(f"  {c.corner}: {c.samples} samples; R_z error vs ground truth RMS {c.error_rms:.1f} N "
                           f"({c.error_rms * pct:.2f} % of R_z,s), peak {c.error_peak:.1f} N "
                           f"({c.error_peak * pct:.2f} %)")
            else:  # nothing to compare: no estimate (the observer refused every sample) or no ground truth
                out.append(f"  {c.corner}: {c.samples} samples; no R_z estimate matched to ground truth: "
                           "see the observer's log and its travel input status")
            out.append(f"      time beyond: {beyond}; alarm transitions: {alarms}")
        lost = {t: n for t, n in self.dropped.items() if n}
        out.append("  dropped (stamp gaps): " + (", ".join(f"{t} {n}" for t, n in sorted(lost.items())) or "none"))
        return out


def _sample_step(stamps_ns: np.ndarray, dt: float) -> int:
    """How many plant samples apart a topic's messages are (its most common stamp step / dt)."""
    steps = np.diff(np.sort(stamps_ns))
    steps = steps[steps > 0]
    if steps.size == 0:
        return 1
    values, counts = np.unique(steps, return_counts=True)
    return max(1, round(float(values[np.argmax(counts)]) * 1e-9 / dt))


def _match(est: Series, truth: Series) -> tuple[np.ndarray, np.ndarray]:
    _, i, j = np.intersect1d(est.stamps_ns, truth.stamps_ns, assume_unique=False, return_indices=True)
    return est.values[i, 0], truth.values[j, 0]


def summarise(series: dict[str, Series], events: list[DiagnosticEvent], scenario: Scenario,
              corners: list[str], expected_samples: int | None = None) -> DriveSummary:
    """Figures of a recorded drive, recomputing the boundaries with the library from the recorded R_z and mu_px.

    With ``expected_samples`` (the drive's length), sample-rate topics that end short
    also count the missing tail as dropped, which stamp gaps alone cannot show.
    """
    r_zs = static_normal_reaction(scenario.corner)
    dt = 1.0 / scenario.rate_hz
    out = []
    for corner in corners:
        est = series.get(f"/{corner}/normal_reaction")
        truth = series.get(f"/{corner}/ground_truth/normal_reaction")
        travel = series.get(f"/{corner}/suspension/travel")
        friction = series.get(f"/{corner}/peak_friction")
        rms = peak = float("nan")
        beyond = dict.fromkeys(BOUNDARIES, 0.0)
        if est is not None and truth is not None and est.count:
            e, t = _match(est, truth)
            err = e - t
            rms, peak = float(np.sqrt(np.mean(err**2))), float(np.max(np.abs(err)))
            # The monitor's own pipeline: the latest usable window minimum of mu_px, as live.
            run = MonitorPipeline(scenario, AlarmParams(), scenario.rate_hz).run(
                est.stamps_ns, est.values[:, 0], *((friction.stamps_ns, friction.values[:, 0])
                                                   if friction is not None and friction.count else (None, None)))
            beyond = {b: float(np.sum(run[f"{b}_margin"] < 0) * dt) for b in BOUNDARIES}
        transitions: Counter[int] = Counter()
        last: dict[str, int] = {}
        for ev in events:
            if ev.hardware_id != corner:
                continue
            if last.get(ev.name) != ev.level:
                transitions[ev.level] += 1
                last[ev.name] = ev.level
        out.append(CornerSummary(corner, travel.count if travel else 0, rms, peak, r_zs, beyond, transitions))
    dropped = {t: dropped_from_stamps(s.stamps_ns) for t, s in series.items()}
    if expected_samples is not None:
        for topic in [f"/{c}/{t}" for c in corners for t in ("suspension/travel", "ground_truth/normal_reaction")]:
            count = series[topic].count if topic in series else 0
            # A travel sensor slower than the plant (sensor.rate_hz) publishes every n-th sample.
            every = _sample_step(series[topic].stamps_ns, dt) if topic in series else 1
            dropped[topic] = max(dropped.get(topic, 0), expected_samples // every - count)
    counts = {t: s.count for t, s in series.items()}
    return DriveSummary(out, dropped, counts)
