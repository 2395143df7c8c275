"""The sections of ``bench/run.py`` that ``make bench`` leaves out, run with ``--sections NAME``.

They measure what one 40-minute run cannot hold or should not share a machine with: a long soak,
the Foxglove bridge, the sweep's scaling, the cost of each node's own work, the live status line,
dropouts bridged against restarts, the bag writer, and the corner axis's cost. ``--sections extra`` runs them all.
Each returns its figures as a dict, and :func:`lines` turns them into the summary table's lines.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from bench import (
    bench_bag_write,
    bench_bridge,
    bench_corner_axis,
    bench_gaps,
    bench_stages,
    bench_status,
    bench_sweep,
    soak,
)
from bench.common import verdict

__all__ = ["EXTRA_SECTIONS", "lines", "run"]

EXTRA_SECTIONS = ("soak", "bridge", "sweep", "stages", "status", "gaps", "bag_write", "corner_axis")
MEMORY_TARGET = 2.0  # % growth of each node's resident memory over the soak


#: The soaks: 4 corners on vehicle streams (one message per stream and sample), the bag split every 60 s,
#: composed and in separate processes.
SOAK_LAYOUTS = ("composed", "processes")


def _soak(quick: bool) -> dict[str, Any]:
    runs = []
    for layout in SOAK_LAYOUTS[:1] if quick else SOAK_LAYOUTS:
        with tempfile.TemporaryDirectory() as tmp:
            if quick:  # one corner in lockstep: a check that it runs, not a soak
                run_ = soak.soak(20.0, "fl", Path(tmp), lockstep=True, real_time_factor=0.0, layout=layout)
            else:
                run_ = soak.soak(600.0, "fl,fr,rl,rr", Path(tmp), split_s=60.0, streams="vehicle", layout=layout)
        runs.append({"layout": layout, **run_})
    return {"runs": runs}


RUNNERS: dict[str, Callable[[bool], dict[str, Any]]] = {
    "soak": _soak,
    "bridge": lambda quick: bench_bridge.run(quick=quick),
    "sweep": lambda quick: bench_sweep.run(16 if quick else 160),
    "stages": lambda quick: bench_stages.run(2000 if quick else 20000),
    "status": lambda quick: bench_status.run(30.0 if quick else 35.0, "fl" if quick else "fl,fr,rl,rr"),
    "gaps": lambda quick: bench_gaps.run(6.0 if quick else 40.0),
    "bag_write": lambda quick: bench_bag_write.run(20_000 if quick else bench_bag_write.N),
    "corner_axis": lambda quick: bench_corner_axis.run(1000 if quick else 20000),
}


def run(section: str, quick: bool) -> dict[str, Any]:
    """The figures of one extra section."""
    return RUNNERS[section](quick)


Row = tuple[str, float | None, str, str, float | None, str]  # figure, value, unit, reference, ratio, verdict


def _soak_rows(result: dict[str, Any]) -> list[Row]:
    rows: list[Row] = []
    for r in result["runs"]:
        at = f"{r['layout']}: "
        recorded = sum(r["counts"].values())
        growth = 100.0 * r["memory_growth_max"]
        rows += [
            (f"{at}messages lost", float(r["lost_total"]), "messages", f"of {recorded} recorded", None,
             "PASS" if r["lost_total"] == 0 else "MISS"),
            (f"{at}memory growth, worst node", growth, "%", f"target <= {MEMORY_TARGET:g} %", growth / MEMORY_TARGET,
             verdict(growth, "<=", MEMORY_TARGET))]
        rows += [(f"{at}memory growth {name}", 100.0 * g, "%", "", None, "") for name, g in r["memory_growth"].items()]
        for topic, s in r["latency"].items():
            rows.append((f"{at}{topic} p99, last window", s["end"]["p99_ms"], "ms", "x first window",
                         s["end"]["p99_ms"] / s["start"]["p99_ms"] if s["start"]["p99_ms"] else None, ""))
    return rows


def _bridge_rows(r: dict[str, Any]) -> list[Row]:
    rows: list[Row] = []
    for run_ in r["runs"]:
        case = f"{run_['corners']}, {'client' if run_['client'] else 'no client' if run_['bridge'] else 'no bridge'}"
        raw = run_["raw_rclpy_hop"]["p99_ms"]
        rows.append((f"{case}: bridge CPU", run_["bridge_cpu_percent"], "% of a core", "", None, ""))
        rows.append((f"{case}: machine idle", run_["cpu"]["machine_idle_percent"], "%", "", None, ""))
        if run_["client"]:
            p99 = run_["client_travel"]["p99_ms"]
            rows.append((f"{case}: delivered", run_["delivered_per_s"], "msg/s", "", None, ""))
            rows.append((f"{case}: client travel p99", p99, "ms", "x raw rclpy hop", p99 / raw if raw else None, ""))
    return rows


def _sweep_rows(r: dict[str, Any]) -> list[Row]:
    rates = {int(k): v for k, v in r["points_per_min"].items()}
    target = r["target_points_per_min"]
    return [(f"{w} worker(s)", rate, "points/min", f"target >= {target:g}", rate / target,
             verdict(rate, ">=", target) if w == max(rates) else "") for w, rate in sorted(rates.items())] + [
        ("scaling 1 -> 2 workers", r["scaling"], "x", "", None, "")]


def _stages_rows(r: dict[str, Any]) -> list[Row]:
    return [(name.removesuffix("_us"), value, "us per sample", "", None, "") for name, value in r.items()]


def _status_rows(r: dict[str, Any]) -> list[Row]:
    quiet = r["modes"]["quiet"]["percent_of_a_core"]
    return [(f"rz process, {mode}", m["percent_of_a_core"], "% of a core", "x quiet",
             m["percent_of_a_core"] / quiet if quiet else None, "") for mode, m in r["modes"].items()]


def _gaps_rows(r: dict[str, Any]) -> list[Row]:
    rows: list[Row] = []
    for row in r["rows"]:
        case, none = f"{row['terrain_class']} {row['mode']}", row["none"]["rms_n"]
        for kind in ("bridged", "restarted"):
            rms = row[kind]["rms_n"]
            rows.append((f"{case}, {kind}: RMS", rms, "N", "x no dropout", rms / none if none else None, ""))
            rows.append((f"{case}, {kind}: published", 100.0 * row[kind]["published"], "%", "", None, ""))
    return rows


def _bag_write_rows(r: dict[str, Any]) -> list[Row]:
    bare = r["bare_mcap_per_s"]
    rows: list[Row] = [("bare mcap writer (zstd)", bare, "msg/s", "", None, "")]
    for compression in ("zstd", "none"):
        with_close = r[f"bag_{compression}"]["with_close_per_s"]
        rows.append((f"BagWriter {compression}, with close", with_close, "msg/s", "x bare mcap", with_close / bare,
                     ""))
    return rows


def _corner_axis_rows(r: dict[str, Any]) -> list[Row]:
    rows: list[Row] = []
    for corners, c in r.items():
        rows.append((f"{corners} corner(s): per-corner bank steps", c["per_corner_us"], "us per sample", "", None, ""))
        rows.append((f"{corners} corner(s): array floor", c["array_floor_us"], "us per sample", "x per-corner steps",
                     c["array_floor_us"] / c["per_corner_us"], ""))
    return rows


ROWS: dict[str, Callable[[dict[str, Any]], list[Row]]] = {
    "soak": _soak_rows, "bridge": _bridge_rows, "sweep": _sweep_rows, "stages": _stages_rows,
    "status": _status_rows, "gaps": _gaps_rows, "bag_write": _bag_write_rows, "corner_axis": _corner_axis_rows,
}


def lines(section: str, result: dict[str, Any]) -> list[Row]:
    """The summary rows of one extra section's figures."""
    return ROWS[section](result)
