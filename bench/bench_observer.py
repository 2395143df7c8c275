"""Observer accuracy against ground truth: R_z error, lag and alarm quality over a grid.

The grid is estimator x sigma_L x rate x damping mode x terrain class x seed. Each
(mode, class, seed, rate) is simulated once with the library's own drive (40 km/h,
Norfolk sandy loam, the default corner), then every sensor noise and estimator is
run over the same true travel. Per run:

* R_z error over the samples the observer publishes (its pipeline,
  :class:`~rz_model.pipelines.observer_pipeline.ObserverPipeline`, as the live node runs it) after a
  1 s warm-up: RMS and 99th percentile of |error|, in N and in % of R_z,s;
* lag: the shift of the estimate that maximises its correlation with the true R_z,
  refined to a fraction of a sample by a parabola through the peak;
* alarm quality: the monitor's pipeline (:class:`~rz_model.pipelines.monitor_pipeline.MonitorPipeline`)
  runs over the published R_z (its ERROR level is the alarm) and over the true R_z (its
  margins are the truth); :func:`~rz_model.reference.metrics.detection_quality` scores each boundary
  (bearing, traction, steering) for true crossings lasting at least 20 ms.

Seeds: terrain seed s and sensor-noise seed 1000 + s for s in :data:`EVALUATION_SEEDS`.
The default estimator was tuned on terrain seed 0 (``rz_model.estimation.observer``) and the
unit tests use seed 3, so neither appears here.

A reference row, ``oracle``, is computed at the target setting only: a Kalman
filter that is *given* what the observer may not use (K_tg, C_tg, and the ISO 8608
road spectrum at the known speed and contact length). It is not deployable; it
shows the floor that sensor noise puts under any causal linear estimator.

Usage: ``python -m bench.bench_observer [--quick] [--duration S]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from bench.common import fmt, verdict
from rz_model.estimation.input_guard import InputLimits
from rz_model.estimation.kalman import SteadyStateKalman, discretise
from rz_model.estimation.observer import EstimatorParams
from rz_model.levels import Level
from rz_model.monitoring.alarms import BOUNDARIES, AlarmParams
from rz_model.parameters.params import CornerParams, SuspensionParams
from rz_model.physics.coupling import static_normal_reaction, tire_ground_damping, tire_ground_stiffness
from rz_model.physics.drive import drive
from rz_model.physics.scenario import Scenario, static_contact_length, terrain_for
from rz_model.physics.sensor import SensorParams, TravelSensor
from rz_model.physics.terrain import ISO_8608_CLASSES, TerrainParams
from rz_model.pipelines.monitor_pipeline import MonitorPipeline
from rz_model.pipelines.observer_pipeline import ObserverPipeline, grid_stamps
from rz_model.reference.metrics import detection_quality, runs

__all__ = ["EVALUATION_SEEDS", "TARGETS", "Grid", "run"]

EVALUATION_SEEDS = (101, 102, 103)
WARM_UP_S = 1.0
MAX_LAG_S = 0.05
MIN_CROSSING_S = 0.02
NOISE_FLOOR_M = 1e-8  # sigma the estimator assumes for a noiseless sensor: the same floor as `rz graph`

TARGET_SETTING = {"estimator": "adaptive", "noise_m": 5e-5, "rate_hz": 1000.0, "terrain_class": "D"}
TARGETS = {  # the accuracy targets of the default estimator at TARGET_SETTING
    "rms_pct": ("<=", 1.0), "p99_pct": ("<=", 3.0), "lag_ms": ("<=", 5.0),
    "recall": (">=", 0.99), "precision": (">=", 0.95), "delay_median_ms": ("<=", 10.0),
}


@dataclass(frozen=True)
class Grid:
    """The benchmark grid; :meth:`quick` is a tiny one for the smoke test."""

    estimators: tuple[str, ...] = ("finite_difference", "kalman", "adaptive", "super_twisting")
    noise_m: tuple[float, ...] = (0.0, 2e-5, 5e-5, 1e-4, 5e-4)
    rates_hz: tuple[float, ...] = (200.0, 500.0, 1000.0)
    modes: tuple[str, ...] = ("passive", "active")
    terrain_classes: tuple[str, ...] = ("C", "D", "E")
    seeds: tuple[int, ...] = EVALUATION_SEEDS
    duration_s: float = 240.0

    @classmethod
    def quick(cls) -> Grid:
        """The target setting only (one noise, rate, class and seed), 4 s drives: only that the section runs."""
        return cls(noise_m=(TARGET_SETTING["noise_m"],), rates_hz=(TARGET_SETTING["rate_hz"],),
                   terrain_classes=(TARGET_SETTING["terrain_class"],), seeds=(101,), duration_s=4.0)

    @property
    def runs(self) -> int:
        """Number of (estimator, noise, rate, mode, class, seed) runs."""
        return (len(self.estimators) * len(self.noise_m) * len(self.rates_hz) * len(self.modes)
                * len(self.terrain_classes) * len(self.seeds))


def correlation_lag(estimate: np.ndarray, truth: np.ndarray, dt: float, max_lag: float = MAX_LAG_S) -> float:
    """Delay [s] of ``estimate`` behind ``truth`` that maximises their correlation (positive = estimate late)."""
    e = estimate - estimate.mean()
    t = truth - truth.mean()
    n = e.size
    k_max = max(1, round(max_lag / dt))
    lags = np.arange(-k_max, k_max + 1)
    corr = np.array([np.dot(e[k:], t[:n - k]) if k >= 0 else np.dot(e[:n + k], t[-k:]) for k in lags.tolist()])
    i = int(np.argmax(corr))
    shift = 0.0
    if 0 < i < corr.size - 1:  # parabola through the peak and its neighbours
        a, b, c = corr[i - 1], corr[i], corr[i + 1]
        denom = a - 2.0 * b + c
        shift = 0.5 * (a - c) / denom if denom < 0.0 else 0.0
    return float((lags[i] + shift) * dt)


def _error_figures(estimate: np.ndarray, truth: np.ndarray, dt: float, r_zs: float) -> dict[str, float]:
    err = estimate - truth
    rms = float(np.sqrt(np.mean(err**2)))
    p99 = float(np.quantile(np.abs(err), 0.99))
    return {"rms_n": rms, "p99_n": p99, "rms_pct": 100.0 * rms / r_zs, "p99_pct": 100.0 * p99 / r_zs,
            "lag_ms": 1e3 * correlation_lag(estimate, truth, dt)}


def _on_all_samples(monitor: dict[str, np.ndarray], published: np.ndarray) -> dict[str, np.ndarray]:
    """A monitor run over the published samples, laid out over all samples (OK where nothing was published)."""
    out = {}
    for key, values in monitor.items():
        full = np.zeros(published.size, dtype=values.dtype)
        full[published] = values
        out[key] = full
    return out


def _alarm_counts(monitor_est: dict[str, np.ndarray], monitor_true: dict[str, np.ndarray], dt: float,
                  keep: np.ndarray) -> dict[str, dict[str, Any]]:
    """Per boundary: the library's detection counts, plus two figures it does not give.

    ``already_alarmed`` counts the scored crossings whose alarm was already at ERROR when
    they began (held on from an earlier, short crossing or a false alarm): their delay is
    0 by definition, so ``fresh_delays_s`` lists the delays of the others. ``alarm_s`` and
    ``crossed_s`` are the total time at ERROR and beyond the boundary: an alarm stuck at
    ERROR has an episode precision of 1 but an alarm-time ratio far above 1.
    """
    out: dict[str, dict[str, Any]] = {}
    for b in BOUNDARIES:
        alarmed = monitor_est[f"{b}_level"][keep] == Level.ERROR
        true_margin = monitor_true[f"{b}_margin"][keep]
        d = detection_quality(true_margin, alarmed, dt, MIN_CROSSING_S)
        crossings = runs(true_margin < 0.0)
        scored = crossings[(crossings[:, 1] - crossings[:, 0]) * dt >= MIN_CROSSING_S]
        already = [bool(alarmed[start]) for start, _ in scored.tolist()]
        # detection_quality lists delays in the order of the scored crossings it detected
        detected = [i for i, (start, stop) in enumerate(scored.tolist())
                    if _overlaps(alarmed, start, stop + round(0.1 / dt))]
        fresh = [delay for i, delay in zip(detected, d.delays, strict=False) if not already[i]]
        out[b] = {"true_crossings": d.true_crossings, "detected": d.detected, "alarms": d.alarms,
                  "false_alarms": d.false_alarms, "delays_s": d.delays, "already_alarmed": sum(already),
                  "fresh_delays_s": fresh, "alarm_s": float(alarmed.sum() * dt),
                  "crossed_s": float((true_margin < 0.0).sum() * dt)}
    return out


def _overlaps(alarmed: np.ndarray, start: int, stop: int) -> bool:
    """Whether an alarm episode overlaps samples [start, stop), as detection_quality matches them."""
    return bool(alarmed[start:min(stop, alarmed.size)].any())


def oracle_observer(scenario: Scenario, noise_m: float) -> tuple[SteadyStateKalman, np.ndarray]:
    """A Kalman filter given the tire, the ground and the road spectrum: the noise-floor reference.

    State ``[L, d_u, v_s, v_u, u]`` with d_u = z_u - z_g, v the absolute velocities and u = z_g'
    an Ornstein-Uhlenbeck road velocity: flat at the ISO 8608 level (2 pi n0)^2 G_d(n0) v
    (w = 2), rolled off at the frequency where the contact-patch average sinc^2(f l_t / v)
    halves (0.443 v / l_t). Eqs 17-18 with eq 20 or the passive damper folded in.

    Returns:
        (the filter, the row that maps its state to R_z - R_z,s by eq 5).
    """
    c = scenario.corner
    m_s, m_u, k_s, c_s = c.sprung_mass, c.unsprung_mass, c.suspension_stiffness, c.suspension_damping
    k_tg, c_tg = tire_ground_stiffness(c), tire_ground_damping(c)
    v = scenario.speed
    l_t = scenario.tire.enveloping_length or static_contact_length(scenario)
    beta = 2.0 * math.pi * 0.443 * v / l_t
    t = scenario.terrain
    g_v = (2.0 * math.pi * t.reference_frequency) ** 2 * ISO_8608_CLASSES[t.terrain_class] * v  # one-sided [m^2/s]
    # x = [d_s, d_u, v_s, v_u, u] with d = z - z_g; F_sd = f . x
    f = (np.array([0.0, 0.0, -c_s, c_s, 0.0]) if scenario.suspension.mode == "passive"
         else np.array([k_s, -k_s, 0.0, 0.0, 0.0]))
    a = np.zeros((5, 5))
    a[0, 2], a[0, 4], a[1, 3], a[1, 4] = 1.0, -1.0, 1.0, -1.0
    a[2, :2] = -k_s / m_s, k_s / m_s  # eq 17
    a[2] += f / m_s
    a[2, 2] -= 1e-2  # a held-still body has an undriven velocity mode; a slow decay keeps it stable
    a[3, :2] = k_s / m_u, -(k_s + k_tg) / m_u  # eq 18
    a[3, 3] -= c_tg / m_u
    a[3, 4] += c_tg / m_u
    a[3] -= f / m_u
    a[4, 4] = -beta
    to_travel = np.eye(5)
    to_travel[0] = [1.0, -1.0, 0.0, 0.0, 0.0]  # first coordinate L = d_s - d_u, the measurement
    a_l = to_travel @ a @ np.linalg.inv(to_travel)
    g = to_travel @ np.array([0.0, 0.0, 0.0, 0.0, 1.0])
    phi, gamma, qd = discretise(a_l, np.zeros(5), g, beta**2 * g_v / 2.0, 1.0 / scenario.rate_hz)
    kf = SteadyStateKalman(phi, gamma, qd, max(noise_m, NOISE_FLOOR_M) ** 2)
    readout = np.array([k_tg, c_tg, -c_tg]) @ np.linalg.inv(to_travel)[[1, 3, 4]]  # eq 5 minus R_z,s
    return kf, readout


def run(quick: bool = False, grid: Grid | None = None, log: bool = True) -> dict[str, Any]:
    """Run the grid; return per-row aggregates, the target check and the oracle floor (JSON-ready)."""
    grid = grid or (Grid.quick() if quick else Grid())
    start = time.perf_counter()
    corner = CornerParams()
    r_zs = static_normal_reaction(corner)
    base = Scenario(terrain=TerrainParams(length=grid.duration_s * 40 / 3.6 + 100.0))
    alarm = AlarmParams()
    per_run: list[dict[str, Any]] = []
    oracle: list[dict[str, Any]] = []
    for cls in grid.terrain_classes:
        for seed in grid.seeds:
            terrain = dataclasses.replace(base.terrain, terrain_class=cls, seed=seed)
            profile = terrain_for(dataclasses.replace(base, terrain=terrain))
            for mode in grid.modes:
                for rate in grid.rates_hz:
                    sc = dataclasses.replace(base, terrain=terrain, suspension=SuspensionParams(mode=mode),
                                             rate_hz=rate)
                    d = drive(sc, grid.duration_s, profile=profile)
                    tr = d.trajectory
                    truth = tr.normal_reaction
                    dt = tr.dt
                    warm = round(WARM_UP_S * rate)
                    stamps = grid_stamps(truth.size, rate)
                    true_mon = MonitorPipeline(sc, alarm, rate).run(stamps, truth, stamps, d.peak_friction)
                    force = None if mode == "passive" else tr.damper_force  # a passive corner sends no F_sd
                    for noise in grid.noise_m:
                        travel = TravelSensor(SensorParams(noise_std=noise, seed=1000 + seed)).measure(tr.travel)
                        for name in grid.estimators:
                            est = EstimatorParams(name=name, noise_std=max(noise, NOISE_FLOOR_M))
                            obs = ObserverPipeline(corner, mode, est, rate, InputLimits(), "fl_suspension")
                            out = obs.run(stamps, travel, force)
                            keep = out.published.copy()
                            keep[:warm] = False
                            row = {"estimator": name, "noise_m": noise, "rate_hz": rate, "mode": mode,
                                   "terrain_class": cls, "seed": seed}
                            row.update(_error_figures(out.r_z[keep], truth[keep], dt, r_zs))
                            # what is withheld (implausible, then a restart) is lost to a vehicle stack too
                            row["published_pct"] = 100.0 * float(keep.sum()) / max(1, truth.size - warm)
                            est_mon = _on_all_samples(MonitorPipeline(sc, alarm, rate).run(
                                stamps[out.published], out.r_z[out.published], stamps, d.peak_friction), out.published)
                            row["alarms"] = _alarm_counts(est_mon, true_mon, dt, keep)
                            per_run.append(row)
                        if (cls, noise, rate) == (TARGET_SETTING["terrain_class"], TARGET_SETTING["noise_m"],
                                                  TARGET_SETTING["rate_hz"]):
                            kf, readout = oracle_observer(sc, noise)
                            r_or = r_zs + kf.run(travel) @ readout
                            keep = np.zeros(truth.size, bool)
                            keep[warm:] = True  # its undriven body mode makes settle_samples meaningless
                            oracle.append({"mode": mode, "seed": seed,
                                           **_error_figures(r_or[keep], truth[keep], dt, r_zs)})
            if log:
                print(f"  accuracy: class {cls} seed {seed} done, {len(per_run)}/{grid.runs} runs, "
                      f"{time.perf_counter() - start:.0f} s", flush=True)
    rows = aggregate(per_run)
    result = {
        "config": {**dataclasses.asdict(grid), "runs": len(per_run), "speed_m_s": base.speed,
                   "soil": base.soil.name, "warm_up_s": WARM_UP_S, "min_crossing_s": MIN_CROSSING_S,
                   "sensor_seeds": [1000 + s for s in grid.seeds], "tuning_seed": 0,
                   "boundaries_scored": list(BOUNDARIES), "static_reaction_n": r_zs},
        "rows": rows,
        "oracle": _aggregate_errors(oracle, ("mode",)),
        "wall_s": time.perf_counter() - start,
    }
    result["targets"] = check_targets(rows, result["oracle"])
    return result


def _aggregate_errors(runs: list[dict[str, Any]], keys: tuple[str, ...]) -> list[dict[str, Any]]:
    groups: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for r in runs:
        groups.setdefault(tuple(r[k] for k in keys), []).append(r)
    out = []
    for key, members in groups.items():
        row: dict[str, Any] = dict(zip(keys, key, strict=False))
        row["seeds"] = [m["seed"] for m in members]
        for f in ("rms_n", "p99_n", "rms_pct", "p99_pct", "lag_ms", "published_pct"):
            if f not in members[0]:
                continue
            values = np.array([m[f] for m in members])
            row[f] = float(values.mean())  # mean over seeds
            row[f + "_max"] = float(values.max())
        out.append(row)
    return out


def _pool_alarms(members: list[dict[str, Any]], boundaries: tuple[str, ...]) -> dict[str, Any]:
    totals = dict.fromkeys(("true_crossings", "detected", "alarms", "false_alarms", "already_alarmed"), 0)
    delays: list[float] = []
    fresh: list[float] = []
    alarm_s = crossed_s = 0.0
    for m in members:
        for b in boundaries:
            a = m["alarms"][b]
            for k in totals:
                totals[k] += a[k]
            delays += a["delays_s"]
            fresh += a["fresh_delays_s"]
            alarm_s += a["alarm_s"]
            crossed_s += a["crossed_s"]
    d, f = np.asarray(delays), np.asarray(fresh)
    n_true, n_alarm = totals["true_crossings"], totals["alarms"]
    return {**totals,
            "recall": totals["detected"] / n_true if n_true else None,
            "precision": (n_alarm - totals["false_alarms"]) / n_alarm if n_alarm else None,
            "delay_median_ms": 1e3 * float(np.median(d)) if d.size else None,
            "delay_p95_ms": 1e3 * float(np.quantile(d, 0.95)) if d.size else None,
            "fresh_delay_median_ms": 1e3 * float(np.median(f)) if f.size else None,
            "fresh_delay_p95_ms": 1e3 * float(np.quantile(f, 0.95)) if f.size else None,
            "alarm_s": alarm_s, "crossed_s": crossed_s,
            "alarm_time_ratio": alarm_s / crossed_s if crossed_s else None}


def aggregate(per_run: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Rows per (estimator, noise, rate, mode, class): error figures averaged over seeds, alarms pooled."""
    keys = ("estimator", "noise_m", "rate_hz", "mode", "terrain_class")
    rows = _aggregate_errors(per_run, keys)
    for row in rows:
        members = [r for r in per_run if all(r[k] == row[k] for k in keys)]
        row["alarms"] = {b: _pool_alarms(members, (b,)) for b in BOUNDARIES}
        row["alarms"]["all"] = _pool_alarms(members, BOUNDARIES)
    return rows




def check_targets(rows: list[dict[str, Any]], oracle: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Each target of the default estimator at the target setting, per mode, with FD and the oracle beside it.

    Alarm targets are scored on all boundaries pooled; where class D has no true
    crossing of 20 ms the verdict is n/a, and the same figures are given at class E.
    """
    out = []
    s = TARGET_SETTING
    for mode in sorted({r["mode"] for r in rows}):
        def find(estimator: str, cls: str, mode: str = mode) -> dict[str, Any] | None:
            return next((r for r in rows if r["estimator"] == estimator and r["mode"] == mode
                         and r["terrain_class"] == cls and r["noise_m"] == s["noise_m"]
                         and r["rate_hz"] == s["rate_hz"]), None)
        row, fd = find(s["estimator"], s["terrain_class"]), find("finite_difference", s["terrain_class"])
        if row is None:
            continue
        orc = next((o for o in oracle if o["mode"] == mode), None)
        for metric, (op, limit) in TARGETS.items():
            entry: dict[str, Any] = {"mode": mode, "metric": metric, "op": op, "target": limit,
                                     "terrain_class": s["terrain_class"]}
            if metric in ("rms_pct", "p99_pct", "lag_ms"):
                entry["value"] = row[metric]
                entry["finite_difference"] = fd[metric] if fd else None
                entry["oracle"] = orc[metric] if orc else None
            else:
                entry["value"] = row["alarms"]["all"][metric]
                entry["true_crossings"] = row["alarms"]["all"]["true_crossings"]
                entry["finite_difference"] = fd["alarms"]["all"][metric] if fd else None
                if metric == "delay_median_ms":
                    entry["fresh_value"] = row["alarms"]["all"]["fresh_delay_median_ms"]
                e_row = find(s["estimator"], "E")
                if e_row is not None:
                    if metric == "delay_median_ms":
                        entry["class_e_fresh_value"] = e_row["alarms"]["all"]["fresh_delay_median_ms"]
                    entry["class_e_value"] = e_row["alarms"]["all"][metric]
                    entry["class_e_true_crossings"] = e_row["alarms"]["all"]["true_crossings"]
                    entry["class_e_verdict"] = verdict(entry["class_e_value"], op, limit)
            entry["verdict"] = verdict(entry["value"], op, limit)
            out.append(entry)
    return out




def print_table(result: dict[str, Any]) -> None:
    """The accuracy table (one line per row) and the target check."""
    print(f"{'estimator':<18}{'sigma mm':>9}{'Hz':>6}{'mode':>8}{'cls':>4}{'RMS %':>8}{'p99 %':>8}{'lag ms':>8}"
          f"{'x/kalman':>9}{'cross':>6}{'recall':>7}{'prec':>6}{'d50 ms':>7}{'d95 ms':>7}")
    rows = result["rows"]
    ref = {(r["noise_m"], r["rate_hz"], r["mode"], r["terrain_class"]): r["rms_pct"]
           for r in rows if r["estimator"] == "kalman"}
    for r in sorted(rows, key=lambda r: (r["terrain_class"], r["mode"], r["rate_hz"], r["noise_m"], r["estimator"])):
        a = r["alarms"]["all"]
        k = ref.get((r["noise_m"], r["rate_hz"], r["mode"], r["terrain_class"]))
        print(f"{r['estimator']:<18}{r['noise_m'] * 1e3:>9.2f}{r['rate_hz']:>6.0f}{r['mode']:>8}{r['terrain_class']:>4}"
              f"{r['rms_pct']:>8.2f}{r['p99_pct']:>8.2f}{r['lag_ms']:>8.1f}{fmt(r['rms_pct'] / k if k else None):>9}"
              f"{a['true_crossings']:>6}{fmt(a['recall']):>7}{fmt(a['precision']):>6}"
              f"{fmt(a['delay_median_ms'], '.1f'):>7}{fmt(a['delay_p95_ms'], '.1f'):>7}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--duration", type=float, default=None, help="simulated seconds per run")
    parser.add_argument("--json", default=None, help="write the result here")
    args = parser.parse_args()
    grid = Grid.quick() if args.quick else Grid()
    if args.duration:
        grid = dataclasses.replace(grid, duration_s=args.duration)
    result = run(grid=grid)
    print_table(result)
    for t in result["targets"]:
        print(t)
    print(f"{result['config']['runs']} runs in {result['wall_s']:.1f} s")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(result, f, indent=1)


if __name__ == "__main__":
    main()
