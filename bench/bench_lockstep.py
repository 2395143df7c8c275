"""Lockstep against real time: the same seed gives the same drive, sample for sample.

Runs ``rz graph`` twice with the same scenario (active, class E, seed 0): once in real time, once
in lockstep as fast as the nodes go. On a machine that loses nothing in real time the two bags
must hold the same travel and ground truth (values, and stamps from the first sample), the same
estimates and sigmas, the same margins, and the same alarm transitions (level and the R_z of the
sample that changed it); what differs is printed. In real time a busy machine may lose samples:
the comparison then says so and stops at the loss.

Usage: ``python -m bench.bench_lockstep [duration] [--corners fl,...] [--layout processes|composed]``.
Exit status 0 when the bags agree, 1 otherwise.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from bench.bench_latency import bench_env
from rz_bag.series import load_series
from rz_bringup.summary import dropped_from_stamps


def _drive(bag: Path, duration: float, corners: str, layout: str, lockstep: bool) -> str:
    env = bench_env()
    rz = str(Path(sys.executable).parent / "rz")
    step = ["--lockstep", "--real-time-factor", "0"] if lockstep else []
    done = subprocess.run([rz, "graph", *step, "--quiet", "--duration", str(duration), "--corners", corners,
                           "--mode", "active", "--terrain-class", "E", "--seed", "0", "--layout", layout,
                           "--bag", str(bag)], env=env, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"rz graph failed: {done.stdout[-2000:]}{done.stderr[-2000:]}")
    return done.stdout


def _record(bag: Path) -> tuple[dict[str, Any], dict[str, list[tuple[str, int, str | None]]]]:
    series, events = load_series(bag)
    starts = {t.split("/")[1]: s.stamps_ns[0] for t, s in series.items() if t.endswith("/suspension/travel")}
    topics = {t: s for t, s in series.items() if t.split("/")[1] in starts}
    alarms: dict[str, list[tuple[str, int, str | None]]] = {}
    last: dict[tuple[str, str], int] = {}
    for e in events:
        key = (e.hardware_id, e.name)
        if e.name.startswith("monitor:") and last.get(key) != e.level:
            last[key] = e.level
            if e.level != 3:  # STALE bounds the drive, on each clock
                alarms.setdefault(e.hardware_id, []).append((e.name, e.level, e.values.get("R_z [N]")))
    return {t: (s.stamps_ns - starts[t.split("/")[1]], s.values) for t, s in topics.items()}, alarms


def compare(real: Path, stepped: Path) -> list[str]:
    """What differs between the two bags (empty: nothing)."""
    (a, alarms_a), (b, alarms_b) = _record(real), _record(stepped)
    problems = []
    for topic in sorted(set(a) | set(b)):
        if topic not in a or topic not in b:
            problems.append(f"{topic}: only in {'lockstep' if topic in b else 'real time'}")
            continue
        (sa, va), (sb, vb) = a[topic], b[topic]
        lost = dropped_from_stamps(sa)
        if lost:
            problems.append(f"{topic}: real time lost {lost} samples (the machine was too busy): not comparable")
            continue
        if not np.array_equal(sa, sb):
            problems.append(f"{topic}: {sa.size} samples in real time, {sb.size} in lockstep, or other stamps")
        elif not np.array_equal(va, vb):
            worst = float(np.nanmax(np.abs(va - vb)))
            problems.append(f"{topic}: values differ, at most by {worst:.3g}")
    if alarms_a != alarms_b:
        problems.append(f"alarm transitions differ: real time {alarms_a}, lockstep {alarms_b}")
    return problems


def run(duration: float, corners: str = "fl", layout: str = "processes") -> list[str]:
    """Both drives, compared; print the verdict; return the differences (empty: none)."""
    with tempfile.TemporaryDirectory() as tmp:
        real, stepped = Path(tmp) / "real_time", Path(tmp) / "lockstep"
        _drive(real, duration, corners, layout, lockstep=False)
        _drive(stepped, duration, corners, layout, lockstep=True)
        problems = compare(real, stepped)
        series, _ = load_series(stepped)
        counted = {t: s.count for t, s in series.items() if t.split("/")[-1] in ("travel", "normal_reaction")}
    print(f"lockstep against real time, {corners} for {duration:g} s ({layout}): "
          + ("the same travel, ground truth, estimates, sigmas, margins and alarm transitions, sample for sample"
             if not problems else f"{len(problems)} differences"))
    print("  samples: " + ", ".join(f"{t} {n}" for t, n in sorted(counted.items())))
    for line in problems:
        print(f"  {line}")
    return problems


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("duration", nargs="?", type=float, default=10.0)
    parser.add_argument("--corners", default="fl")
    parser.add_argument("--layout", default="processes", choices=("processes", "composed"))
    args = parser.parse_args(argv)
    return 0 if not run(args.duration, args.corners, args.layout) else 1


if __name__ == "__main__":
    raise SystemExit(main())
