"""The benchmark runner behind ``make bench``: accuracy, simulation and analysis throughput, latency.

Each section measures its figures in this run, beside their reference in the same run,
and the table shows every figure as a raw value and as a ratio (to its reference, or to
its target), with PASS or MISS where the issue sets a target. The whole result is
written as JSON to ``bench/results/<UTC time>.json``. The summary lines of the sections run
are folded into ``latest.json`` (committed, ``bench/tables.py``), and a full-length run into the
repository's ``bench/results`` rewrites the tables of ``docs/performance.md`` from it.

Usage: ``python -m bench.run [--quick] [--sections NAME,...] [--results-dir DIR]``. The default
sections are ``SECTIONS``; ``bench/extra.py``'s (soak, bridge, sweep, stages, status, gaps, bag_write,
corner_axis) run only when named, or all with ``--sections extra``.
``--quick`` runs a tiny version of each section (well under a minute) and is what the smoke test runs.

The ``latency`` section is ``bench/bench_latency.py``'s ``run(quick: bool) -> dict`` when
that module exists; otherwise it is skipped with a note.
"""

from __future__ import annotations

import argparse
import datetime as dt
import importlib
import json
import math
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from bench import (
    bench_alarms,
    bench_analyze,
    bench_fig13,
    bench_fusion,
    bench_graph,
    bench_identification,
    bench_lockstep,
    bench_model,
    bench_observer,
    bench_payload,
    bench_rough,
    extra,
    tables,
)
from bench.common import FLIGHT_TARGET, Line, verdict

HERE = Path(__file__).resolve().parent

SECTIONS = ("accuracy", "rough", "payload", "identification", "fig13", "alarms", "fusion", "simulation", "analysis",
            "latency", "graph", "lockstep")
LOCKSTEP_SECONDS = {False: 20.0, True: 1.0}  # simulated seconds of each lockstep drive
ANALYSIS_SECONDS = {False: 300.0, True: 5.0}  # one corner at 1 kHz; `bench_analyze.py 3600` runs an hour


def _accuracy_lines(acc: dict[str, Any]) -> list[Line]:
    lines: list[Line] = []
    units = {"rms_pct": "% R_z,s", "p99_pct": "% R_z,s", "lag_ms": "ms", "recall": "-", "precision": "-",
             "delay_median_ms": "ms"}
    scored = bench_observer.TARGET_SETTING["estimator"]  # the default estimator
    for t in acc["targets"]:
        name = f"{t['mode']} D {scored} {t['metric']}"
        target = f"target {t['op']} {t['target']:g}"
        value = t["value"]
        ratio = value / t["target"] if value is not None and t["target"] else None
        lines.append(Line("accuracy", name, value, units[t["metric"]], target, ratio, t["verdict"]))
        if t["metric"] in ("rms_pct", "p99_pct") and t.get("finite_difference") is not None:
            lines.append(Line("accuracy", f"{t['mode']} D finite_difference {t['metric']}", t["finite_difference"],
                              units[t["metric"]], f"x {scored}", t["finite_difference"] / value, ""))
        if t.get("oracle") is not None:
            lines.append(Line("accuracy", f"{t['mode']} D oracle floor {t['metric']}", t["oracle"], units[t["metric"]],
                              f"{scored} / oracle", value / t["oracle"] if t["oracle"] else None, ""))
        if t.get("fresh_value") is not None:
            lines.append(Line("accuracy", f"{t['mode']} D {scored} {t['metric']}, alarm not already on",
                              t["fresh_value"], units[t["metric"]], target, t["fresh_value"] / t["target"], ""))
        if "class_e_value" in t:
            e_value = t["class_e_value"]
            lines.append(Line("accuracy",
                              f"{t['mode']} E {scored} {t['metric']} ({t['class_e_true_crossings']} crossings)",
                              e_value, units[t["metric"]], target,
                              e_value / t["target"] if e_value is not None and t["target"] else None,
                              t["class_e_verdict"]))
            if t.get("class_e_fresh_value") is not None:
                lines.append(Line("accuracy", f"{t['mode']} E {scored} {t['metric']}, alarm not already on",
                                  t["class_e_fresh_value"], units[t["metric"]], target,
                                  t["class_e_fresh_value"] / t["target"], ""))
    lines.append(Line("accuracy", f"grid of {acc['config']['runs']} runs, {acc['config']['duration_s']:g} s each",
                      acc["wall_s"], "wall s", "", None, ""))
    return lines


def _alarm_lines(ala: dict[str, Any]) -> list[Line]:
    units = {"recall": "-", "precision": "-", "delay_median_ms": "ms", "lead_median_ms": "ms",
             "changes_per_min": "changes/min"}
    lines = []
    for t in ala["targets"]:
        where = "default drive worst status" if t["metric"] == "changes_per_min" else "worst case x boundary"
        value = t["worst"]
        lines.append(Line("alarms", f"{t['metric']}, {where} ({t['passing_rows']}/{t['rows']} pass)", value,
                          units[t["metric"]], f"target {t['op']} {t['target']:g}",
                          value / t["target"] if value is not None else None, t["verdict"]))
    return lines


def _payload_lines(pay: dict[str, Any]) -> list[Line]:
    lines = []
    for r in pay["payload"]:
        where = f"{r['terrain_class']} {r['mode']} payload {100 * r['payload']:+.0f} %"
        before, after, conv, v = r["before"], r["after"], r["convergence"], r["verdicts"]
        lines.append(Line("payload", f"{where}: RMS after 10 s", after["rms_pct"], "% R_z,s", "x nominal (target 1.2)",
                          after["ratio_nominal"], v["rms"]))
        lines.append(Line("payload", f"{where}: RMS before (true zero, no static load)", before["rms_pct"], "% R_z,s",
                          "x nominal", before["ratio_nominal"], ""))
        lines.append(Line("payload", f"{where}: within 2 sigma", 100 * after["coverage"], "%", "target 93-97 %", None,
                          v["coverage"]))
        lines.append(Line("payload", f"{where}: static load within 2 %, driving", conv["driving_s"], "s",
                          "target <= 10 s", None, v["driving"]))
        lines.append(Line("payload", f"{where}: static load within 2 %, at rest", conv["at_rest_s"], "s",
                          "target <= 2 s", None, v["at_rest"]))
    c = pay["cpu"]
    lines.append(Line("payload", "live path per sample with the static load", c["with_us"], "us", "x without",
                      c["ratio"], ""))
    return lines


def _rough_lines(rough: dict[str, Any]) -> list[Line]:
    lines = [Line("rough", f"{r['terrain_class']} {r['mode']} adaptive RMS", r["adaptive_pct"], "% R_z,s",
                  f"x tuned (q {r['tuned_q']:.1e})", r["ratio_tuned"], r["verdict"]) for r in rough["rms"]]
    lines += [Line("rough", f"{r['terrain_class']} {r['mode']} adaptive RMS", r["adaptive_pct"], "% R_z,s",
                   "x oracle", r["ratio_oracle"], "") for r in rough["rms"]]
    for r in rough["cases"]:
        where = f"{r['case']}, {r['terrain_class']} {r['mode']}"
        if r.get("refused"):
            lines.append(Line("rough", f"{where}: refused by the simulator", None, "", r["refused"], None, ""))
            continue
        if r["ratio_nominal"] is not None and r["case"] != "nominal":
            lines.append(Line("rough", f"{where}: RMS", r["rms_pct"], "% R_z,s", "x nominal", r["ratio_nominal"],
                              r["mismatch_verdict"]))
        lines.append(Line("rough", f"{where}: within 2 sigma", 100 * r["coverage"], "%", "target 93-97 %", None,
                          r["coverage_verdict"]))
    for r in rough["flight"]:
        if r["within"] is not None:
            lines.append(Line("rough", f"{r['terrain_class']} {r['mode']} in flight within 3 % R_z,s of 0 N",
                              100 * r["within"], "%", "target >= 99 %", None,
                              "PASS" if r["within"] >= FLIGHT_TARGET else "MISS"))
    c = rough["cpu"]
    lines.append(Line("rough", "live path per sample, kalman (before)", c["kalman"]["us_per_sample"], "us", "", None,
                      ""))
    lines.append(Line("rough", "live path per sample, adaptive (after)", c["adaptive"]["us_per_sample"], "us",
                      "x kalman", c["ratio"], ""))
    lines.append(Line("rough", "adaptive, 4 corners at 1 kHz", c["four_corners_core_pct"], "% of a core", "", None, ""))
    return lines


def _fusion_lines(fus: dict[str, Any]) -> list[Line]:
    """Per class and mode: fused RMS beside the not-fused one (ratio), the class-D target, the CPU."""
    target = {t["mode"]: t for t in fus["targets"]}
    lines = []
    for r in fus["rows"]:
        name = f"{r['mode']} {r['terrain_class']} fused RMS"
        if r["terrain_class"] == bench_fusion.TARGET[0]:
            t = target[r["mode"]]
            lines.append(Line("fusion", name, r["fused_rms_pct"], "% R_z,s", f"target <= {t['target']:g}",
                              r["fused_rms_pct"] / t["target"], t["verdict"]))
        lines.append(Line("fusion", name if r["terrain_class"] != bench_fusion.TARGET[0] else f"{name} vs not fused",
                          r["fused_rms_pct"], "% R_z,s", f"x not fused ({r['not_fused_rms_pct']:.2f})", r["ratio"], ""))
    for f in fus["flight"]:
        if f["flight_samples"]:
            lines.append(Line("fusion", f"in flight {f['mode']} {f['terrain_class']}: fused within 3 % R_z,s",
                              100.0 * f["fused_within"], "% of samples",
                              f"x travel ({100 * f['travel_only_within']:.1f})",
                              f["fused_within"] / f["travel_only_within"] if f["travel_only_within"] else None,
                              "PASS" if f["fused_within"] >= FLIGHT_TARGET else "MISS"))
            if f["unpublished"] > 0.0:  # the guard's refusals of |L| > input.travel_limit, and the restarts after
                lines.append(Line("fusion", f"  {f['mode']} {f['terrain_class']}: drive unpublished, |L| up to "
                                  f"{f['travel_max_m']:.2f} m", 100.0 * f["unpublished"], "% of samples", "", None,
                                  ""))
    other = fus["flight_other_actuator"]
    for f in other["flight"]:  # for comparison: no verdict, the target is the default plant's
        if f["flight_samples"]:
            actuator = bench_fusion.actuator_name(other["active_force_limit_n"])
            name = f"in flight {f['mode']} {f['terrain_class']}, {actuator}: fused within 3 % R_z,s"
            lines.append(Line("fusion", name, 100.0 * f["fused_within"], "% of samples",
                              f"x travel ({100 * f['travel_only_within']:.1f})",
                              f["fused_within"] / f["travel_only_within"] if f["travel_only_within"] else None, ""))
    cpu = fus["cpu"]
    lines.append(Line("fusion", "CPU per sample, fused (live path)", cpu["fused_us"], "us",
                      f"x not fused ({cpu['not_fused_us']:.1f})", cpu["ratio"], ""))
    return lines


def _simulation_lines(sim: dict[str, Any]) -> list[Line]:
    lines = [Line("simulation", f"one corner {mode}, {sim['simulated_s']:g} s at 1 kHz", r["sim_s_per_wall_s"],
                  "sim s / wall s", "x real time", r["sim_s_per_wall_s"], "")
             for mode, r in sim["one_corner"].items()]
    for mode, r in sim["batch"].items():
        lines.append(Line("simulation", f"batch {r['scenarios']} x {r['each_s']:g} s {mode}", r["sim_s_per_wall_s"],
                          "sim s / wall s", "x one-by-one", r["speedup"], ""))
    for mode, r in sim["live_blocks"].items():
        lines.append(Line("simulation", f"one corner {mode}, live blocks of {r['block']} samples",
                          r["cpu_percent_per_corner"], "% of a core", "x real time", r["sim_s_per_wall_s"], ""))
    return lines


#: ``rz analyze`` of a 4-corner bag against the mcap library's raw read of it (the vehicle-vector issue's).
ANALYZE_4_CORNERS = 10.0


def _analysis_lines(ana: dict[str, Any]) -> list[Line]:
    """One corner's bag, then the 4-corner vehicle-streams bag (``ana["vehicle"]``), each path against the
    mcap raw read of the same bag."""
    lines = []
    for bag, what in ((ana, f"{ana['simulated_s']:g} s bag"),
                      (ana["vehicle"], f"4 corners, vehicle streams, {ana['vehicle']['simulated_s']:g} s bag")):
        for name, r in bag["paths"].items():
            target = bag is not ana and name == "rz_analyze"
            lines.append(Line("analysis", f"{name.replace('_', ' ')}, {what}", r["samples_per_s"], "corner-samples/s",
                              f"x mcap raw read{f' (target {ANALYZE_4_CORNERS:g})' if target else ''}",
                              r["vs_mcap_raw_read"],
                              verdict(r["vs_mcap_raw_read"], ">=", ANALYZE_4_CORNERS) if target else ""))
    return lines


#: % of one core for ``rz vehicle`` (no simulator, recording) at 4 corners x 1 kHz (the vehicle-vector issue's).
RZ_VEHICLE_CPU = 50.0


def _latency_lines(lat: dict[str, Any]) -> list[Line]:
    if "skipped" in lat:
        return [Line("latency", lat["skipped"], None, "", "", None, "")]
    floor = lat["floor"]
    raw = floor["two_hop"]["p99_ms"]
    lines = [Line("latency", "raw rclpy one hop p99", floor["one_hop"]["p99_ms"], "ms", "x raw two-hop p99",
                  floor["one_hop"]["p99_ms"] / raw, ""),
             Line("latency", "raw rclpy two hops p99", raw, "ms", "x raw two-hop p99", 1.0, "")]
    for g in lat["graph"]:
        where = (f"{g['corners'].count(',') + 1} corner(s), {1e3 * g['publish_period_s']:g} ms wake, "
                 f"{g.get('layout', 'processes')}, {g.get('streams', 'corner')} streams")
        target = g.get("target_ratio", 1.5)
        for key, label in (("normal_reaction_two_hops", "R_z p99"), ("margins_three_hops", "margins p99")):
            value = g[key]["p99_ms"]
            verdict = ("PASS" if value / raw <= target else "MISS") if key == "normal_reaction_two_hops" else ""
            lines.append(Line("latency", f"{where}: {label}", value, "ms", "x raw two-hop p99", value / raw, verdict))
        if "wheel_loads_p99_ratio_to_raw_one_hop" in g:
            lines.append(Line("latency", f"{where}: stamp -> wheel loads p99", g["normal_reaction_two_hops"]["p99_ms"],
                              "ms", "x raw one hop p99, 4 joints", g["wheel_loads_p99_ratio_to_raw_one_hop"],
                              "PASS" if g["meets_wheel_loads_target"] else "MISS"))
            lines.append(Line("latency", f"{where}: observer's added hop p99", g["observer_added"]["p99_ms"], "ms",
                              "x raw relay's added hop p99", g["added_p99_ratio_to_raw_relay"], ""))
        cpu_verdict = "" if "meets_cpu_target" not in g else "PASS" if g["meets_cpu_target"] else "MISS"
        target = f"target <= {g['cpu_target_percent']:g} %" if "cpu_target_percent" in g else ""
        lines.append(Line("latency", f"{where}: CPU all nodes", g["cpu"]["total_percent"], "% of a core", target, None,
                          cpu_verdict))
        lost = bench_graph.lost_topics(g["loss"])
        counted = g["exit_status"] == 0 and bool(g["loss"])  # no summary means nothing was counted
        lines.append(Line("latency", f"{where}: messages lost", float(len(lost)), "topics with loss", "", None,
                          "PASS" if counted and not lost else "MISS"))
    for v in lat.get("rz_vehicle", []):
        where = f"rz vehicle, 4 corners, {v['layout']}, {v['streams']} streams"
        if "error" in v:
            lines.append(Line("latency", f"{where}: did not run ({v['error'][-80:]})", None, "", "", None, "MISS"))
            continue
        cpu = 100.0 * v["cpu_total"]
        lines.append(Line("latency", f"{where}: CPU all nodes", cpu, "% of a core", f"target <= {RZ_VEHICLE_CPU:g} %",
                          None, "PASS" if cpu <= RZ_VEHICLE_CPU else "MISS"))
        played, recorded = sum(v["played"].values()), sum(v["recorded"].get(t, 0) for t in v["played"])
        lines.append(Line("latency", f"{where}: travel recorded", float(recorded), "messages", f"of {played} played",
                          recorded / played if played else None, "PASS" if played and recorded == played else "MISS"))
    return lines


def run_lockstep(quick: bool) -> dict[str, Any]:
    """Lockstep's throughput (1 and 4 corners, both layouts; quick: 1 corner composed) and its drive against the
    same seed in real time (1 corner)."""
    seconds = LOCKSTEP_SECONDS[quick]
    runs = [("fl", "composed")] if quick else [("fl", "processes"), ("fl", "composed"), ("fl,fr,rl,rr", "processes"),
                                                 ("fl,fr,rl,rr", "composed")]
    throughput = [{**bench_graph.lockstep(corners, seconds, layout), "layout": layout} for corners, layout in runs]
    problems = bench_lockstep.run(min(seconds, 10.0), "fl", "composed" if quick else "processes")
    return {"simulated_s": seconds, "throughput": throughput, "equal_to_real_time": not problems,
            "differences": problems}


def _lockstep_lines(lock: dict[str, Any]) -> list[Line]:
    lines = []
    for t in lock["throughput"]:
        where = f"{t['corners']} corner(s), {t['layout']}"
        lines.append(Line("lockstep", f"{where}: samples per wall s", t["samples_per_wall_s"], "samples/s",
                          "x real time", t["real_time_factor"], ""))
        lines.append(Line("lockstep", f"{where}: CPU per simulated s", t["cpu_s_per_simulated_s"], "CPU s", "", None,
                          ""))
    lines.append(Line("lockstep", "differences from real time, 1 corner", float(len(lock["differences"])),
                      "differences", "", None, "PASS" if lock["equal_to_real_time"] else "MISS"))
    return lines


def run_latency(quick: bool) -> dict[str, Any]:
    """``bench_latency.run(quick)`` if the module is there, else a note saying it was skipped."""
    try:
        module = importlib.import_module("bench.bench_latency")
    except ModuleNotFoundError as exc:
        if exc.name != "bench.bench_latency":
            raise
        return {"skipped": "latency: bench/bench_latency.py not present, section skipped"}
    result = dict(module.run(quick=quick))
    if not quick:  # rz vehicle on a real vehicle's driver (rz replay), 4 corners, recording, both layouts
        from bench.bench_graph import rz_vehicle

        result["rz_vehicle"] = []
        for layout in ("processes", "composed"):
            try:
                result["rz_vehicle"].append(rz_vehicle("fl,fr,rl,rr", 20.0, "vehicle", layout=layout))
            except (RuntimeError, subprocess.SubprocessError) as err:  # the graphs' figures above still stand
                result["rz_vehicle"].append({"layout": layout, "streams": "vehicle", "error": str(err)[-500:]})
    return result


def print_summary(lines: list[Line]) -> None:
    """The table of every figure: raw value, what the ratio is against, the ratio, the verdict."""
    width = max(len(line.figure) for line in lines) + 2
    print(f"{'section':<11}{'figure':<{width}}{'value':>12} {'unit':<15}{'ratio':>9}  {'against':<18}{'verdict'}")
    for line in lines:
        print(f"{line.section:<11}{line.figure:<{width}}{tables.number(line.value):>12} {line.unit:<15}"
              f"{tables.number(line.ratio):>9}  {line.reference:<18}{line.verdict}")


def print_accuracy_detail(acc: dict[str, Any]) -> None:
    """The grid at the target rate and class, every noise, mode and estimator; alarms per boundary at class E."""
    rows = [r for r in acc["rows"] if r["rate_hz"] == 1000.0 and r["terrain_class"] == "D"]
    print("\naccuracy at 1 kHz, class D (mean over seeds; alarms pooled over seeds and boundaries):")
    bench_observer.print_table({"rows": rows})
    rows = [r for r in acc["rows"] if r["rate_hz"] == 1000.0 and r["noise_m"] == 5e-5 and r["terrain_class"] == "E"]
    print("\nalarms at 1 kHz, sigma_L 0.05 mm, class E, per boundary (cross: true crossings >= 20 ms; on: of those, "
          "alarm already at ERROR when they began; fresh: delays of the others):")
    print(f"{'estimator':<18}{'mode':>8}{'boundary':>10}{'cross':>6}{'alarms':>7}{'false':>6}{'recall':>7}{'prec':>6}"
          f"{'d50 ms':>7}{'d95 ms':>7}{'on':>5}{'fresh d50':>10}{'fresh d95':>10}{'t_alarm/t_cross':>16}")
    for r in sorted(rows, key=lambda r: (r["mode"], r["estimator"])):
        for b, a in r["alarms"].items():
            if b == "all":
                continue
            print(f"{r['estimator']:<18}{r['mode']:>8}{b:>10}{a['true_crossings']:>6}{a['alarms']:>7}"
                  f"{a['false_alarms']:>6}{tables.number(a['recall']):>7}{tables.number(a['precision']):>6}{tables.number(a['delay_median_ms']):>7}"
                  f"{tables.number(a['delay_p95_ms']):>7}{a['already_alarmed']:>5}{tables.number(a['fresh_delay_median_ms']):>10}"
                  f"{tables.number(a['fresh_delay_p95_ms']):>10}{tables.number(a['alarm_time_ratio']):>16}")


def machine() -> dict[str, Any]:
    """Where the figures were measured."""
    import os

    info: dict[str, Any] = {"machine": platform.machine(), "cpus": os.cpu_count(),
                            "python": f"{platform.python_implementation()} {platform.python_version()}",
                            "numpy": np.__version__, "niceness": os.nice(0)}
    try:
        from importlib.metadata import version

        info["rclpy"] = version("ros-jazzy-rclpy")
    except Exception:
        info["rclpy"] = None
    return info


def _finite(obj: Any) -> Any:
    """JSON cannot hold NaN or inf: they become null."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    return obj


def run(quick: bool, sections: tuple[str, ...]) -> dict[str, Any]:
    """Run the chosen sections in order; return the JSON-ready result."""
    result: dict[str, Any] = {"started_utc": dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
                              "quick": quick, "command": " ".join([Path(sys.executable).name, *sys.argv]),
                              "machine": machine(), "sections": {}}
    lines: list[Line] = []
    for section in sections:
        start = time.perf_counter()
        print(f"[{section}] running ...", flush=True)
        if section == "accuracy":
            out = bench_observer.run(quick=quick)
            lines += _accuracy_lines(out)
        elif section == "rough":
            out = bench_rough.run(quick=quick)
            lines += _rough_lines(out)
            bench_rough.print_table(out)
        elif section == "fig13":
            out = bench_fig13.run(seeds=4 if quick else bench_fig13.SEEDS)
            lines += bench_fig13.summary_lines(out)
            bench_fig13.print_table(out)
            bench_fig13.print_why(out)
        elif section == "payload":
            out = bench_payload.run(quick=quick)
            lines += _payload_lines(out)
            bench_payload.print_table(out)
        elif section == "identification":
            out = bench_identification.run(quick=quick)
            lines += [Line(section, *row) for row in bench_identification.summary(out)]
            bench_identification.print_table(out)
        elif section == "alarms":
            out = bench_alarms.run(quick=quick)
            lines += _alarm_lines(out)
            bench_alarms.print_table(out)
            if bench_alarms.plot_pr(out, HERE / "results" / "alarm_pr.png"):
                print(f"wrote {HERE / 'results' / 'alarm_pr.png'}")
        elif section == "fusion":
            out = bench_fusion.run(quick=quick)
            lines += _fusion_lines(out)
            bench_fusion.print_table(out)
        elif section == "simulation":
            out = bench_model.run(quick=quick)
            lines += _simulation_lines(out)
        elif section == "analysis":
            out = bench_analyze.run(ANALYSIS_SECONDS[quick])
            out["vehicle"] = bench_analyze.run(ANALYSIS_SECONDS[quick], corners=4)
            lines += _analysis_lines(out)
        elif section == "graph":
            out = bench_graph.run_section(quick)
            lines += [Line(section, *row) for row in bench_graph.section_rows(out)]
        elif section == "lockstep":
            out = run_lockstep(quick)
            lines += _lockstep_lines(out)
        elif section in extra.EXTRA_SECTIONS:
            out = extra.run(section, quick)
            lines += [Line(section, *row) for row in extra.lines(section, out)]
        else:
            out = run_latency(quick)
            lines += _latency_lines(out)
            if "skipped" not in out:
                print("\n".join(importlib.import_module("bench.bench_latency").report(out)))
        out["section_wall_s"] = time.perf_counter() - start
        result["sections"][section] = out
    result["summary"] = [line._asdict() for line in lines]
    print()
    print_summary(lines)
    if "accuracy" in result["sections"]:
        print_accuracy_detail(result["sections"]["accuracy"])
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="rz benchmarks: print a table, write JSON")
    parser.add_argument("--quick", action="store_true", help="a tiny version of every section")
    parser.add_argument("--sections", default=",".join(SECTIONS),
                        help=f"comma-separated sections; default {','.join(SECTIONS)}; also "
                             f"{','.join(extra.EXTRA_SECTIONS)}, or extra for all of those")
    parser.add_argument("--results-dir", type=Path, default=HERE / "results")
    args = parser.parse_args(argv)
    named = [s for s in args.sections.split(",") if s]
    sections = tuple(x for s in named for x in (extra.EXTRA_SECTIONS if s == "extra" else (s,)))
    allowed = (*SECTIONS, *extra.EXTRA_SECTIONS)
    unknown = [s for s in sections if s not in allowed]
    if unknown:
        parser.error(f"--sections: unknown {', '.join(unknown)}; allowed: {', '.join(allowed)}, or extra for "
                     f"{', '.join(extra.EXTRA_SECTIONS)}")
    result = _finite(run(args.quick, sections))
    args.results_dir.mkdir(parents=True, exist_ok=True)
    stamp = dt.datetime.now(dt.UTC).strftime("%Y-%m-%dT%H-%M-%SZ")
    (args.results_dir / f"{stamp}.json").write_text(json.dumps(result, indent=1), encoding="utf-8")
    print(f"\nwrote {args.results_dir / (stamp + '.json')}")
    repository = args.results_dir.resolve() == tables.LATEST.parent
    if args.quick and repository:  # quick figures never replace the committed ones the page is rendered from
        print(f"--quick: {tables.LATEST} and {tables.PAGE} left as they are")
        return 0
    latest_path = args.results_dir / "latest.json"
    previous = json.loads(latest_path.read_text(encoding="utf-8")) if latest_path.exists() else None
    latest = tables.fold(result, previous, tables.commit())
    latest_path.write_text(json.dumps(latest, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {latest_path}")
    if repository:
        missing = tables.write_page(latest)
        print(f"rendered {tables.PAGE}" + (f"; no figures yet for {', '.join(missing)}" if missing else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
