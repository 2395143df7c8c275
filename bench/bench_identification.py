"""The suspension identified online from a body accelerometer: a mis-set spring or damper, before and after.

Each drive is ``bench_rough``'s (40 km/h, Norfolk sandy loam, 1 kHz, sigma_L 0.05 mm, the unilateral
plant, evaluation seeds 101 and 102, a body accelerometer of 100 ug/sqrt(Hz)), ``DURATION_S`` long, with the
true plant of each case of :data:`CASES` and the observer built on the nominal corner. Side by side,
on the same samples after ``SETTLED_S`` (30 s):

* **nominal**: the nominal plant, no identification (the reference of every ratio);
* **untold**: the case's plant, no identification (the mismatch table's figure);
* **identified**: the case's plant, ``identification.enabled``.

Per case, class and mode: each RMS and its ratio to nominal, the identified run's +-2 sigma coverage, and
each identified quantity's error against the plant's at 5, 10, 20, 30 and 60 s (with its 1-sigma).
Targets (issue 22): the identified values within 3 % of the plant's; with identification on and the
spring +-10 % or the damper 1:2 mis-set, R_z within 1.2x nominal after 30 s on class D; the active
spring +-10 % within 1.5x nominal. Also the live path's cost per sample with and without identification.

**Declared tolerances** (``corner.*_tolerance``, :mod:`rz_model.estimation.tolerance`): on class D, with
:data:`TOLERANCES` declared (10 % on m_s, m_u and K_s, 20 % on C_s), each mismatch case of the rough
section that lies within them (at their edge, or the nominal plant) gives its +-2 sigma coverage and
mean sigma after ``SETTLED_S``, without and with identification (target 93-97 % in every row).

Usage: ``python -m bench.bench_identification [--quick] [--duration S] [--json FILE]``.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from bench import bench_rough
from rz_model.errors import ParameterError
from rz_model.estimation.identification import IdentificationParams
from rz_model.estimation.input_guard import InputLimits
from rz_model.estimation.observer import EstimatorParams, NormalReactionObserver
from rz_model.parameters.params import SuspensionMode
from rz_model.physics.plant import PlantParams
from rz_model.pipelines.observer_pipeline import ObserverPipeline, grid_stamps

__all__ = ["CASES", "TOLERANCES", "run", "summary"]

CASES = (
    bench_rough.Case("K_s +10 %", PlantParams(stiffness_scale=1.1)),
    bench_rough.Case("K_s -10 %", PlantParams(stiffness_scale=0.9)),
    bench_rough.Case("damper 1:2", PlantParams(damper_rebound_ratio=2.0)),
    bench_rough.Case("C_s -20 %", PlantParams(damping_scale=0.8)),
    bench_rough.Case("nominal"),
)
CLASSES = ("C", "D", "E")
DURATION_S = 60.0
SETTLED_S = 30.0  # or half the drive, if shorter (--quick)
CHECKPOINTS_S = (5.0, 10.0, 20.0, 30.0, 60.0)
VALUE_TARGET = 0.03
RMS_TARGET = {"passive": 1.2, "active": 1.2}
ACTIVE_SPRING_TARGET = 1.5  # item 4: the active spring +-10 %
COVERAGE_TARGET = (0.93, 0.97)
ON = IdentificationParams(enabled=True)
TOLERANCES = {"sprung_mass_tolerance": 0.1, "unsprung_mass_tolerance": 0.1, "suspension_stiffness_tolerance": 0.1,
              "suspension_damping_tolerance": 0.2}
WITHIN = ("nominal", "m_s +10 %", "m_s -10 %", "m_u +10 %", "m_u -10 %", "K_s +10 %", "K_s -10 %", "C_s +20 %",
          "C_s -20 %")  # the rough section's cases within TOLERANCES
ESTIMATOR = EstimatorParams(noise_std=bench_rough.NOISE_M)


def _settled(series: bench_rough.Series) -> int:
    """The first sample scored: ``SETTLED_S`` into the drive, or half-way through a shorter one."""
    return round(min(SETTLED_S, 0.5 * series.truth.size / series.rate_hz) * series.rate_hz)


def _truth(plant: PlantParams) -> dict[str, float]:
    true = plant.true_corner(bench_rough.NOMINAL)
    c_c, c_r = true.damper_coefficients(plant.damper_rebound_ratio)
    return {"sprung_mass": true.sprung_mass, "suspension_stiffness": true.suspension_stiffness,
            "damping_compression": c_c, "damping_rebound": c_r}


def _identified(series: bench_rough.Series, mode: str, plant: PlantParams,
                checkpoints: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray, list[dict[str, Any]]]:
    """The identified run, in stretches that end at each checkpoint: (error, sigma) of every published sample
    after ``SETTLED_S``, and the identification's state at each checkpoint."""
    pipeline = ObserverPipeline(series.scenario.corner, mode, ESTIMATOR, series.rate_hz, InputLimits(),
                                "fl_suspension", identification=ON)
    stamps = grid_stamps(series.truth.size, series.rate_hz)
    truth = _truth(plant)
    ends = [min(series.truth.size, round(t * series.rate_hz)) for t in checkpoints if t * series.rate_hz
            <= series.truth.size]
    parts, states, start = [], [], 0
    for end in ends:
        force = None if series.force is None else series.force[start:end]
        parts.append(pipeline.run(stamps[start:end], series.travel[start:end], force,
                                  body_accel=series.body_accel[start:end]))
        result = pipeline.observer.identified
        assert result is not None
        states.append({"t_s": end / series.rate_hz, "converged": result.converged, "learnt": result.learnt,
                       "error": {n: v / truth[n] - 1.0 for n, v in zip(result.names, result.values, strict=True)},
                       "sigma": {n: s / truth[n] for n, s in zip(result.names, result.sigmas, strict=True)}})
        start = end
    published = np.concatenate([p.published for p in parts])
    r_z, sigma = np.concatenate([p.r_z for p in parts]), np.concatenate([p.sigmas for p in parts])
    keep = published.copy()
    keep[:_settled(series)] = False
    return (r_z - series.truth[:r_z.size])[keep], sigma[keep], states


def _scored(series: bench_rough.Series, mode: str) -> np.ndarray:
    """The error of a run without identification on the published samples after ``SETTLED_S``."""
    err, _, keep = bench_rough.observe(series, mode, ESTIMATOR)
    return err[np.flatnonzero(keep) >= _settled(series)]


def _rms(errors: list[np.ndarray]) -> float:
    return float(np.sqrt(np.mean(np.concatenate(errors) ** 2)))


def identification_table(duration: float, classes: tuple[str, ...], seeds: tuple[int, ...],
                         cases: tuple[bench_rough.Case, ...], modes: tuple[str, ...], say: Any) -> list[dict[str, Any]]:
    """Per case, class and mode: nominal, untold and identified RMS after ``SETTLED_S``, coverage, the values."""
    rows = []
    checkpoints = tuple(sorted({t for t in CHECKPOINTS_S if t < duration} | {duration}))  # and the drive's end
    for case in cases:
        for cls in classes:
            for mode in modes:
                nominal, untold, told, inside, states = [], [], [], [], []
                try:
                    for seed in seeds:
                        nominal.append(_scored(bench_rough.simulate(cls, mode, seed, duration), mode))
                        series = bench_rough.simulate(cls, mode, seed, duration, case)
                        untold.append(_scored(series, mode))
                        err, sig, state = _identified(series, mode, case.plant, checkpoints)
                        told.append(err)
                        inside.append(np.abs(err) <= 2.0 * sig)
                        states.append(state)
                except ParameterError as refused:
                    rows.append({"case": case.name, "terrain_class": cls, "mode": mode, "refused": str(refused)})
                    continue
                reference = _rms(nominal)
                at_settled = [s for per_seed in states for s in per_seed if s["t_s"] == SETTLED_S]
                worst = max((abs(e) for s in at_settled for e in s["error"].values()), default=None)
                ratio = _rms(told) / reference
                spring = mode == "active" and case.name.startswith("K_s")
                target = ACTIVE_SPRING_TARGET if spring else RMS_TARGET[mode]
                coverage = float(np.mean(np.concatenate(inside)))
                lo, hi = COVERAGE_TARGET
                rows.append({
                    "case": case.name, "terrain_class": cls, "mode": mode,
                    "nominal_pct": 100 * reference / bench_rough.R_ZS,
                    "untold_pct": 100 * _rms(untold) / bench_rough.R_ZS, "untold_ratio": _rms(untold) / reference,
                    "identified_pct": 100 * _rms(told) / bench_rough.R_ZS, "identified_ratio": ratio,
                    "coverage": coverage, "checkpoints": states[0], "worst_value_error_at_settled": worst,
                    "verdicts": {"rms": ("PASS" if ratio <= target else "MISS") if cls == "D" else "",
                                 "values": "" if worst is None else ("PASS" if worst <= VALUE_TARGET else "MISS"),
                                 "coverage": "PASS" if lo <= coverage <= hi else "MISS"},
                    "rms_target": target})
            say(f"  identification: {case.name} {cls} done")
    return rows


def tolerance_table(duration: float, seeds: tuple[int, ...], names: tuple[str, ...], modes: tuple[str, ...],
                    say: Any) -> list[dict[str, Any]]:
    """Class D, :data:`TOLERANCES` declared: per case and mode, the coverage and mean sigma after ``SETTLED_S``,
    without and with identification."""
    rows = []
    cases = [c for c in bench_rough.CASES if c.name in names]
    for case in cases:
        for mode in modes:
            row: dict[str, Any] = {"case": case.name, "mode": mode}
            try:
                runs = [bench_rough.simulate("D", mode, seed, duration, case) for seed in seeds]
            except ParameterError as refused:
                rows.append({**row, "refused": str(refused)})
                continue
            for label, identification in (("not_identified", None), ("identified", ON)):
                inside, sigmas, errors = [], [], []
                for series in runs:
                    corner = dataclasses.replace(series.scenario.corner, **TOLERANCES)
                    declared = dataclasses.replace(series, scenario=dataclasses.replace(series.scenario, corner=corner))
                    err, sig, keep = bench_rough.observe(declared, mode, ESTIMATOR, identification)
                    late = np.flatnonzero(keep) >= _settled(series)
                    inside.append(np.abs(err[late]) <= 2.0 * sig[late])
                    sigmas.append(sig[late])
                    errors.append(err[late])
                coverage = float(np.mean(np.concatenate(inside)))
                lo, hi = COVERAGE_TARGET
                row[label] = {"coverage": coverage, "sigma_pct": 100 * float(np.mean(np.concatenate(sigmas))) /
                              bench_rough.R_ZS, "rms_pct": 100 * _rms(errors) / bench_rough.R_ZS,
                              "verdict": "PASS" if lo <= coverage <= hi else "MISS"}
            rows.append(row)
        say(f"  identification: tolerances, {case.name} done")
    return rows


def cpu_cost(samples: int) -> dict[str, float]:
    """The live path (``step`` with a body sample) per sample [us], without and with identification, best of three."""
    series = bench_rough.simulate("D", "passive", bench_rough.EVALUATION_SEEDS[0], samples / bench_rough.RATE_HZ)
    travel, body = series.travel.tolist(), series.body_accel.tolist()
    out = {}
    for label, params in (("without_us", None), ("with_us", ON)):
        best = float("inf")
        for _ in range(3):
            step = NormalReactionObserver(bench_rough.NOMINAL, SuspensionMode.PASSIVE, ESTIMATOR, bench_rough.RATE_HZ,
                                          identification=params).step
            begin = time.process_time()
            for z, a in zip(travel, body, strict=True):
                step(z, 0.0, body_accel=a)
            best = min(best, (time.process_time() - begin) / len(travel))
        out[label] = 1e6 * best
    out["ratio"] = out["with_us"] / out["without_us"]
    return out


def run(quick: bool = False, duration_s: float | None = None, log: bool = True) -> dict[str, Any]:
    """Every table of this benchmark (JSON-ready)."""
    start = time.perf_counter()
    duration = duration_s or (8.0 if quick else DURATION_S)

    def say(text: str) -> None:
        if log:
            print(text, flush=True)

    seeds = bench_rough.EVALUATION_SEEDS[:1] if quick else bench_rough.EVALUATION_SEEDS
    result = {"config": {"duration_s": duration, "settled_s": min(SETTLED_S, 0.5 * duration),
                         "evaluation_seeds": list(seeds),
                         "identification": {k: getattr(ON, k) for k in ("window", "rate_window", "min_rate", "update",
                                                                        "converged")}},
              "identification": identification_table(duration, ("D",) if quick else CLASSES, seeds,
                                                     CASES[:1] if quick else CASES,
                                                     ("active",) if quick else bench_rough.MODES, say),
              "tolerances": tolerance_table(duration, seeds, WITHIN[5:6] if quick else WITHIN,
                                            ("active",) if quick else bench_rough.MODES, say),
              "cpu": cpu_cost(2000 if quick else 20000)}
    result["config"]["tolerances"] = TOLERANCES
    result["wall_s"] = time.perf_counter() - start
    return result


def summary(result: dict[str, Any]) -> list[tuple[str, float | None, str, str, float | None, str]]:
    """The section's summary lines: (figure, value, unit, against, ratio, verdict)."""
    lines: list[tuple[str, float | None, str, str, float | None, str]] = []
    after = f"{result['config']['settled_s']:g} s"
    for r in result["identification"]:
        where = f"{r['case']}, {r['terrain_class']} {r['mode']}"
        if r.get("refused"):
            lines.append((f"{where}: refused by the simulator", None, "", r["refused"], None, ""))
            continue
        v = r["verdicts"]
        lines.append((f"{where}: RMS after {after}, identified", r["identified_pct"], "% R_z,s",
                      f"x nominal (target {r['rms_target']:g} on class D)", r["identified_ratio"], v["rms"]))
        lines.append((f"{where}: RMS after {after}, not identified", r["untold_pct"], "% R_z,s", "x nominal",
                      r["untold_ratio"], ""))
        lines.append((f"{where}: within 2 sigma, identified", 100 * r["coverage"], "%", "target 93-97 %", None,
                      v["coverage"]))
        if r["worst_value_error_at_settled"] is not None:
            lines.append((f"{where}: worst identified value at {after}", 100 * r["worst_value_error_at_settled"], "%",
                          "of the plant's (target 3 %)", r["worst_value_error_at_settled"] / VALUE_TARGET,
                          v["values"]))
    for r in result["tolerances"]:
        where = f"{r['case']}, D {r['mode']}, tolerances declared"
        if r.get("refused"):
            lines.append((f"{where}: refused by the simulator", None, "", r["refused"], None, ""))
            continue
        for label in ("not_identified", "identified"):
            x = r[label]
            lines.append((f"{where}: within 2 sigma, {label.replace('_', ' ')}", 100 * x["coverage"], "%",
                          "target 93-97 %", None, x["verdict"]))
    c = result["cpu"]
    lines.append(("live path per sample with identification", c["with_us"], "us", "x without", c["ratio"], ""))
    return lines


def print_table(result: dict[str, Any]) -> None:
    """The table, each case's values against time, and the cost."""
    print(f"{'case':<12}{'cls':<4}{'mode':<8}{'nominal %':>10}{'untold x':>9}{'ident. x':>9}{'cov':>6}  values")
    for r in result["identification"]:
        if r.get("refused"):
            print(f"{r['case']:<12}{r['terrain_class']:<4}{r['mode']:<8} refused: {r['refused']}")
            continue
        track = "; ".join(f"{s['t_s']:.0f} s " + " ".join(f"{100 * e:+.2f}" for e in s["error"].values())
                          for s in r["checkpoints"])
        print(f"{r['case']:<12}{r['terrain_class']:<4}{r['mode']:<8}{r['nominal_pct']:>10.2f}{r['untold_ratio']:>9.2f}"
              f"{r['identified_ratio']:>9.2f}{100 * r['coverage']:>5.1f}%  {track}  "
              + " ".join(f"{k} {x}" for k, x in r["verdicts"].items() if x))
    print(f"declared tolerances {result['config']['tolerances']}, class D, after {result['config']['settled_s']:g} s: "
          "coverage (mean sigma)")
    for r in result["tolerances"]:
        if r.get("refused"):
            print(f"  {r['case']:<12}{r['mode']:<8} refused")
            continue
        cells = "  ".join(f"{label} {100 * r[label]['coverage']:.1f} % ({r[label]['sigma_pct']:.2f} %, RMS "
                          f"{r[label]['rms_pct']:.2f} %) {r[label]['verdict']}" for label in ("not_identified",
                                                                                            "identified"))
        print(f"  {r['case']:<12}{r['mode']:<8}{cells}")
    c = result["cpu"]
    print(f"live path per sample: {c['without_us']:.1f} us without identification, {c['with_us']:.1f} us with "
          f"({c['ratio']:.2f}x)")


def main() -> None:
    bench_rough.cli(__doc__ or "", run, print_table)


if __name__ == "__main__":
    main()
