"""What the live graph costs: in real time its CPU per process; in lockstep its throughput.

Real time (the default): ``rz graph`` for 1 and 4 corners at 1 kHz, /proc sampled over a steady
window (after start-up, before the drive ends): per-process and total CPU, the machine's idle
share, and what was lost (whether this machine sustains the graph in real time).

``--lockstep``: ``rz graph --lockstep --real-time-factor 0`` (as fast as the nodes go), which
loses nothing by construction: the samples per second of wall time the drive ran at (from the
simulator's own log line), and the CPU seconds the whole run took (every process, start-up and
summary included) per simulated second.

Both count the **message ends per sample** (one publish plus one take per DDS subscriber, for every
recorded message, over the drive's samples; a topic no DDS reader takes is not written, as
``rz_ros.local_bus`` does in a composed process): the subscribers of each topic are counted on the live
graph (``count_subscribers``, by a node that subscribes to nothing), the messages from the bag.

``--rz-vehicle``: ``rz vehicle`` (no simulator, recording) on a real vehicle's driver, played by
``rz replay`` from a lockstep drive's bag (active, 1 kHz): with ``--streams vehicle`` one
``/joint_states`` carrying every corner, with ``--streams corner`` one travel topic per corner.
CPU of ``rz vehicle``'s processes over a steady window (the player is the driver, not counted),
and the recorded messages against those played.

Usage: ``python -m bench.bench_graph [duration] [corners ...] [--layout processes|composed] [--lockstep]
[--streams corner|vehicle] [--rz-vehicle]``.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from bench.bench_latency import CpuWindow, bench_env, stop_processes
from bench.common import verdict
from bench.procstat import children as _children
from bench.procstat import cpu_seconds as _cpu
from bench.procstat import machine_times as _machine
from rz_bag.metadata import load_metadata
from rz_bringup.graph import corner_topics, vehicle_topics


def _subscribers(env: dict[str, str], topics: list[str]) -> dict[str, int]:
    """Subscribers of each topic on the live graph of ``env``'s domain; a topic not discovered in 3 s counts 0."""
    # Polled for 3 s, the largest count kept: discovery reports a graph's endpoints one by one.
    code = ("import json, sys, time, rclpy\nrclpy.init()\nnode = rclpy.create_node('rz_bench_count')\n"
            "topics = json.loads(sys.argv[1])\ncounts = dict.fromkeys(topics, 0)\nend = time.monotonic() + 3\n"
            "while time.monotonic() < end:\n"
            "    counts = {t: max(counts[t], node.count_subscribers(t)) for t in topics}\n"
            "    time.sleep(0.1)\nprint(json.dumps(counts))\n")
    done = subprocess.run([sys.executable, "-c", code, json.dumps(topics)], env=env, capture_output=True, text=True,
                          timeout=60, check=True)
    return {str(k): int(v) for k, v in json.loads(done.stdout.splitlines()[-1]).items()}


def message_ends(bag: Path, subscribers: dict[str, int], samples: int,
                 layout: str = "processes") -> tuple[float, dict[str, float]]:
    """Message ends per sample: each recorded message's publish and its takes, over the drive's samples.

    These are the middleware's ends. Composed, a data topic with no DDS subscriber (the recorder and
    the nodes of the process take it in process, :mod:`rz_ros.local_bus`) is not written at all: 0.
    In separate processes every publish is a write, whatever the count found.
    """
    def ends(topic: str, n: int) -> float:
        readers = subscribers.get(topic, 1)
        writes = 1 if readers or layout != "composed" else 0
        return n * (writes + readers) / samples

    per_topic = {t: ends(t, n) for t, n in _counts(bag).items()}
    return sum(per_topic.values()), per_topic


def lost_topics(summary_lines: list[str]) -> list[str]:
    """The topics with a stamp gap in ``rz graph``'s "dropped (stamp gaps): /t n, ..." lines ("none": none)."""
    out = []
    for line in summary_lines:
        listed = line.partition(":")[2].strip()
        if listed and listed != "none":
            out += [entry.rpartition(" ")[0] or entry for entry in listed.split(", ")]
    return out


def measure(corners: str, duration: float, layout: str = "processes", streams: str = "corner",
            settle: float = 8.0) -> dict[str, Any]:
    """One real-time drive: CPU per process over a steady window (from ``settle`` s after the start to 2 s
    before the end), the machine's idle share, loss, message ends and the DDS readers they were counted from."""
    with tempfile.TemporaryDirectory() as tmp:
        env = bench_env()
        rz = str(Path(sys.executable).parent / "rz")
        proc = subprocess.Popen([rz, "graph", "--duration", str(duration), "--corners", corners, "--mode", "active",
                                 "--bag", f"{tmp}/bag", "--layout", layout, "--streams", streams, "--quiet"],
                                env=env, stdout=subprocess.PIPE, text=True)
        try:
            time.sleep(settle)
            kids = _children(proc.pid)
            t0, (m0, i0) = time.monotonic(), _machine()
            c0 = {p: _cpu(p) for p in kids}
            time.sleep(max(duration - settle - 2.0, 2.0))
            t1, (m1, i1) = time.monotonic(), _machine()
            c1 = {p: _cpu(p) for p in kids}
            names = tuple(corners.split(","))
            topics = vehicle_topics(names) if streams == "vehicle" else corner_topics(names)
            subscribers = _subscribers(env, [t for t in topics if "imu" not in t])
            out, _ = proc.communicate(timeout=120)
        finally:  # an interrupted run leaves no node behind
            stop_processes(proc)
        ends, per_topic = message_ends(Path(tmp) / "bag", subscribers, round(duration * 1000), layout)
    wall = t1 - t0
    print(f"corners {corners}, layout {layout}, streams {streams}: steady window {wall:.1f} s")
    total = 0.0
    cpu = {}
    for p, name in kids.items():
        used = (c1[p] - c0[p]) / wall
        total += used
        cpu[name] = used
        print(f"  {name:<28}{100 * used:6.1f} % of a core")
    print(f"  {'all nodes':<28}{100 * total:6.1f} % of a core ({100 * total / os.cpu_count():.1f} % of the machine)")
    print(f"  machine idle {100 * (i1 - i0) / (m1 - m0):.1f} % (target >= 33.3 %)")
    biggest = sorted(per_topic.items(), key=lambda kv: -kv[1])
    print(f"  message ends per sample: {ends:.2f} (" + ", ".join(f"{t} {v:.2f}" for t, v in biggest if v >= 0.01) + ")")
    lost = [line.strip() for line in out.splitlines() if "dropped" in line]
    print("  " + "\n  ".join(line for line in out.splitlines() if "dropped" in line or "samples" in line))
    return {"corners": corners, "layout": layout, "streams": streams, "cpu": cpu, "cpu_total": total,
            "message_ends_per_sample": ends, "message_ends": per_topic, "subscribers": subscribers, "lost": lost,
            "exit_status": proc.returncode, "idle": (i1 - i0) / (m1 - m0)}


FOUR, EIGHT = "fl,fr,rl,rr", "fl,fr,sl,sr,tl,tr,rl,rr"  # a car, and a four-axle truck
#: The issue's budget for the whole 4-corner graph with the simulator and recording, % of one core, by layout.
CPU_TARGET = {"processes": 100.0, "composed": 50.0}
ENDS_TARGET = 8.0  # message ends per vehicle sample, whatever the number of corners
GROWTH_TARGET = 1.25  # the 8-corner graph's CPU against the 4-corner one's
EIGHT_SECONDS = 60.0  # how long the truck runs: the loss target is over 60 s


def run_section(quick: bool) -> dict[str, Any]:
    """``make bench``'s graph section: :func:`measure` (no probe: the graph alone) for 4 corners on the corner
    streams (the per-corner code) and the vehicle streams, and 8 corners on the vehicle streams, in both layouts;
    quick: 4 corners on the vehicle streams in separate processes, short."""
    if quick:
        return {"runs": [measure(FOUR, 8.0, "processes", "vehicle", settle=4.0)]}
    runs = [(FOUR, 20.0, layout, streams) for streams in ("corner", "vehicle") for layout in ("processes", "composed")]
    runs += [(EIGHT, EIGHT_SECONDS, layout, "vehicle") for layout in ("processes", "composed")]
    return {"runs": [measure(corners, seconds, layout, streams) for corners, seconds, layout, streams in runs]}


def _counted(run: dict[str, Any]) -> bool:
    """Whether the run's message ends were counted in full: in separate processes every recorded topic has a DDS
    reader (the recorder at least), so a topic found with none was not discovered in time."""
    return run["layout"] == "composed" or all(count > 0 for topic, count in run["subscribers"].items()
                                              if topic in run["message_ends"])


def section_rows(result: dict[str, Any]) -> list[tuple[str, float | None, str, str, float | None, str]]:
    """The section's summary rows (figure, value, unit, reference, ratio, verdict)."""
    rows: list[tuple[str, float | None, str, str, float | None, str]] = []
    four = {r["layout"]: r for r in result["runs"] if r["corners"] == FOUR and r["streams"] == "vehicle"}
    for r in result["runs"]:
        n, layout, vehicle = r["corners"].count(",") + 1, r["layout"], r["streams"] == "vehicle"
        where = f"{n} corners, {layout}, {r['streams']} streams"
        cpu = 100.0 * r["cpu_total"]
        if n == 4 and vehicle:
            target = CPU_TARGET[layout]
            rows.append((f"{where}: CPU all nodes", cpu, "% of a core", f"target <= {target:g} %", None,
                         verdict(cpu, "<=", target)))
        else:
            rows.append((f"{where}: CPU all nodes", cpu, "% of a core", "", None, ""))
        for name, used in sorted(r["cpu"].items()):
            rows.append((f"{where}: CPU {name}", 100.0 * used, "% of a core", "", None, ""))
        ends = r["message_ends_per_sample"] if _counted(r) else None  # a reader not found: not counted
        if vehicle:
            rows.append((f"{where}: message ends per sample", ends, "publish + takes", f"target <= {ENDS_TARGET:g}",
                         None, verdict(ends, "<=", ENDS_TARGET)))
        else:
            rows.append((f"{where}: message ends per sample", ends, "publish + takes", "", None, ""))
        counted = r["exit_status"] == 0 and bool(r["lost"])  # no summary line: nothing was counted
        rows.append((f"{where}: messages lost", float(len(lost_topics(r["lost"]))), "topics with loss", "", None,
                     "PASS" if counted and not lost_topics(r["lost"]) else "MISS"))
        if n == 8 and vehicle and layout in four:
            ratio = r["cpu_total"] / four[layout]["cpu_total"]
            rows.append((f"{where}: CPU against 4 corners", cpu, "% of a core",
                         f"x 4 corners (target {GROWTH_TARGET:g})", ratio, verdict(ratio, "<=", GROWTH_TARGET)))
    return rows


def lockstep(corners: str, duration: float, layout: str = "processes", streams: str = "corner") -> dict[str, float]:
    """One lockstep drive as fast as the nodes go: its throughput and the CPU of the whole run."""
    with tempfile.TemporaryDirectory() as tmp:
        env = bench_env()
        rz = str(Path(sys.executable).parent / "rz")
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        started = time.monotonic()
        done = subprocess.run([rz, "graph", "--lockstep", "--real-time-factor", "0", "--quiet", "--duration",
                               str(duration), "--corners", corners, "--mode", "active", "--bag", f"{tmp}/bag",
                               "--layout", layout, "--streams", streams], env=env, capture_output=True, text=True,
                              check=False)
        total = time.monotonic() - started
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        logs = Path(tmp) / ".bag.run" / "logs"
        log = (logs / ("composed.log" if layout == "composed" else "corner_sim.log")).read_text()
    found = re.search(r"published (\d+) samples and (\d+) of tail.*: ([\d.]+) s simulated in ([\d.]+) s of wall", log)
    if done.returncode != 0 or found is None:
        raise RuntimeError(f"rz graph --lockstep failed: {done.stdout[-2000:]}{done.stderr[-2000:]}")
    samples, tail, wall = int(found[1]), int(found[2]), float(found[4])
    cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    n = corners.count(",") + 1
    out = {"corners": n, "samples": samples, "wall_s": wall, "samples_per_wall_s": (samples + tail) / wall,
           "real_time_factor": (samples + tail) / 1000.0 / wall, "run_wall_s": total,
           "cpu_s_per_simulated_s": cpu / (samples / 1000.0)}
    print(f"lockstep, {n} corner(s), layout {layout}, streams {streams}: {samples} samples (+{tail} of tail) in "
          f"{wall:.2f} s of wall time = {out['samples_per_wall_s']:.0f} samples/s per corner "
          f"({out['real_time_factor']:.2f}x real time); "
          f"the whole run {total:.1f} s, {cpu:.1f} s of CPU = {out['cpu_s_per_simulated_s']:.2f} CPU s per "
          f"simulated s; {'no loss' if 'dropped (stamp gaps): none' in done.stdout else 'LOSS'}")
    return out


TEMPLATE = Path(__file__).resolve().parents[1] / "ros_pkgs/rz_bringup/config/vehicle_template.yaml"


def rz_vehicle(corners: str, duration: float, streams: str = "vehicle", settle: float = 4.0,
               layout: str = "processes") -> dict[str, Any]:
    """``rz vehicle --streams --layout`` fed by ``rz replay`` of a lockstep drive: CPU per process, messages
    recorded."""
    with tempfile.TemporaryDirectory() as tmp:
        env = bench_env()
        rz = str(Path(sys.executable).parent / "rz")
        drive = f"{tmp}/drive"
        subprocess.run([rz, "graph", "--lockstep", "--real-time-factor", "0", "--quiet", "--duration",
                        str(duration), "--corners", corners, "--mode", "active", "--bag", drive, "--streams", streams],
                       env=env, capture_output=True, text=True, check=True)
        params = Path(tmp) / "vehicle.yaml"  # the template as it stands, with the drive's active suspension
        params.write_text(TEMPLATE.read_text().replace("mode: passive", "mode: active"))
        names = corners.split(",")
        travel = ["/joint_states"] if streams == "vehicle" else [f"/{c}/suspension/travel" for c in names]
        extra = ["--travel-topic", "/joint_states"] if streams == "vehicle" else []
        proc = subprocess.Popen([rz, "vehicle", "--streams", streams, "--layout", layout, "--corners", corners,
                                 "--params", str(params), "--record", f"{tmp}/rec", "--quiet", *extra], env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        player: subprocess.Popen[bytes] | None = None
        try:
            time.sleep(8.0)  # start-up and discovery
            kids = _children(proc.pid)
            log = Path(tmp) / "player.log"
            with log.open("w") as sink:  # the player starts once the observer and the recorder take its topic
                player = subprocess.Popen([rz, "replay", drive, "--topics", *travel, "--wait-for-subscribers", "2",
                                           "--wait-timeout", "30"], env=env, stdout=sink, stderr=subprocess.STDOUT)
            time.sleep(settle)
            window = CpuWindow()
            window.begin(kids)
            time.sleep(max(duration - 2 * settle, 2.0))
            used = window.end()
            try:
                player.wait(timeout=duration + 60)
            except subprocess.TimeoutExpired:
                print(log.read_text()[-3000:])
                raise
            if player.returncode != 0:  # it never played (no subscribers): the CPU window saw idle nodes
                raise RuntimeError(f"rz replay exited {player.returncode}: {log.read_text()[-3000:]}")
            time.sleep(2.0)
            proc.send_signal(signal.SIGINT)
            out, _ = proc.communicate(timeout=60)
        finally:  # an interrupted run leaves no node or player behind (they would play into other domains' tests)
            stop_processes(*(p for p in (player, proc) if p is not None))
        played = {t: c for t, c in _counts(Path(drive)).items() if t in travel}
        recorded = _counts(Path(tmp) / "rec")
    cpu = {name: percent / 100 for name, percent in used["cpu_percent"].items()}
    total = used["total_percent"] / 100
    print(f"rz vehicle, corners {corners}, streams {streams}, layout {layout}: steady window {used['window_s']:.1f} s")
    for name, share in cpu.items():
        print(f"  {name:<34}{100 * share:6.1f} % of a core")
    print(f"  {'all nodes':<34}{100 * total:6.1f} % of a core; machine idle {used['machine_idle_percent']:.1f} %")
    print(f"  in the drive bag (played) {played}; recorded "
          + ", ".join(f"{t} {n}" for t, n in sorted(recorded.items())))
    if proc.returncode != 0:
        print(f"  rz vehicle exited {proc.returncode}: {out[-1000:]}")
    return {"corners": corners, "streams": streams, "layout": layout, "cpu": cpu, "cpu_total": total,
            "played": played, "recorded": recorded}


def _counts(bag: Path) -> dict[str, int]:
    """Messages per topic, from a bag's metadata."""
    info = load_metadata(bag)
    return {t.name: t.message_count for t in info.topics}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("duration", nargs="?", type=float, default=20.0)
    parser.add_argument("corners", nargs="*", default=["fl", "fl,fr,rl,rr"])
    parser.add_argument("--layout", default="processes", choices=("processes", "composed"))
    parser.add_argument("--lockstep", action="store_true", help="the throughput in lockstep, as fast as it goes")
    parser.add_argument("--streams", default="corner", choices=("corner", "vehicle"))
    parser.add_argument("--rz-vehicle", action="store_true", help="rz vehicle (no simulator) fed by rz replay")
    options = parser.parse_args()
    for corners in options.corners:
        if options.rz_vehicle:
            rz_vehicle(corners, options.duration, options.streams, layout=options.layout)
        elif options.lockstep:
            lockstep(corners, options.duration, options.layout, options.streams)
        else:
            measure(corners, options.duration, options.layout, options.streams)
