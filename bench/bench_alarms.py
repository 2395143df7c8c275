"""Alarm quality against ground truth: confidence, look-ahead and chatter, per boundary and case.

Classes C, D, E and F x passive and active, each drive simulated with the library's own
drive (40 km/h, Norfolk sandy loam, the default corner, 1 kHz, sigma_L 0.05 mm), observed
by the default estimator through :class:`~rz_model.pipelines.observer_pipeline.ObserverPipeline` and
monitored by :class:`~rz_model.pipelines.monitor_pipeline.MonitorPipeline` with the default
``alarm.*`` and each estimate's own 1-sigma (as the live monitor joins it from
``normal_reaction_sigma``). The truth is the same monitor's margins over the true R_z. Per boundary
(bearing, traction, steering) and case, pooled over the seeds:

* recall of significant crossings: true R_z beyond the boundary by >= 1 % of R_z,s for
  >= 20 ms, caught by an ERROR episode overlapping the excursion (or within 0.1 s after it);
* precision of ERROR episodes: true if the true R_z crossed, at any depth, within the
  episode +- 20 ms;
* median detection delay: the ERROR onset after the excursion's start (0 if already on);
* median lead of the warning: how long before a significant excursion began the level had
  been at WARN or above (0 if it was OK then);
* level changes per status per minute.

Seeds: terrain seed s, sensor seed 1000 + s, for s in :data:`EVALUATION_SEEDS`. The alarm
defaults were chosen on :data:`TRAINING_SEEDS` (``--seeds 11,12``), which are not evaluated.
A precision-recall curve over ``alarm.confidence`` (the other parameters at their defaults)
is written as a PNG when matplotlib is installed.

Usage: ``python -m bench.bench_alarms [--quick] [--duration S] [--seeds 101,102] [--png FILE]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from bench.common import fmt, verdict
from rz_model.estimation.input_guard import InputLimits
from rz_model.estimation.observer import EstimatorParams
from rz_model.levels import Level
from rz_model.monitoring.alarms import BOUNDARIES, AlarmParams
from rz_model.parameters.params import CornerParams, SuspensionParams
from rz_model.physics.coupling import static_normal_reaction
from rz_model.physics.drive import drive
from rz_model.physics.scenario import Scenario, terrain_for
from rz_model.physics.sensor import SensorParams, TravelSensor
from rz_model.physics.terrain import TerrainParams
from rz_model.pipelines.monitor_pipeline import MonitorPipeline
from rz_model.pipelines.observer_pipeline import ObserverPipeline, grid_stamps
from rz_model.reference.metrics import detection_quality, level_changes, significant, warning_leads

__all__ = ["CONFIDENCES", "EVALUATION_SEEDS", "TARGETS", "TRAINING_SEEDS", "run"]

EVALUATION_SEEDS = (101, 102, 103)
TRAINING_SEEDS = (11, 12)
CLASSES = ("C", "D", "E", "F")
MODES = ("passive", "active")
CONFIDENCES = (0.5, 0.7, 0.8, 0.9, 0.95, 0.99, 0.999)
NOISE_M = 5e-5
RATE_HZ = 1000.0
WARM_UP_S = 1.0
MIN_CROSSING_S = 0.02
MIN_DEPTH_FRACTION = 0.01
TOLERANCE_S = 0.02
DEFAULT_DRIVE = ("E", "active")  # what `rz graph` runs by default
TARGETS = {"recall": (">=", 0.99), "precision": (">=", 0.95), "delay_median_ms": ("<=", 10.0),
           "lead_median_ms": (">=", 50.0), "changes_per_min": ("<=", 20.0)}


def _score(true_margin: np.ndarray, levels: np.ndarray, dt: float, r_zs: float) -> dict[str, Any]:
    alarmed = levels == Level.ERROR
    d = detection_quality(true_margin, alarmed, dt, MIN_CROSSING_S, MIN_DEPTH_FRACTION * r_zs, TOLERANCE_S)
    crossings = significant(true_margin, dt, MIN_CROSSING_S, MIN_DEPTH_FRACTION * r_zs)
    return {"true_crossings": d.true_crossings, "detected": d.detected, "alarms": d.alarms,
            "false_alarms": d.false_alarms, "delays_s": d.delays,
            "leads_s": warning_leads(crossings, levels >= Level.WARN, dt),
            "changes": level_changes(levels), "minutes": levels.size * dt / 60.0}


def _pool(parts: list[dict[str, Any]]) -> dict[str, Any]:
    n = sum(p["true_crossings"] for p in parts)
    det = sum(p["detected"] for p in parts)
    alarms = sum(p["alarms"] for p in parts)
    false = sum(p["false_alarms"] for p in parts)
    delays = np.concatenate([p["delays_s"] for p in parts]) if parts else np.empty(0)
    leads = np.concatenate([p["leads_s"] for p in parts]) if parts else np.empty(0)
    minutes = sum(p["minutes"] for p in parts)
    return {"true_crossings": n, "detected": det, "alarms": alarms, "false_alarms": false,
            "recall": det / n if n else None, "precision": (alarms - false) / alarms if alarms else None,
            "delay_median_ms": 1e3 * float(np.median(delays)) if delays.size else None,
            "lead_median_ms": 1e3 * float(np.median(leads)) if leads.size else None,
            "changes_per_min": sum(p["changes"] for p in parts) / minutes if minutes else None}


def run(quick: bool = False, seeds: tuple[int, ...] = EVALUATION_SEEDS, duration_s: float | None = None,
        classes: tuple[str, ...] = CLASSES, confidences: tuple[float, ...] = CONFIDENCES,
        alarm: AlarmParams | None = None, log: bool = True) -> dict[str, Any]:
    """Score the default alarms per class, mode and boundary; and the precision-recall curve over confidence."""
    duration = duration_s or (8.0 if quick else 240.0)
    if quick:
        seeds, classes, confidences = seeds[:1], ("E",), (0.5, 0.9, 0.99)
    start = time.perf_counter()
    alarm = alarm or AlarmParams()
    corner = CornerParams()
    r_zs = static_normal_reaction(corner)
    base = Scenario(terrain=TerrainParams(length=duration * 40 / 3.6 + 100.0), rate_hz=RATE_HZ)
    scores: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    curve: dict[float, list[dict[str, Any]]] = {c: [] for c in confidences}
    for cls in classes:
        for seed in seeds:
            terrain = dataclasses.replace(base.terrain, terrain_class=cls, seed=seed)
            profile = terrain_for(dataclasses.replace(base, terrain=terrain))
            for mode in MODES:
                sc = dataclasses.replace(base, terrain=terrain, suspension=SuspensionParams(mode=mode))
                d = drive(sc, duration, profile=profile)
                tr = d.trajectory
                dt = tr.dt
                stamps = grid_stamps(tr.normal_reaction.size, RATE_HZ)
                truth = MonitorPipeline(sc, alarm, RATE_HZ).run(stamps, tr.normal_reaction, stamps, d.peak_friction)
                travel = TravelSensor(SensorParams(noise_std=NOISE_M, seed=1000 + seed)).measure(tr.travel)
                obs = ObserverPipeline(corner, mode, EstimatorParams(noise_std=NOISE_M), RATE_HZ, InputLimits(),
                                       "fl_suspension")
                out = obs.run(stamps, travel, None if mode == "passive" else tr.damper_force)
                keep = out.published.copy()
                keep[:round(WARM_UP_S * RATE_HZ)] = False
                for params, sink in [(alarm, None), *((dataclasses.replace(alarm, confidence=c), c)
                                                      for c in confidences)]:
                    est = MonitorPipeline(sc, params, RATE_HZ).run(stamps[out.published], out.r_z[out.published],
                                                                   stamps, d.peak_friction,
                                                                   out.sigmas[out.published])
                    for b in BOUNDARIES:
                        levels = np.zeros(keep.size, dtype=np.int8)
                        levels[out.published] = est[f"{b}_level"]
                        s = _score(truth[f"{b}_margin"][keep], levels[keep], dt, r_zs)
                        if sink is None:
                            scores.setdefault((cls, mode, b), []).append(s)
                        else:
                            curve[sink].append(s)
            if log:
                print(f"  alarms: class {cls} seed {seed} done, {time.perf_counter() - start:.0f} s", flush=True)
    rows = [{"terrain_class": c, "mode": m, "boundary": b, **_pool(parts)} for (c, m, b), parts in scores.items()]
    pr = [{"confidence": c, **_pool(parts)} for c, parts in curve.items()]
    default = [r for r in rows if (r["terrain_class"], r["mode"]) == DEFAULT_DRIVE]
    return {"config": {"seeds": list(seeds), "sensor_seeds": [1000 + s for s in seeds], "classes": list(classes),
                       "modes": list(MODES), "duration_s": duration, "noise_m": NOISE_M, "rate_hz": RATE_HZ,
                       "alarm": dataclasses.asdict(alarm), "sigma_n": {m: MonitorPipeline(
                           dataclasses.replace(base, suspension=SuspensionParams(mode=m)), alarm, RATE_HZ).sigma
                           for m in MODES}, "static_reaction_n": r_zs, "training_seeds": list(TRAINING_SEEDS)},
            "rows": rows, "pr_curve": pr, "targets": check_targets(rows, default),
            "wall_s": time.perf_counter() - start}




def check_targets(rows: list[dict[str, Any]], default: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per figure: the worst case over classes, modes and boundaries (changes: the default drive's worst status)."""
    out = []
    for metric, (op, limit) in TARGETS.items():
        pool = default if metric == "changes_per_min" else rows
        values = [r[metric] for r in pool if r[metric] is not None]
        worst = (min(values) if op == ">=" else max(values)) if values else None
        out.append({"metric": metric, "op": op, "target": limit, "worst": worst, "verdict": verdict(worst, op, limit),
                    "passing_rows": sum(verdict(v, op, limit) == "PASS" for v in values), "rows": len(values)})
    return out




def print_table(result: dict[str, Any]) -> None:
    """One line per class, mode and boundary; then the targets and the precision-recall curve."""
    print(f"{'cls':<4}{'mode':<8}{'boundary':<10}{'cross':>6}{'alarms':>7}{'false':>6}{'recall':>7}{'prec':>6}"
          f"{'d50 ms':>7}{'lead50 ms':>10}{'chg/min':>8}")
    for r in sorted(result["rows"], key=lambda r: (r["terrain_class"], r["mode"], BOUNDARIES.index(r["boundary"]))):
        print(f"{r['terrain_class']:<4}{r['mode']:<8}{r['boundary']:<10}{r['true_crossings']:>6}{r['alarms']:>7}"
              f"{r['false_alarms']:>6}{fmt(r['recall']):>7}{fmt(r['precision']):>6}"
              f"{fmt(r['delay_median_ms'], '.1f'):>7}{fmt(r['lead_median_ms'], '.0f'):>10}"
              f"{fmt(r['changes_per_min'], '.1f'):>8}")
    for t in result["targets"]:
        print(f"target {t['metric']} {t['op']} {t['target']:g}: worst {fmt(t['worst'])} -> {t['verdict']} "
              f"({t['passing_rows']}/{t['rows']} rows pass)")
    print("precision-recall over alarm.confidence (pooled over every case and boundary):")
    for p in result["pr_curve"]:
        print(f"  confidence {p['confidence']:<6g} recall {fmt(p['recall'], '.3f')} precision "
              f"{fmt(p['precision'], '.3f')} d50 {fmt(p['delay_median_ms'], '.1f')} ms")


def plot_pr(result: dict[str, Any], path: Path) -> bool:
    """The precision-recall curve over confidence as a PNG; False when matplotlib is not installed."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ModuleNotFoundError:
        return False
    pr = [p for p in result["pr_curve"] if p["recall"] is not None and p["precision"] is not None]
    fig, ax = plt.subplots(figsize=(5, 4))
    ax.plot([p["recall"] for p in pr], [p["precision"] for p in pr], "o-")
    for p in pr:
        ax.annotate(f"{p['confidence']:g}", (p["recall"], p["precision"]), textcoords="offset points", xytext=(4, 4))
    default = result["config"]["alarm"]["confidence"]
    ax.set(xlabel="recall of significant crossings", ylabel="precision of ERROR episodes",
           title=f"alarm.confidence (default {default:g})")
    ax.grid(True)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return True


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--duration", type=float, default=None, help="simulated seconds per run")
    parser.add_argument("--seeds", default=",".join(map(str, EVALUATION_SEEDS)))
    parser.add_argument("--classes", default=",".join(CLASSES))
    parser.add_argument("--json", default=None, help="write the result here")
    parser.add_argument("--png", type=Path, default=Path(__file__).resolve().parent / "results" / "alarm_pr.png")
    args = parser.parse_args()
    result = run(args.quick, tuple(int(s) for s in args.seeds.split(",")), args.duration,
                 tuple(args.classes.split(",")))
    print_table(result)
    if plot_pr(result, args.png):
        print(f"wrote {args.png}")
    print(f"{result['wall_s']:.1f} s")
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1), encoding="utf-8")


if __name__ == "__main__":
    main()
