"""Accelerometer fusion: R_z error fused and not fused, side by side, and the CPU it costs.

For each terrain class C-F, damping mode and evaluation seed, one drive (40 km/h, the
default corner, 1 kHz) is observed twice over the *same* travel samples (sigma_L 0.05 mm,
noise seed 1000 + s): by the default observer on the travel alone, and by the same
pipeline with ``fusion.enabled`` given the unsprung accelerometer
(:class:`~rz_model.physics.accelerometer.Accelerometer`: 100 ug/sqrt(Hz), a constant bias of
0.2 m/s^2, about 20 mg as from an uncalibrated MEMS part, noise seed 2000 + s). Both run
through :class:`~rz_model.pipelines.observer_pipeline.ObserverPipeline`, as the live node does.

R_z error: RMS over the samples published after a warm-up of :data:`WARM_UP_S` (the fused
filter learns the bias in its first 1.5 s; both are scored over the same samples), in N
and in % of R_z,s. Seeds: :data:`bench_observer.EVALUATION_SEEDS`; the fusion's tuning
comes from the sensor's data-sheet noise and was checked on seed 101's class D only.

In flight (true R_z = 0; classes G and H, both modes, the same seeds and sensors): the share of
in-flight samples published with an estimate within 3 % of R_z,s of 0 N (an unpublished one is a
miss), fused and on the travel alone (target :data:`bench.common.FLIGHT_TARGET` fused, issue
"Right on a real vehicle's parameters", item 5), the share of the published ones outside the fused
+-2 sigma; beside them, the share of in-flight samples published, of the drive left unpublished,
and the largest |L|. The default active plant has a 10 kN actuator; the active flights are run
again with the other actuator for comparison (the paper's ideal one, beside a limited default). The
ideal active plant (no force or stroke limit) swings the wheel by up to 0.9 m on class G and 2 m on
H: the input guard refuses |L| above ``input.travel_limit`` (0.5 m), and the estimate restarts after
each refusal, so its active in-flight share there measures the plant's missing bump stop as much as
the fusion.

CPU: the live per-sample path (one JointState's decoded values, and for fusion one
accelerometer value, through the pipeline's pairing) in microseconds per sample, fused
and not fused, on one core of this machine.

Usage: ``python -m bench.bench_fusion [--quick] [--duration S] [--active-force-limit N]`` (the active plant's actuator
limit; by default ``suspension.active_force_limit``'s, as in ``make bench``; 0 is eq 20's ideal actuator).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from typing import Any

import numpy as np

from bench.bench_observer import EVALUATION_SEEDS
from bench.common import FLIGHT_BAND, flight_starts, fmt
from rz_model.estimation.fusion import FusionParams
from rz_model.estimation.input_guard import InputLimits
from rz_model.estimation.observer import EstimatorParams
from rz_model.parameters.params import CornerParams, SuspensionParams
from rz_model.physics.accelerometer import Accelerometer, AccelerometerParams
from rz_model.physics.coupling import static_normal_reaction
from rz_model.physics.drive import drive
from rz_model.physics.scenario import Scenario
from rz_model.physics.sensor import SensorParams, TravelSensor
from rz_model.physics.terrain import TerrainParams
from rz_model.pipelines.observer_pipeline import ObserverPipeline, grid_stamps

__all__ = ["BIAS", "REALISTIC_FORCE_LIMIT", "TARGET", "WARM_UP_S", "actuator_name", "flight", "run"]

WARM_UP_S = 2.0
BIAS = 0.2  # m/s^2
NOISE_M = 5e-5
TARGET = ("D", 0.3)  # class D, at most 0.3 % of R_z,s RMS fused
#: A realistic active actuator's limit [N], about a production active suspension's per wheel (docs/model.md
#: "Active"): the in-flight rows are also given with it, beside the default's.
REALISTIC_FORCE_LIMIT = 10e3
_JOINT = "fl_suspension"


def _pipeline(corner: CornerParams, mode: str, fused: bool) -> ObserverPipeline:
    return ObserverPipeline(corner, mode, EstimatorParams(noise_std=NOISE_M), 1000.0, InputLimits(), _JOINT,
                            FusionParams(enabled=True) if fused else None)


def _rms(estimate: np.ndarray, truth: np.ndarray) -> float:
    return float(np.sqrt(np.mean((estimate - truth) ** 2)))


def cpu_per_sample(samples: int = 20_000) -> dict[str, float]:
    """Live per-sample cost [us]: ``sample`` not fused; ``imu`` then ``travel_paired`` fused (best of 3)."""
    corner = CornerParams()
    sc = Scenario(terrain=TerrainParams(length=samples / 1000.0 * 40 / 3.6 + 100.0, terrain_class="D", seed=101))
    tr = drive(sc, samples / 1000.0).trajectory
    travel = TravelSensor(SensorParams(noise_std=NOISE_M, seed=1101)).measure(tr.travel).tolist()
    accel = Accelerometer(AccelerometerParams(bias=BIAS, seed=2101), 1000.0, corner.gravity).measure(tr.a_u).tolist()
    stamps = [divmod(int(s), 1_000_000_000) for s in grid_stamps(samples, 1000.0)]
    names = [_JOINT]
    best = {"not_fused_us": float("inf"), "fused_us": float("inf")}
    for _ in range(3):  # interleaved repeats, the fastest of each: the machine is shared
        plain = _pipeline(corner, "passive", False)
        start = time.perf_counter()
        for (sec, ns), z in zip(stamps, travel, strict=True):
            plain.step(sec, ns, names, [z], [], 0.0)
        best["not_fused_us"] = min(best["not_fused_us"], 1e6 * (time.perf_counter() - start) / samples)
        fused = _pipeline(corner, "passive", True)
        start = time.perf_counter()
        for (sec, ns), z, a in zip(stamps, travel, accel, strict=True):
            fused.imu(sec, ns, a, 0.0)
            fused.travel_paired(sec, ns, names, [z], [], 0.0)
        best["fused_us"] = min(best["fused_us"], 1e6 * (time.perf_counter() - start) / samples)
    out = dict(best)
    out["ratio"] = out["fused_us"] / out["not_fused_us"]
    return out


def _observed(corner: CornerParams, cls: str, mode: str, seed: int, duration: float,
              force_limit: float | None = None) -> tuple[Any, Any, Any, ObserverPipeline]:
    """One drive observed on the travel alone and fused: (its trajectory, travel-only run, fused run, fused
    pipeline); ``force_limit``: the active actuator's (None: the default's; 0: eq 20's ideal one)."""
    suspension = (SuspensionParams(mode=mode) if force_limit is None
                  else SuspensionParams(mode=mode, active_force_limit=force_limit))
    base = Scenario(terrain=TerrainParams(length=duration * 40 / 3.6 + 100.0, terrain_class=cls, seed=seed),
                    suspension=suspension)
    tr = drive(base, duration).trajectory
    stamps = grid_stamps(tr.normal_reaction.size, 1000.0)
    travel = TravelSensor(SensorParams(noise_std=NOISE_M, seed=1000 + seed)).measure(tr.travel)
    accel = Accelerometer(AccelerometerParams(bias=BIAS, seed=2000 + seed), 1000.0, corner.gravity).measure(tr.a_u)
    force = None if mode == "passive" else tr.damper_force
    plain = _pipeline(corner, mode, False).run(stamps, travel, force)
    fused_pipe = _pipeline(corner, mode, True)
    return tr, plain, fused_pipe.run(stamps, travel, force, accel=accel), fused_pipe


def flight(classes: tuple[str, ...], seeds: tuple[int, ...], duration: float,
           force_limit: float | None = None, modes: tuple[str, ...] = ("passive", "active")) -> list[dict[str, Any]]:
    """Per class and mode: the share of in-flight samples (true R_z = 0, after the warm-up) published within
    FLIGHT_BAND x R_z,s of 0 N (an unpublished one is a miss), fused and on the travel alone."""
    corner = CornerParams()
    band = FLIGHT_BAND * static_normal_reaction(corner)
    rows = []
    for cls in classes:
        for mode in modes:
            fused_in, plain_in, outside, published, flights, refused, travel_max = [], [], [], [], 0, [], 0.0
            for seed in seeds:
                tr, plain, fused, _ = _observed(corner, cls, mode, seed, duration, force_limit)
                truth = tr.normal_reaction
                scored = np.arange(truth.size) >= round(WARM_UP_S * 1000)
                air = (truth == 0.0) & scored  # every in-flight sample after the warm-up, published or not
                flights += int(flight_starts(air).size)
                # The input guard refuses a travel beyond input.travel_limit (0.5 m), and the estimate restarts
                # after each refusal: the ideal active plant (no force or stroke limit) exceeds it on G and H.
                # A sample left unpublished counts as outside the band.
                refused.append(~fused.published[scored])
                travel_max = max(travel_max, float(np.max(np.abs(tr.travel))))
                fused_in.append(fused.published[air] & (np.abs(np.nan_to_num(fused.r_z[air], nan=np.inf)) <= band))
                plain_in.append(plain.published[air] & (np.abs(np.nan_to_num(plain.r_z[air], nan=np.inf)) <= band))
                both = air & fused.published
                outside.append(np.abs(fused.r_z[both]) > 2.0 * fused.sigma[both])
                published.append(fused.published[air])
            f, t, o, p = (np.concatenate(x) for x in (fused_in, plain_in, outside, published))
            rows.append({"terrain_class": cls, "mode": mode, "seeds": list(seeds), "flights": flights,
                         "flight_samples": int(f.size),
                         "fused_within": float(f.mean()) if f.size else None,
                         "travel_only_within": float(t.mean()) if t.size else None,
                         "fused_outside_2_sigma": float(o.mean()) if o.size else None,
                         "flight_published": float(p.mean()) if p.size else None,
                         "unpublished": float(np.concatenate(refused).mean()), "travel_max_m": travel_max})
    return rows


def run(quick: bool = False, duration_s: float | None = None, log: bool = True,
        active_force_limit: float | None = None) -> dict[str, Any]:
    """Fused and not fused per (class, mode), mean over seeds; the class-D target; the CPU per sample.

    ``active_force_limit``: the active plant's actuator limit [N] (None: the default actuator's; 0: eq 20's
    ideal one).
    """
    started = time.perf_counter()
    classes = ("D",) if quick else ("C", "D", "E", "F")
    seeds = EVALUATION_SEEDS[:1] if quick else EVALUATION_SEEDS
    duration = duration_s or (5.0 if quick else 60.0)
    corner = CornerParams()
    r_zs = static_normal_reaction(corner)
    per_run = []
    for cls in classes:
        for seed in seeds:
            for mode in ("passive", "active"):
                tr, plain, fused, fused_pipe = _observed(corner, cls, mode, seed, duration, active_force_limit)
                truth = tr.normal_reaction
                keep = plain.published & fused.published
                keep[:round(WARM_UP_S * 1000)] = False
                row = {"terrain_class": cls, "mode": mode, "seed": seed,
                       "not_fused_rms_n": _rms(plain.r_z[keep], truth[keep]),
                       "fused_rms_n": _rms(fused.r_z[keep], truth[keep]),
                       # the share of fused estimates whose +-2 sigma (the fused filter's) holds the truth
                       "fused_coverage": float(np.mean(np.abs(fused.r_z[keep] - truth[keep])
                                                       <= 2.0 * fused.sigma[keep])),
                       "fused_share": fused_pipe.observer.fused_samples / max(1, int(fused.published.sum())),
                       "bias_estimate": fused_pipe.observer.fused.bias if fused_pipe.observer.fused else None}
                per_run.append(row)
            if log:
                print(f"  fusion: class {cls} seed {seed} done, {time.perf_counter() - started:.0f} s", flush=True)
    rows = []
    for cls in classes:
        for mode in ("passive", "active"):
            members = [r for r in per_run if r["terrain_class"] == cls and r["mode"] == mode]
            fused_n = float(np.mean([m["fused_rms_n"] for m in members]))
            plain_n = float(np.mean([m["not_fused_rms_n"] for m in members]))
            rows.append({"terrain_class": cls, "mode": mode, "seeds": [m["seed"] for m in members],
                         "fused_rms_n": fused_n, "fused_rms_pct": 100.0 * fused_n / r_zs,
                         "fused_rms_pct_max": 100.0 * max(m["fused_rms_n"] for m in members) / r_zs,
                         "not_fused_rms_n": plain_n, "not_fused_rms_pct": 100.0 * plain_n / r_zs,
                         "ratio": fused_n / plain_n,
                         "fused_coverage": float(np.mean([m["fused_coverage"] for m in members]))})
    targets = [{"mode": r["mode"], "value": r["fused_rms_pct"], "target": TARGET[1],
                "verdict": "PASS" if r["fused_rms_pct"] <= TARGET[1] else "MISS"}
               for r in rows if r["terrain_class"] == TARGET[0]]
    cpu = cpu_per_sample(5_000 if quick else 20_000)
    flight_classes = ("G",) if quick else ("G", "H")
    flights = flight(flight_classes, seeds, duration, active_force_limit)
    # Beside the default actuator's, the active plant's flights with the other one (unless one was given): the
    # paper's ideal actuator beside a limited default, a realistic one beside the ideal.
    other = 0.0 if SuspensionParams().active_force_limit > 0.0 else REALISTIC_FORCE_LIMIT
    beside = (flight(flight_classes, seeds, duration, other, ("active",)) if active_force_limit is None else [])
    return {"flight": flights, "flight_other_actuator": {"active_force_limit_n": other, "flight": beside},
            "config": {"classes": list(classes), "seeds": list(seeds), "duration_s": duration, "noise_m": NOISE_M,
                       "rate_hz": 1000.0, "accel_bias_m_s2": BIAS, "accel": dataclasses.asdict(AccelerometerParams()),
                       "fusion": dataclasses.asdict(FusionParams(enabled=True)), "warm_up_s": WARM_UP_S,
                       "static_reaction_n": r_zs,
                       "active_force_limit_n": (SuspensionParams().active_force_limit if active_force_limit is None
                                                else active_force_limit)},
            "rows": rows, "per_run": per_run, "targets": targets, "cpu": cpu,
            "wall_s": time.perf_counter() - started}


def actuator_name(force_limit: float) -> str:
    """How a table names the active plant's actuator of ``force_limit`` [N] (0: eq 20's, unlimited)."""
    return "the ideal actuator" if force_limit == 0.0 else f"a {force_limit / 1e3:g} kN actuator"


def print_table(result: dict[str, Any]) -> None:
    """One line per (class, mode): not fused, fused, their ratio; then the CPU per sample."""
    print(f"{'cls':<5}{'mode':<9}{'not fused %':>12}{'fused %':>9}{'fused N':>9}{'fused/not':>10}{'in 2 sigma':>11}")
    for r in result["rows"]:
        print(f"{r['terrain_class']:<5}{r['mode']:<9}{r['not_fused_rms_pct']:>12.3f}{r['fused_rms_pct']:>9.3f}"
              f"{r['fused_rms_n']:>9.1f}{r['ratio']:>10.3f}{100 * r['fused_coverage']:>10.1f}%")
    other = result["flight_other_actuator"]
    for r, actuator in [*((r, "") for r in result["flight"]),
                        *((r, ", " + actuator_name(other["active_force_limit_n"])) for r in other["flight"])]:
        if r["flight_samples"]:
            pct = {k: fmt(None if r[k] is None else 100.0 * r[k], ".1f") for k in
                   ("fused_within", "travel_only_within", "fused_outside_2_sigma", "flight_published", "unpublished")}
            print(f"in flight {r['terrain_class']} {r['mode']}{actuator}: {r['flights']} flights, "
                  f"{r['flight_samples']} samples, "
                  f"within 3 % of R_z,s: fused {pct['fused_within']} %, travel only {pct['travel_only_within']} %; "
                  f"{pct['flight_published']} % of them published, {pct['fused_outside_2_sigma']} % of those outside "
                  f"the fused 2 sigma; {pct['unpublished']} % of the drive unpublished, |L| up to "
                  f"{r['travel_max_m']:.2f} m")
    cpu = result["cpu"]
    print(f"CPU per sample: not fused {cpu['not_fused_us']:.1f} us, fused {cpu['fused_us']:.1f} us "
          f"({cpu['ratio']:.2f}x)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--duration", type=float, default=None, help="simulated seconds per run")
    parser.add_argument("--json", default=None, help="write the result here")
    parser.add_argument("--active-force-limit", type=float, default=None,
                        help="the active plant's actuator limit [N] (default: suspension.active_force_limit's "
                        "default); 0: eq 20's ideal actuator")
    args = parser.parse_args()
    result = run(quick=args.quick, duration_s=args.duration, active_force_limit=args.active_force_limit)
    print_table(result)
    for t in result["targets"]:
        print(t)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(result, f, indent=1)


if __name__ == "__main__":
    main()
