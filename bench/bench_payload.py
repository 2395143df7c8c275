"""A payload the observer is not told about: the static load found online, before and after, in one run.

Each drive is ``bench_rough``'s (40 km/h, Norfolk sandy loam, 1 kHz, sigma_L 0.05 mm, the
unilateral plant, evaluation seeds), with the true sprung mass ``(1 + payload)`` x nominal and
the observer built on the nominal corner. Figures, side by side:

* **before**: the sensor zeroed at the true ride height (``plant.travel_zero: true_ride_height``)
  and no static load (``estimator.static_load_window: 0``), as the observer ran until now;
* **zero only**: the sensor zeroed at the nominal-load ride height, as vehicles calibrate it, and
  no static load;
* **after**: that zero and the static load found online (the defaults).

Per payload, class and mode: the R_z RMS after ``SETTLED_S`` (10 s) against the nominal-mass
figure of the same estimator, the +-2 sigma coverage over the same samples, and the static load's
convergence: the time after which R_z,s stays within 2 % of the truth, driving, and at rest (the
vehicle switched on loaded, standing). Targets (payload -20 % to +30 %, classes C-E): 2 % within
10 s driving and 2 s at rest; RMS <= 1.2x nominal; coverage 93-97 %. Also the live path's cost
per sample with and without the static load, back to back.

Usage: ``python -m bench.bench_payload [--quick] [--duration S] [--json FILE]``.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from bench import bench_rough
from rz_model.estimation.observer import EstimatorParams, NormalReactionObserver
from rz_model.estimation.static_load import StaticLoadEstimator
from rz_model.physics.plant import PlantParams
from rz_model.physics.sensor import SensorParams, TravelSensor

HERE = Path(__file__).resolve().parent

__all__ = ["PAYLOADS", "run"]

PAYLOADS = (-0.2, -0.1, 0.1, 0.2, 0.3)
CLASSES = ("C", "D", "E")
SETTLED_S = 10.0
TOLERANCE = 0.02  # of the true R_z,s
RMS_TARGET = 1.2
COVERAGE_TARGET = (0.93, 0.97)
VARIANTS = {"before": ("true_ride_height", 0.0), "zero only": ("nominal_load", 0.0), "after": ("nominal_load", 10.0)}
NOMINAL = bench_rough.NOMINAL
R_ZS = bench_rough.R_ZS


def _settled_time(error: np.ndarray, bound: float, rate_hz: float) -> float | None:
    """Seconds after which |error| stays within ``bound`` (None: not by the end)."""
    outside = np.flatnonzero(~(np.abs(error) <= bound))
    if outside.size == 0:
        return 0.0
    return None if outside[-1] == error.size - 1 else (outside[-1] + 1) / rate_hz


def _scored(cls: str, mode: str, payload: float, variant: str, duration: float) -> tuple[np.ndarray, np.ndarray]:
    """(errors, inside +-2 sigma) after SETTLED_S, over the evaluation seeds."""
    zero, window = VARIANTS[variant]
    case = bench_rough.Case(f"{payload:+.0%}", PlantParams(sprung_mass_scale=1.0 + payload, travel_zero=zero))
    errs, inside = [], []
    for seed in bench_rough.EVALUATION_SEEDS:
        series = bench_rough.simulate(cls, mode, seed, duration, case)
        err, sigma, keep = bench_rough.observe(series, mode, EstimatorParams(noise_std=bench_rough.NOISE_M,
                                                                             static_load_window=window))
        late = np.flatnonzero(keep) >= SETTLED_S * series.rate_hz
        errs.append(err[late])
        inside.append(np.abs(err[late]) <= 2.0 * sigma[late])
    return np.concatenate(errs), np.concatenate(inside)


def _convergence(cls: str, mode: str, payload: float, duration: float) -> dict[str, Any]:
    """Time to 2 % of the true R_z,s, driving (worst seed) and at rest, with the static load's error at 10 s."""
    truth = R_ZS + payload * NOMINAL.sprung_mass * NOMINAL.gravity
    plant = PlantParams(sprung_mass_scale=1.0 + payload)
    estimator = EstimatorParams(noise_std=bench_rough.NOISE_M)
    times, at_settled = [], []
    for seed in bench_rough.EVALUATION_SEEDS:
        series = bench_rough.simulate(cls, mode, seed, duration, bench_rough.Case("payload", plant))
        est = StaticLoadEstimator.from_estimator(NOMINAL, series.rate_hz, estimator)
        excess, _ = est.run(series.travel, series.force)
        error = R_ZS + np.asarray(excess) - truth
        times.append(_settled_time(error, TOLERANCE * truth, series.rate_hz))
        at_settled.append(float(error[round(SETTLED_S * series.rate_hz) - 1]))
    rest = TravelSensor(SensorParams(noise_std=bench_rough.NOISE_M, seed=7), bench_rough.RATE_HZ,
                        plant.travel_offset(NOMINAL)).measure(np.zeros(round(5.0 * bench_rough.RATE_HZ)))
    standing = StaticLoadEstimator.from_estimator(NOMINAL, bench_rough.RATE_HZ, estimator)
    rest_excess, _ = standing.run(rest)
    worst = None if any(t is None for t in times) else max(t for t in times if t is not None)
    return {"driving_s": worst, "at_rest_s": _settled_time(R_ZS + np.asarray(rest_excess) - truth,
                                                           TOLERANCE * truth, bench_rough.RATE_HZ),
            "error_at_10s_pct": [100 * e / truth for e in at_settled]}


def payload_table(duration: float, classes: tuple[str, ...], payloads: tuple[float, ...], say: Any,
                  modes: tuple[str, ...] = bench_rough.MODES) -> list[dict[str, Any]]:
    """Per class, mode, payload and variant: RMS ratio to nominal, coverage; and the convergence (after only)."""
    rows = []
    for cls in classes:
        for mode in modes:
            nominal = {v: float(np.sqrt(np.mean(_scored(cls, mode, 0.0, v, duration)[0] ** 2))) for v in VARIANTS}
            for payload in payloads:
                row: dict[str, Any] = {"terrain_class": cls, "mode": mode, "payload": payload}
                for variant in VARIANTS:
                    err, inside = _scored(cls, mode, payload, variant, duration)
                    rms = float(np.sqrt(np.mean(err**2)))
                    row[variant] = {"rms_pct": 100 * rms / R_ZS, "ratio_nominal": rms / nominal[variant],
                                    "coverage": float(inside.mean())}
                row["convergence"] = _convergence(cls, mode, payload, duration)
                after, conv = row["after"], row["convergence"]
                lo, hi = COVERAGE_TARGET
                row["verdicts"] = {
                    "rms": "PASS" if after["ratio_nominal"] <= RMS_TARGET else "MISS",
                    "coverage": "PASS" if lo <= after["coverage"] <= hi else "MISS",
                    "driving": "PASS" if conv["driving_s"] is not None and conv["driving_s"] <= 10.0 else "MISS",
                    "at_rest": "PASS" if conv["at_rest_s"] is not None and conv["at_rest_s"] <= 2.0 else "MISS"}
                rows.append(row)
            say(f"  payload: {cls} {mode} done")
    return rows


def cpu_cost(samples: int) -> dict[str, float]:
    """The live path (``step``) per sample [us], without and with the static load, best of three."""
    series = bench_rough.simulate("D", "active", bench_rough.EVALUATION_SEEDS[0], samples / bench_rough.RATE_HZ)
    assert series.force is not None
    travel, force = series.travel.tolist(), series.force.tolist()
    out = {}
    for label, window in (("without_us", 0.0), ("with_us", 10.0)):
        estimator = EstimatorParams(noise_std=bench_rough.NOISE_M, static_load_window=window)
        out[label] = 1e6 * bench_rough.best_step_seconds(
            lambda e=estimator: NormalReactionObserver(NOMINAL, "active", e, bench_rough.RATE_HZ),  # type: ignore[misc]
            travel, force)
    out["ratio"] = out["with_us"] / out["without_us"]
    return out


def run(quick: bool = False, duration_s: float | None = None, log: bool = True) -> dict[str, Any]:
    """Every table of this benchmark (JSON-ready)."""
    start = time.perf_counter()
    duration = duration_s or (12.0 if quick else 30.0)

    def say(text: str) -> None:
        if log:
            print(text, flush=True)

    result = {"config": {"duration_s": duration, "settled_s": SETTLED_S, "tolerance": TOLERANCE,
                         "evaluation_seeds": list(bench_rough.EVALUATION_SEEDS)},
              "payload": payload_table(duration, ("D",) if quick else CLASSES, (0.3,) if quick else PAYLOADS, say,
                                       ("passive",) if quick else bench_rough.MODES),
              "cpu": cpu_cost(2000 if quick else 20000)}
    result["wall_s"] = time.perf_counter() - start
    return result


def print_table(result: dict[str, Any]) -> None:
    """The payload table and the cost."""
    print(f"{'cls':<4}{'mode':<8}{'payload':>8} | {'before x nom':>12}{'cov':>6} | {'zero only':>10}{'cov':>6} | "
          f"{'after x nom':>11}{'cov':>6} | {'to 2 % driving':>14}{'at rest':>8}")
    for r in result["payload"]:
        c = r["convergence"]
        driving = "never" if c["driving_s"] is None else f"{c['driving_s']:.1f} s"
        rest = "never" if c["at_rest_s"] is None else f"{c['at_rest_s']:.2f} s"
        cells = " | ".join(f"{r[v]['ratio_nominal']:>{w}.2f}{100 * r[v]['coverage']:>5.0f}%"
                           for v, w in (("before", 12), ("zero only", 10), ("after", 11)))
        print(f"{r['terrain_class']:<4}{r['mode']:<8}{r['payload']:>+8.0%} | {cells} | {driving:>14}{rest:>8}  "
              + " ".join(f"{k} {v}" for k, v in r["verdicts"].items()))
    c = result["cpu"]
    print(f"live path per sample: {c['without_us']:.1f} us without the static load, {c['with_us']:.1f} us with "
          f"({c['ratio']:.2f}x)")


def main() -> None:
    bench_rough.cli(__doc__ or "", run, print_table)


if __name__ == "__main__":
    main()
