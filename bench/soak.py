"""Soak: the whole graph for a long drive; loss per topic, memory per node and latency, start against end.

Runs ``rz graph`` (4 corners at 1 kHz, active, recording, default configuration) with the
latency probe of ``latency_nodes.py`` on fl's travel, normal_reaction and margins.

* Loss per recorded topic from the bag: stamp-grid gaps (every publisher stamps sample k at
  t0 + k / rate; see docs/reliability.md "Reliability" on why these stand in for sequence numbers), plus,
  for the sample-rate topics, the tail missing against the drive's length.
* Resident memory of each graph process a fifth into the drive and shortly before it ends
  (sampled every 0.5 s). The recorder's grows with the bag: the MCAP summary written at the end holds one chunk
  index per chunk (about 0.9 MiB a minute at 4 corners); ``--max-bag-duration`` bounds it.
* Latency p50/p99 at the probe over the first and the last window (a fifth of the drive, at most 60 s);
  in real time only: in lockstep the stamps are simulated time.

``--streams vehicle`` runs the vehicle streams (one message per stream and sample for every corner,
``rz graph --streams vehicle``), the probe on ``/joint_states``, ``/vehicle/normal_reaction`` and
``/vehicle/margins``; every per-sample topic (``/joint_states``, both WheelLoads) must hold every sample.

Usage: ``python -m bench.soak [--duration 600] [--corners fl,fr,rl,rr] [--lockstep] [--streams corner|vehicle]
[--layout processes|composed] [--max-bag-duration S] [--json FILE]``.
Exit status 0 when no message was lost and no process grew by 5 % or more, else 1. In real time (the
default) the figures say whether this machine sustains the graph; with ``--lockstep`` (paced at
real time, never faster, or with ``--real-time-factor``: 0 = as fast as the nodes go) nothing can be
lost, and the memory figures say whether a node leaks.
"""

from __future__ import annotations

import argparse
import json
import struct
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from bench.bench_latency import PROBE, RZ, bench_env, start_node, stats, stop_processes
from bench.latency_nodes import load_delays
from bench.procstat import children, resident_bytes
from rz_bag.columns import read_columns
from rz_bag.reader import open_bag
from rz_bringup.summary import dropped_from_stamps

SAMPLE_TOPICS = ("suspension/travel", "ground_truth/normal_reaction")
VEHICLE_SAMPLE_TOPICS = ("/joint_states", "/vehicle/ground_truth/normal_reaction", "/vehicle/normal_reaction")
GROWTH_LIMIT = 0.05


def _memory(pids: dict[int, str]) -> dict[str, int]:
    out = {}
    for pid, name in pids.items():
        try:
            out[f"{name} [{pid}]"] = resident_bytes(pid)
        except OSError:
            out[f"{name} [{pid}]"] = -1  # gone: shows as a failure below
    return out


def _loss(bag: Path, corners: list[str], expected: int, streams: str = "corner") -> tuple[dict[str, int],
                                                                                         dict[str, int]]:
    contents = open_bag(bag)
    topics = [t.name for t in contents.info.topics if t.name != "/diagnostics"]
    # Per-corner topics in columns (one joint per message only); vehicle messages by their header stamps.
    columnar = [] if streams == "vehicle" else [t for t in topics if not t.endswith("/ground_truth/state")]
    columns = read_columns(contents, columnar)
    stamps = {t: c.stamps_ns for t, c in columns.items()}
    others: dict[str, list[int]] = {t: [] for t in topics if t not in columnar}
    for msg in contents.messages(list(others)):
        sec, nanosec = struct.unpack_from("<iI", msg.data, 4)
        others[msg.topic].append(sec * 1_000_000_000 + nanosec)
    stamps.update({t: np.array(v, dtype=np.int64) for t, v in others.items()})
    lost = {t: dropped_from_stamps(s) for t, s in stamps.items()}
    every_sample = list(VEHICLE_SAMPLE_TOPICS) if streams == "vehicle" else [
        f"/{c}/{t}" for c in corners for t in SAMPLE_TOPICS]
    for topic in every_sample:
        count = int(stamps[topic].size) if topic in stamps else 0
        lost[topic] = max(lost.get(topic, 0), expected - count)
    return lost, {t: int(s.size) for t, s in stamps.items()}


def soak(duration: float, corners: str, workdir: Path, split_s: float = 0.0, lockstep: bool = False,
         real_time_factor: float = 1.0, streams: str = "corner", layout: str = "processes") -> dict[str, Any]:
    """Run the soak and return its figures."""
    env = bench_env()
    probe_out = workdir / "probe.npz"
    probe = None if lockstep else start_node(
        "sink", env, f"output:={probe_out}", "topics:=" + json.dumps(list(PROBE[streams].values())))
    bag = workdir / "bag"
    split = ["--max-bag-duration", str(split_s)] if split_s else []
    step = ["--lockstep", "--real-time-factor", f"{real_time_factor:g}"] if lockstep else []
    graph = subprocess.Popen([RZ, "graph", "--duration", str(duration), "--corners", corners, "--mode", "active",
                              "--bag", str(bag), "--streams", streams, "--layout", layout, *split, *step], env=env,
                             stdout=subprocess.PIPE, text=True)
    started = time.monotonic()
    # Resident memory of the graph's processes every 0.5 s while they all run (the probe stores every
    # delay it measures, so it grows: it is not among them): "start" is a fifth into that span, "end"
    # the last but one, before the simulator's exit starts the shutdown.
    time.sleep(4.0)
    pids = children(graph.pid)
    samples: list[dict[str, int]] = []
    while graph.poll() is None:
        memory = _memory(pids)
        if any(v < 0 for v in memory.values()):
            break
        samples.append(memory)
        time.sleep(0.5)
    output, _ = graph.communicate(timeout=duration + 600)
    if probe is not None:
        stop_processes(probe)
    wall = time.monotonic() - started
    if len(samples) < 3:  # a drive too short to sample, or a process gone at once: counts as growth
        samples = [dict.fromkeys(_memory(pids), -1)] * 3
    first, last = samples[len(samples) // 5], samples[-2]
    growth = {k: (last[k] - first[k]) / first[k] if first[k] > 0 and last[k] > 0 else float("inf") for k in first}
    lost, counts = _loss(bag, corners.split(","), round(duration * 1000), streams)
    window = min(60.0, duration / 5)
    latency: dict[str, dict[str, dict[str, float]]] = {}
    # In lockstep the stamps are simulated time, paced by the slowest node: receipt minus stamp is no delay.
    for topic, (delay, received) in ({} if lockstep else load_delays(str(probe_out))).items():
        if received.size == 0:
            latency[topic] = {"start": stats(delay), "end": stats(delay)}
            continue
        t0, t1 = received.min() + 1.0, received.max()
        latency[topic] = {"start": stats(delay[(received >= t0) & (received < t0 + window)]),
                          "end": stats(delay[received >= t1 - window])}
    return {"duration_s": duration, "corners": corners, "streams": streams, "layout": layout,
            "max_bag_duration_s": split_s,
            "lockstep": lockstep,
            "wall_s": wall,
            "graph_exit_status": graph.returncode,
            "lost": lost, "lost_total": int(sum(lost.values())), "counts": counts,
            "memory_start_bytes": first, "memory_end_bytes": last, "memory_growth": growth,
            "memory_growth_max": max(growth.values()), "latency": latency, "latency_window_s": window,
            "graph_summary": output.splitlines()[-8:]}


def report(r: dict[str, Any]) -> list[str]:
    """The figures as lines."""
    split = f", bag split every {r['max_bag_duration_s']:g} s" if r["max_bag_duration_s"] else ""
    mode = " in lockstep" if r.get("lockstep") else " in real time"
    lines = [f"soak: {r['corners']} ({r.get('streams', 'corner')} streams, {r.get('layout', 'processes')}) at 1 kHz"
             f"{mode} for {r['duration_s']:g} s"
             f"{split} (wall {r['wall_s']:.0f} s), "
             f"rz graph exit {r['graph_exit_status']}",
             f"messages lost: {r['lost_total']} of {sum(r['counts'].values())} recorded"
             + "".join(f"\n  {t}: {n}" for t, n in sorted(r["lost"].items()) if n)]
    lines.append("resident memory, start -> end:")
    for name, start in r["memory_start_bytes"].items():
        end = r["memory_end_bytes"][name]
        growth = 100 * r["memory_growth"][name]
        lines.append(f"  {name:<40}{start / 2**20:8.1f} -> {end / 2**20:8.1f} MiB ({growth:+.1f} %)")
    if not r["latency"]:
        lines.append("latency: not measured in lockstep (the stamps are simulated time)")
        return lines
    lines.append(f"latency at the probe, first vs last {r['latency_window_s']:g} s (p50 / p99 / max ms):")
    for topic, s in r["latency"].items():
        a, b = s["start"], s["end"]
        lines.append(f"  {topic:<24} {a['p50_ms']:.2f} / {a['p99_ms']:.2f} / {a['max_ms']:.1f}  ->  "
                     f"{b['p50_ms']:.2f} / {b['p99_ms']:.2f} / {b['max_ms']:.1f}")
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=600.0, help="simulated = wall seconds of driving")
    parser.add_argument("--corners", default="fl,fr,rl,rr")
    parser.add_argument("--max-bag-duration", type=float, default=0.0,
                        help="split the bag every this many seconds (bounds the recorder's index memory)")
    parser.add_argument("--lockstep", action="store_true", help="rz graph --lockstep")
    parser.add_argument("--real-time-factor", type=float, default=1.0, help="with --lockstep: the cap, 0 = none")
    parser.add_argument("--streams", default="corner", choices=("corner", "vehicle"), help="rz graph --streams")
    parser.add_argument("--layout", default="processes", choices=("processes", "composed"), help="rz graph --layout")
    parser.add_argument("--json", type=Path, help="write the figures here")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        result = soak(args.duration, args.corners, Path(tmp), args.max_bag_duration, args.lockstep,
                      args.real_time_factor, args.streams, args.layout)
    print("\n".join(report(result)))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=1))
    ok = result["lost_total"] == 0 and result["memory_growth_max"] < GROWTH_LIMIT and result["graph_exit_status"] == 0
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
