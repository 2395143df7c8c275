"""The observer on rough ground: one default tuning against a per-class tuned filter, plant
mismatch, coverage of the published sigma, and the live path's CPU per sample.

Each drive is the library's own (40 km/h, Norfolk sandy loam, 1 kHz, sigma_L 0.05 mm), observed
through :class:`~rz_model.pipelines.observer_pipeline.ObserverPipeline` as the live node runs it, scored on
the samples it publishes after a 1 s warm-up. Figures, all measured side by side in one run:

* **RMS** per class C-G x passive/active: the default ``adaptive`` estimator against (a) the
  per-class tuned filter, the same model class (``kalman``: it knows m_s, m_u, K_s, C_s, not
  the tire or the ground) with ``force_process_noise`` chosen per class and mode from the
  truth on :data:`TRAINING_SEEDS` over :data:`TUNING_GRID`, and (b) the oracle of
  ``bench_observer`` (which also knows K_tg, C_tg and the road spectrum; report only).
* **Mismatch**: each case of :data:`CASES` (the simulated plant, ``plant.*``, or its sensor,
  ``sensor.*``, differs from what the observer assumes) against nominal, classes C-F x both modes.
  The plant is unilateral (the wheel lifts off) in every case.
* **Coverage**: the share of published samples whose true R_z lies within +-2 sigma, per case,
  class and mode (target 93-97 %).
* **CPU**: the live per-sample path (``NormalReactionObserver.step``) of ``kalman`` and of
  ``adaptive``, in us per sample and % of one core at 1 kHz, timed back to back.

Evaluation seeds (terrain s, sensor 1000 + s) are :data:`EVALUATION_SEEDS`; the per-class tuning
and the model-error allowance of ``estimator.*`` were fitted on :data:`TRAINING_SEEDS`.

Usage: ``python -m bench.bench_rough [--quick] [--duration S] [--json FILE]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from bench import bench_observer
from bench.common import FLIGHT_BAND, flight_starts
from rz_model.errors import ParameterError
from rz_model.estimation.identification import IdentificationParams
from rz_model.estimation.input_guard import InputLimits
from rz_model.estimation.observer import EstimatorParams, NormalReactionObserver
from rz_model.parameters.params import CornerParams, SuspensionParams
from rz_model.physics.accelerometer import Accelerometer, BodyAccelerometerParams
from rz_model.physics.coupling import static_normal_reaction
from rz_model.physics.drive import drive
from rz_model.physics.plant import PlantParams
from rz_model.physics.scenario import Scenario, terrain_for
from rz_model.physics.sensor import SensorParams, TravelSensor
from rz_model.physics.terrain import TerrainParams
from rz_model.pipelines.observer_pipeline import ObserverPipeline, grid_stamps

HERE = Path(__file__).resolve().parent

__all__ = ["CASES", "EVALUATION_SEEDS", "TRAINING_SEEDS", "Case", "best_step_seconds", "cli", "run"]

EVALUATION_SEEDS = (101, 102)
TRAINING_SEEDS = (11, 12)
RMS_CLASSES = ("C", "D", "E", "F", "G")
COVERAGE_CLASSES = ("C", "D", "E", "F")
MODES = ("passive", "active")
NOISE_M = 5e-5
RATE_HZ = 1000.0
WARM_UP_S = 1.0
TUNING_GRID = tuple(float(q) for q in np.geomspace(1e8, 1e13, 21))  # 4 per decade
RMS_TARGET = 1.05
MISMATCH_TARGET = 1.5
COVERAGE_TARGET = (0.93, 0.97)
NOMINAL = CornerParams()
R_ZS = static_normal_reaction(NOMINAL)


@dataclass(frozen=True)
class Case:
    """One way the simulated plant (``plant.*``) or its travel sensor (``sensor.*``) differs from what the
    observer assumes."""

    name: str
    plant: PlantParams = field(default_factory=PlantParams)
    sensor: dict[str, float] = field(default_factory=dict)  # SensorParams fields: bias, drift, rate_hz
    corner: dict[str, float] = field(default_factory=dict)  # CornerParams fields both the plant and observer know
    targeted: bool = False  # the <= 1.5x nominal target applies (+-10 % mass and stiffness)

    @property
    def rate_hz(self) -> float:
        """The sensor's (and the observer's) rate."""
        return self.sensor.get("rate_hz", 0.0) or RATE_HZ


CASES = (
    Case("nominal"),
    Case("m_s +10 %", PlantParams(sprung_mass_scale=1.1), targeted=True),
    Case("m_s -10 %", PlantParams(sprung_mass_scale=0.9), targeted=True),
    Case("m_u +10 %", PlantParams(unsprung_mass_scale=1.1), targeted=True),
    Case("m_u -10 %", PlantParams(unsprung_mass_scale=0.9), targeted=True),
    Case("K_s +10 %", PlantParams(stiffness_scale=1.1), targeted=True),
    Case("K_s -10 %", PlantParams(stiffness_scale=0.9), targeted=True),
    Case("C_s +20 %", PlantParams(damping_scale=1.2)),
    Case("C_s -20 %", PlantParams(damping_scale=0.8)),
    Case("damper 1:2", PlantParams(damper_rebound_ratio=2.0)),
    Case("damper 1:2, known", corner={"damping_rebound_ratio": 2.0}),
    Case("bump stops 40 mm", PlantParams(bump_stop_compression=0.04, bump_stop_rebound=0.04)),
    Case("bias 0.2 mm", sensor={"bias": 2e-4}),
    Case("drift 0.1 mm/sqrt(s)", sensor={"drift": 1e-4}),
    Case("sensor 500 Hz", sensor={"rate_hz": 500.0}),
    Case("sensor 200 Hz", sensor={"rate_hz": 200.0}),
)


@dataclass
class Series:
    """One simulated, sensed drive, at the sensor's samples."""

    truth: np.ndarray
    travel: np.ndarray
    force: np.ndarray | None
    rate_hz: float
    scenario: Scenario
    body_accel: np.ndarray  # a body accelerometer's f_z at the sensor's samples (100 ug/sqrt(Hz), seed 2000 + s)


def simulate(cls: str, mode: str, seed: int, duration: float, case: Case = CASES[0]) -> Series:
    """The drive of ``case`` on class ``cls`` terrain, seed ``seed``, with its sensed travel (1 kHz plant)."""
    base = Scenario(corner=dataclasses.replace(NOMINAL, **case.corner),
                    terrain=TerrainParams(length=duration * 40 / 3.6 + 100.0, terrain_class=cls, seed=seed),
                    suspension=SuspensionParams(mode=mode), rate_hz=RATE_HZ)
    d = drive(base, duration, profile=terrain_for(base), plant=case.plant)
    tr = d.trajectory
    sensor = TravelSensor(SensorParams(noise_std=NOISE_M, seed=1000 + seed, **case.sensor), RATE_HZ,
                          case.plant.travel_offset(NOMINAL))
    at, travel = sensor.run(tr.travel)
    body = Accelerometer(BodyAccelerometerParams(seed=2000 + seed), RATE_HZ, NOMINAL.gravity).measure(tr.a_s[at])
    return Series(tr.normal_reaction[at], travel, None if mode == "passive" else tr.damper_force[at], case.rate_hz,
                  dataclasses.replace(base, rate_hz=case.rate_hz), body)


def observe(series: Series, mode: str, estimator: EstimatorParams,
            identification: IdentificationParams | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(error, sigma, kept) of the observer pipeline on the published samples after the warm-up (with
    ``identification``, from the series' body accelerometer too)."""
    pipeline = ObserverPipeline(series.scenario.corner, mode, estimator, series.rate_hz, InputLimits(), "fl_suspension",
                                identification=identification)
    out = pipeline.run(grid_stamps(series.truth.size, series.rate_hz), series.travel, series.force,
                       body_accel=series.body_accel)
    keep = out.published.copy()
    keep[:round(WARM_UP_S * series.rate_hz)] = False
    return (out.r_z - series.truth)[keep], out.sigmas[keep], keep


def _rms(errors: list[np.ndarray]) -> float:
    return float(np.sqrt(np.mean(np.concatenate(errors) ** 2)))


def _kalman(q: float) -> EstimatorParams:
    return EstimatorParams(name="kalman", noise_std=NOISE_M, force_process_noise=q)


def tune(cls: str, mode: str, duration: float) -> float:
    """The ``force_process_noise`` of least RMS error on the training seeds: the per-class tuned filter."""
    runs = [simulate(cls, mode, seed, duration) for seed in TRAINING_SEEDS]
    rms = [_rms([observe(s, mode, _kalman(q))[0] for s in runs]) for q in TUNING_GRID]
    return TUNING_GRID[int(np.argmin(rms))]


def _oracle_rms(series: Series, noise: float) -> np.ndarray:
    kf, readout = bench_observer.oracle_observer(series.scenario, noise)
    r = R_ZS + kf.run(series.travel) @ readout
    return (r - series.truth)[round(WARM_UP_S * series.rate_hz):]


def rms_table(duration: float, classes: tuple[str, ...], seeds: tuple[int, ...],
              log: Callable[[str], None]) -> list[dict[str, Any]]:
    """Per class and mode: the adaptive estimator's RMS, the tuned filter's, the oracle's, and the ratios."""
    rows = []
    for cls in classes:
        for mode in MODES:
            q = tune(cls, mode, duration)
            runs = [simulate(cls, mode, seed, duration) for seed in seeds]
            adaptive = _rms([observe(s, mode, EstimatorParams(noise_std=NOISE_M))[0] for s in runs])
            tuned = _rms([observe(s, mode, _kalman(q))[0] for s in runs])
            fixed = _rms([observe(s, mode, _kalman(EstimatorParams().force_process_noise))[0] for s in runs])
            oracle = _rms([_oracle_rms(s, NOISE_M) for s in runs])
            rows.append({"terrain_class": cls, "mode": mode, "tuned_q": q, "adaptive_n": adaptive, "tuned_n": tuned,
                         "fixed_1e10_n": fixed, "oracle_n": oracle, "adaptive_pct": 100 * adaptive / R_ZS,
                         "ratio_tuned": adaptive / tuned, "ratio_fixed": fixed / tuned,
                         "ratio_oracle": adaptive / oracle,
                         "verdict": "PASS" if adaptive / tuned <= RMS_TARGET else "MISS"})
            log(f"  rough rms: class {cls} {mode} done")
    return rows


def case_table(duration: float, classes: tuple[str, ...], seeds: tuple[int, ...], cases: tuple[Case, ...],
               log: Callable[[str], None]) -> list[dict[str, Any]]:
    """Per case, class and mode: RMS (and its ratio to nominal) and the +-2 sigma coverage."""
    rows = []
    nominal: dict[tuple[str, str], float] = {}
    for case in cases:
        for cls in classes:
            for mode in MODES:
                errs, inside = [], []
                try:
                    for seed in seeds:
                        series = simulate(cls, mode, seed, duration, case)
                        e, s, _ = observe(series, mode, EstimatorParams(noise_std=NOISE_M))
                        errs.append(e)
                        inside.append(np.abs(e) <= 2.0 * s)
                except ParameterError as refused:  # the simulator refuses a plant it cannot run (it says why)
                    rows.append({"case": case.name, "terrain_class": cls, "mode": mode, "refused": str(refused),
                                 "rms_n": None, "rms_pct": None, "ratio_nominal": None, "coverage": None,
                                 "mismatch_verdict": "", "coverage_verdict": ""})
                    continue
                rms = _rms(errs)
                if case.name == "nominal":
                    nominal[(cls, mode)] = rms
                coverage = float(np.mean(np.concatenate(inside)))
                ratio = rms / nominal[(cls, mode)] if (cls, mode) in nominal else None
                lo, hi = COVERAGE_TARGET
                rows.append({"case": case.name, "terrain_class": cls, "mode": mode, "rms_n": rms,
                             "rms_pct": 100 * rms / R_ZS, "ratio_nominal": ratio, "coverage": coverage,
                             "mismatch_verdict": ("PASS" if ratio is not None and ratio <= MISMATCH_TARGET else "MISS")
                             if case.targeted else "",
                             "coverage_verdict": "PASS" if lo <= coverage <= hi else "MISS"})
        log(f"  rough cases: {case.name} done")
    return rows


def flight_table(duration: float, classes: tuple[str, ...], seeds: tuple[int, ...]) -> list[dict[str, Any]]:
    """Per class and mode: the share of in-flight samples (true R_z = 0) estimated within 3 % of R_z,s of 0 N.

    ``within_after_5ms`` leaves out each flight's first 5 ms, when the travel cannot show it yet
    (R_z,s / m_u x t^2 / 2 < sigma_L).
    """
    rows = []
    for cls in classes:
        for mode in MODES:
            within, after, flights, samples = [], [], 0, 0
            for seed in seeds:
                series = simulate(cls, mode, seed, duration)
                err, _, keep = observe(series, mode, EstimatorParams(noise_std=NOISE_M))
                airborne = series.truth[keep] == 0.0
                estimate = err[airborne]  # truth 0: the error is the estimate
                late = np.zeros(airborne.size, dtype=bool)
                for k in flight_starts(airborne).tolist():
                    stop = k + int(np.argmin(airborne[k:])) if not airborne[k:].all() else airborne.size
                    late[k + 5:stop] = True
                    flights += 1
                within.append(np.abs(estimate) <= FLIGHT_BAND * R_ZS)
                after.append(np.abs(err[late]) <= FLIGHT_BAND * R_ZS)
                samples += int(airborne.sum())
            w, a = np.concatenate(within), np.concatenate(after)
            rows.append({"terrain_class": cls, "mode": mode, "flights": flights, "flight_samples": samples,
                         "within": float(w.mean()) if w.size else None,
                         "within_after_5ms": float(a.mean()) if a.size else None})
    return rows


def best_step_seconds(make: Callable[[], NormalReactionObserver], travel: list[float], force: list[float]) -> float:
    """CPU seconds per sample of ``step`` on a fresh observer, best of three (the least disturbed)."""
    best = float("inf")
    for _ in range(3):
        step = make().step
        start = time.process_time()
        for z, f in zip(travel, force, strict=True):
            step(z, f)
        best = min(best, (time.process_time() - start) / len(travel))
    return best


def cpu_cost(samples: int = 20000) -> dict[str, Any]:
    """The live path's CPU per sample, ``kalman`` (before) and ``adaptive`` (after), back to back."""
    series = simulate("D", "active", EVALUATION_SEEDS[0], samples / RATE_HZ)
    travel, force = series.travel.tolist(), (series.force if series.force is not None else np.zeros(samples)).tolist()
    out: dict[str, Any] = {}
    for name in ("kalman", "adaptive"):
        estimator = EstimatorParams(name=name, noise_std=NOISE_M)
        best = best_step_seconds(lambda e=estimator: NormalReactionObserver(NOMINAL, "active", e, RATE_HZ),  # type: ignore[misc]
                                 travel, force)
        out[name] = {"us_per_sample": 1e6 * best, "core_pct_at_1khz": 100.0 * best * RATE_HZ}
    out["ratio"] = out["adaptive"]["us_per_sample"] / out["kalman"]["us_per_sample"]
    out["four_corners_core_pct"] = 4 * out["adaptive"]["core_pct_at_1khz"]
    return out


def run(quick: bool = False, duration_s: float | None = None, log: bool = True) -> dict[str, Any]:
    """Every table of this benchmark (JSON-ready)."""
    start = time.perf_counter()
    duration = duration_s or (6.0 if quick else 20.0)

    def say(text: str) -> None:
        if log:
            print(text, flush=True)

    seeds = EVALUATION_SEEDS[:1] if quick else EVALUATION_SEEDS
    rms_classes = ("D", "F") if quick else RMS_CLASSES
    cov_classes = ("D",) if quick else COVERAGE_CLASSES
    cases = CASES[:2] if quick else CASES
    result: dict[str, Any] = {
        "config": {"evaluation_seeds": list(seeds), "training_seeds": list(TRAINING_SEEDS), "duration_s": duration,
                   "noise_m": NOISE_M, "static_reaction_n": R_ZS, "estimator": dataclasses.asdict(EstimatorParams()),
                   "tuning_grid": [TUNING_GRID[0], TUNING_GRID[-1], len(TUNING_GRID)]},
        "rms": rms_table(duration, rms_classes, seeds, say),
        "cases": case_table(duration, cov_classes, seeds, cases, say),
        "flight": flight_table(duration, ("G",) if quick else ("F", "G", "H"), seeds),
        "cpu": cpu_cost(2000 if quick else 20000),
    }
    result["wall_s"] = time.perf_counter() - start
    return result


def print_table(result: dict[str, Any]) -> None:
    """The three tables and the CPU figures."""
    print(f"{'cls':<4}{'mode':<8}{'tuned q':>9}{'adaptive %':>11}{'x tuned':>8}{'1e10 x tuned':>13}{'x oracle':>9}")
    for r in result["rms"]:
        print(f"{r['terrain_class']:<4}{r['mode']:<8}{r['tuned_q']:>9.1e}{r['adaptive_pct']:>11.2f}"
              f"{r['ratio_tuned']:>8.3f}{r['ratio_fixed']:>13.3f}{r['ratio_oracle']:>9.2f}  {r['verdict']}")
    print(f"{'case':<22}{'cls':<4}{'mode':<8}{'RMS %':>7}{'x nominal':>10}{'coverage':>9}")
    for r in result["cases"]:
        if r.get("refused"):
            print(f"{r['case']:<22}{r['terrain_class']:<4}{r['mode']:<8} refused: {r['refused']}")
            continue
        ratio = "-" if r["ratio_nominal"] is None else f"{r['ratio_nominal']:.2f}"
        print(f"{r['case']:<22}{r['terrain_class']:<4}{r['mode']:<8}{r['rms_pct']:>7.2f}{ratio:>10}"
              f"{100 * r['coverage']:>8.1f}%  {r['mismatch_verdict']:<5}{r['coverage_verdict']}")
    for r in result["flight"]:
        if r["within"] is not None:
            print(f"in flight {r['terrain_class']} {r['mode']}: {r['flights']} flights, {r['flight_samples']} samples, "
                  f"{100 * r['within']:.1f} % within 3 % R_z,s of 0 N ({100 * (r['within_after_5ms'] or 0):.1f} % "
                  "from 5 ms after lift-off)")
    c = result["cpu"]
    print(f"live path per sample: kalman {c['kalman']['us_per_sample']:.1f} us, adaptive "
          f"{c['adaptive']['us_per_sample']:.1f} us ({c['ratio']:.1f}x); 4 corners at 1 kHz: "
          f"{c['four_corners_core_pct']:.0f} % of a core")


def cli(doc: str, run_it: Callable[..., dict[str, Any]], print_it: Callable[[dict[str, Any]], None]) -> None:
    """The command line of a bench with ``run(quick, duration)`` and ``print_table(result)``."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--duration", type=float, default=None, help="simulated seconds per drive")
    parser.add_argument("--json", default=None, help="write the result here")
    args = parser.parse_args()
    result = run_it(args.quick, args.duration)
    print_it(result)
    print(f"{result['wall_s']:.1f} s")
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1), encoding="utf-8")


def main() -> None:
    cli(__doc__ or "", run, print_table)


if __name__ == "__main__":
    main()
