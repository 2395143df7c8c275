"""Latency and CPU of the live graph, beside the raw rclpy floor measured in the same run.

1. The floor: ``latency_nodes.py`` source -> sink (one hop) and source -> relay -> sink
   (two hops) at 1 kHz, EventsExecutor, the graph's sample QoS.
   The floor runs twice: with a one-joint JointState (a corner's travel) and with four joints
   (the size of a 4-corner ``/joint_states``).
2. The graph: ``rz graph`` for 1 and 4 corners at 1 kHz with the same probe (the sink)
   subscribed to fl's travel (one hop), normal_reaction (two hops: sim -> observer) and
   margins (three hops: sim -> observer -> monitor, 50 Hz); with ``--streams vehicle``, to
   ``/joint_states``, ``/vehicle/normal_reaction`` and ``/vehicle/margins``. "observer: added
   hop" is, per sample, the R_z receipt minus the travel receipt. For vehicle streams the
   target holds the wheel loads' p99 (stamp to receipt) against the raw one-hop p99 of the
   four-joint message, measured alike (1.5x), and the added hop is shown against the raw
   relay's.

Latency is the probe's receipt time minus the sample's stamp. Both senders release each
sample when it is due (``publish_period`` 1 ms), so the figures include the same pacing.
CPU per process comes from /proc over a steady window; loss from ``rz graph``'s summary.

Usage: ``python -m bench.bench_latency [duration_s]``; :func:`run` serves ``bench/run.py``.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from bench.latency_nodes import load_delays, load_receipts
from bench.procstat import children, cpu_seconds, machine_times

HERE = Path(__file__).resolve().parent
RZ = str(Path(sys.executable).parent / "rz")
WARMUP = 1.0  # s of receipts dropped after the first one: discovery and start-up


def bench_env() -> dict[str, str]:
    """The environment of the benchmark's processes: their own ROS domain (``RZ_BENCH_DOMAIN``), localhost only."""
    domain = os.environ.get("RZ_BENCH_DOMAIN", str(150 + os.getpid() % 70))
    return dict(os.environ, ROS_DOMAIN_ID=domain, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")


def stats(delays_s: np.ndarray) -> dict[str, float]:
    """p50, p99 and max [ms] and the count."""
    if delays_s.size == 0:
        return {"count": 0, "p50_ms": float("nan"), "p99_ms": float("nan"), "max_ms": float("nan")}
    p50, p99 = np.percentile(delays_s, [50, 99])
    return {"count": int(delays_s.size), "p50_ms": 1e3 * float(p50), "p99_ms": 1e3 * float(p99),
            "max_ms": 1e3 * float(delays_s.max())}


def _steady(delay: np.ndarray, received: np.ndarray) -> np.ndarray:
    return delay[received >= received.min() + WARMUP] if received.size else delay


def _cpu_or_none(pid: int) -> float | None:
    try:
        return cpu_seconds(pid)
    except OSError:  # the process has ended
        return None


def start_node(role: str, env: dict[str, str], *params: str) -> subprocess.Popen[bytes]:
    """Start one of ``latency_nodes.py``'s minimal rclpy nodes (``source``, ``relay``, ``sink``) with ``-p`` params."""
    args = [sys.executable, str(HERE / "latency_nodes.py"), role, "--ros-args"]
    for p in params:
        args += ["-p", p]
    return subprocess.Popen(args, env=env)


def stop_processes(*processes: subprocess.Popen[Any]) -> None:
    """SIGINT every process still running, then wait up to 30 s for each."""
    for p in processes:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    for p in processes:
        p.wait(timeout=30)


class CpuWindow:
    """CPU of a set of processes, and of the machine, between :meth:`begin` and :meth:`end`."""

    def begin(self, pids: dict[int, str]) -> None:
        self.pids = pids
        self.t0, self.machine0 = time.monotonic(), machine_times()
        self.cpu0 = {p: _cpu_or_none(p) for p in pids}

    def end(self) -> dict[str, Any]:
        wall = time.monotonic() - self.t0
        (m1, i1), (m0, i0) = machine_times(), self.machine0
        now = {p: _cpu_or_none(p) for p in self.pids}
        # A process that ended inside the window counts as nothing rather than failing the run.
        used = {self.pids[p]: (now[p] - self.cpu0[p]) / wall if now[p] is not None and self.cpu0[p] is not None
                else 0.0 for p in self.pids}
        return {"window_s": wall, "cpu_percent": {k: 100 * v for k, v in used.items()},
                "total_percent": 100 * sum(used.values()), "machine_idle_percent": 100 * (i1 - i0) / (m1 - m0)}


def raw_floor(duration: float, tmp: Path, settle: float = 4.0, joints: int = 1) -> dict[str, Any]:
    """One- and two-hop latency, and CPU per message, of the minimal rclpy nodes (a JointState of ``joints``)."""
    env = bench_env()
    out = tmp / f"raw_{joints}.npz"
    sink = start_node("sink", env, f"output:={out}",
                      'topics:=["/raw/travel:sensor_msgs/msg/JointState", '
                      '"/raw/relayed:geometry_msgs/msg/WrenchStamped"]')
    relay = start_node("relay", env)
    source = start_node("source", env, f"duration:={duration}", "wait_subscribers:=2", f"joints:={joints}")
    window = CpuWindow()
    time.sleep(min(settle, duration / 2))
    window.begin({p.pid: n for p, n in ((source, "source"), (relay, "relay"), (sink, "sink"))})
    time.sleep(max(duration - settle - 2.0, 1.0))
    cpu = window.end()
    source.wait(timeout=duration + 60)
    time.sleep(0.5)
    stop_processes(relay, sink)
    delays = load_delays(str(out))
    one, two = (_steady(*delays[t]) for t in ("/raw/travel", "/raw/relayed"))
    relay_added = added(load_receipts(str(out)), "/raw/relayed", "/raw/travel")
    rate = 1000.0
    # CPU per message: the source sends, the relay receives and sends, the sink receives two streams.
    per_message = {"source_send_us": cpu["cpu_percent"]["source"] / 100 / rate * 1e6,
                   "relay_receive_and_send_us": cpu["cpu_percent"]["relay"] / 100 / rate * 1e6,
                   "sink_receive_us": cpu["cpu_percent"]["sink"] / 100 / (2 * rate) * 1e6}
    return {"joints": joints, "one_hop": stats(one), "two_hop": stats(two), "relay_added": stats(relay_added),
            "cpu": cpu, "cpu_per_message": per_message}


def added(receipts: dict[str, tuple[np.ndarray, np.ndarray]], later: str, earlier: str) -> np.ndarray:
    """Per sample, how much later topic ``later`` arrived than ``earlier`` [s], matched by exact stamp."""
    (s1, r1), (s2, r2) = receipts[later], receipts[earlier]
    start = min(r1.min(), r2.min()) + int(WARMUP * 1e9) if r1.size and r2.size else 0
    _, i, j = np.intersect1d(s1, s2, return_indices=True)
    keep = (r1[i] >= start) & (r2[j] >= start)
    return (r1[i][keep] - r2[j][keep]) / 1e9


def target_ratio(corners: str) -> float:
    """The issue's p99 target against the raw two-hop p99: 1.5x at 1 corner, 3x at 4."""
    return 1.5 if corners.count(",") == 0 else 3.0


#: % of one core for the whole 4-corner graph with recording, by layout: the vehicle-vector issue's budget
#: (at most one core in separate processes, half a core composed).
CPU_TARGET = {"processes": 100.0, "composed": 50.0}
VEHICLE_ADDED_TARGET = 1.5  # vehicle streams: stamp -> wheel loads p99 against the raw one hop of that size
# The probe's topics: travel (one hop), R_z (two hops: sim -> observer), margins (three hops, a window's rate).
PROBE = {"corner": {"travel_one_hop": "/fl/suspension/travel:sensor_msgs/msg/JointState",
                    "normal_reaction_two_hops": "/fl/normal_reaction:geometry_msgs/msg/WrenchStamped",
                    "margins_three_hops": "/fl/margins:geometry_msgs/msg/Vector3Stamped"},
         "vehicle": {"travel_one_hop": "/joint_states:sensor_msgs/msg/JointState",
                     "normal_reaction_two_hops": "/vehicle/normal_reaction:rz_interfaces/msg/WheelLoads",
                     "margins_three_hops": "/vehicle/margins:rz_interfaces/msg/WheelMargins"}}


def graph(corners: str, duration: float, tmp: Path, publish_period: float = 0.001,
          layout: str = "processes", settle: float = 8.0, streams: str = "corner") -> dict[str, Any]:
    """Latency at the probe, CPU per process and loss of ``rz graph --layout --streams`` (active, 1 kHz,
    recording)."""
    env = bench_env()
    tag = f"{corners.count(',') + 1}_{publish_period:g}_{layout}_{streams}"
    out = tmp / f"graph_{tag}.npz"
    params = tmp / "params.yaml"
    params.write_text(f"/**:\n  ros__parameters:\n    publish_period: {publish_period}\n")
    probe = PROBE[streams]
    sink = start_node("sink", env, f"output:={out}", "topics:=" + json.dumps(list(probe.values())))
    bag = tmp / f"bag_{tag}"
    proc = subprocess.Popen([RZ, "graph", "--duration", str(duration), "--corners", corners, "--mode", "active",
                             "--params", str(params), "--bag", str(bag), "--layout", layout, "--streams", streams],
                            env=env, stdout=subprocess.PIPE, text=True)
    started = time.monotonic()
    expected = 1 if layout == "composed" else 4  # the processes rz graph starts (the load balance aside)
    while len(children(proc.pid)) < expected and proc.poll() is None and time.monotonic() - started < 60.0:
        time.sleep(0.1)
    time.sleep(settle)  # then start-up: discovery, the simulator's wait_for
    window = CpuWindow()
    window.begin(children(proc.pid))
    # The window closes before the drive ends: the simulator (with --layout composed, the whole
    # graph) exits at the end of the drive, and a process that ended inside it would count as 0.
    time.sleep(max(duration - settle, 1.0))
    cpu = window.end()
    summary, _ = proc.communicate(timeout=duration + 120)
    stop_processes(sink)
    delays = load_delays(str(out))
    hops = {k: entry.partition(":")[0] for k, entry in probe.items()}
    dropped = [line.strip() for line in summary.splitlines() if "dropped" in line]
    return {"corners": corners, "publish_period_s": publish_period, "layout": layout, "streams": streams,
            **{k: stats(_steady(*delays[t])) for k, t in hops.items()},
            "observer_added": stats(added(load_receipts(str(out)), hops["normal_reaction_two_hops"],
                                          hops["travel_one_hop"])),
            "cpu": cpu, "loss": dropped, "exit_status": proc.returncode}


def run(quick: bool = False, duration: float | None = None) -> dict[str, Any]:
    """The whole latency section: the floors, then 1 and 4 corners (``quick``: 4 corners on vehicle streams,
    short: the figures only show that the section runs)."""
    seconds = duration or (2.0 if quick else 20.0)
    settle = 2.0 if quick else 8.0
    four = "fl,fr,rl,rr"
    with tempfile.TemporaryDirectory() as tmp:
        result: dict[str, Any] = {"duration_s": seconds, "floor": raw_floor(seconds, Path(tmp), min(settle, 4.0)),
                                  "floor_vehicle": raw_floor(seconds, Path(tmp), min(settle, 4.0), joints=4)}
        runs = [(four, 0.001, "processes", "vehicle")] if quick else [
            ("fl", 0.001, "processes", "corner"), ("fl", 0.001, "composed", "corner"),
            (four, 0.001, "processes", "corner"), (four, 0.001, "composed", "corner"),
            (four, 0.01, "processes", "corner"), (four, 0.001, "processes", "vehicle"),
            (four, 0.001, "composed", "vehicle")]
        result["graph"] = [graph(c, seconds + settle if quick else seconds, Path(tmp), period, layout, settle, streams)
                           for c, period, layout, streams in runs]
    floor = result["floor"]["two_hop"]["p99_ms"]
    one_hop_4 = result["floor_vehicle"]["one_hop"]["p99_ms"]
    for g in result["graph"]:
        g["p99_ratio_to_raw_two_hop"] = g["normal_reaction_two_hops"]["p99_ms"] / floor
        g["target_ratio"] = target_ratio(g["corners"])
        g["meets_latency_target"] = g["p99_ratio_to_raw_two_hop"] <= g["target_ratio"]
        if g["streams"] == "vehicle":
            # The target: travel to wheel loads, from the sample's stamp to the WheelLoads' receipt (pacing and
            # the travel hop included), against one raw hop of the same size measured alike (stamp to receipt).
            g["wheel_loads_p99_ratio_to_raw_one_hop"] = g["normal_reaction_two_hops"]["p99_ms"] / one_hop_4
            g["meets_wheel_loads_target"] = g["wheel_loads_p99_ratio_to_raw_one_hop"] <= VEHICLE_ADDED_TARGET
            # Beside it, the observer's own hop (receipt to receipt) against the raw relay's added hop.
            g["added_p99_ratio_to_raw_relay"] = (g["observer_added"]["p99_ms"]
                                                 / result["floor_vehicle"]["relay_added"]["p99_ms"])
        if g["corners"].count(",") == 3:
            g["cpu_target_percent"] = CPU_TARGET[g["layout"]]
            g["meets_cpu_target"] = g["cpu"]["total_percent"] <= CPU_TARGET[g["layout"]]
    return result


def report(result: dict[str, Any]) -> list[str]:
    """The section as table lines."""
    f = result["floor"]
    lines = ["| path | p50 ms | p99 ms | max ms | p99 / raw two-hop p99 |", "|---|---|---|---|---|"]
    for name, s in (("raw one hop", f["one_hop"]), ("raw two hops", f["two_hop"]),
                    ("raw relay: added hop", f["relay_added"])):
        lines.append(f"| {name} | {s['p50_ms']:.3f} | {s['p99_ms']:.3f} | {s['max_ms']:.2f} | "
                     f"{s['p99_ms'] / f['two_hop']['p99_ms']:.2f} |")
    v = result["floor_vehicle"]["one_hop"]
    lines.append(f"| raw one hop, 4-joint JointState | {v['p50_ms']:.3f} | {v['p99_ms']:.3f} | {v['max_ms']:.2f} | "
                 f"{v['p99_ms'] / f['two_hop']['p99_ms']:.2f} |")
    for g in result["graph"]:
        n = g["corners"].count(",") + 1
        for key, label in (("travel_one_hop", "travel"), ("normal_reaction_two_hops", "R_z"),
                           ("margins_three_hops", "margins"), ("observer_added", "observer: added hop")):
            s = g[key]
            lines.append(f"| {n} corner{'s' if n > 1 else ''}, {1e3 * g['publish_period_s']:g} ms wake, "
                         f"{g.get('layout', 'processes')}, {g.get('streams', 'corner')} streams: {label} "
                         f"| {s['p50_ms']:.3f} | {s['p99_ms']:.3f} | {s['max_ms']:.2f} "
                         f"| {s['p99_ms'] / f['two_hop']['p99_ms']:.2f} |")
    for g in result["graph"]:
        if "wheel_loads_p99_ratio_to_raw_one_hop" in g:
            lines.append(f"vehicle streams, {g['layout']}: stamp -> wheel loads p99 "
                         f"{g['normal_reaction_two_hops']['p99_ms']:.3f} ms = "
                         f"{g['wheel_loads_p99_ratio_to_raw_one_hop']:.2f}x the raw one hop of a 4-joint JointState "
                         f"(target {VEHICLE_ADDED_TARGET:g}x); the observer's added hop p99 "
                         f"{g['observer_added']['p99_ms']:.3f} ms = {g['added_p99_ratio_to_raw_relay']:.2f}x the raw "
                         f"relay's; stamp -> margins p99 {g['margins_three_hops']['p99_ms']:.3f} ms")
    lines.append("")
    per = f["cpu_per_message"]
    lines.append(f"raw pair CPU per message: send {per['source_send_us']:.1f} us, "
                 f"relay {per['relay_receive_and_send_us']:.1f} us, receive {per['sink_receive_us']:.1f} us")
    for g in result["graph"]:
        cpu = g["cpu"]
        parts = ", ".join(f"{k} {v:.0f} %" for k, v in sorted(cpu["cpu_percent"].items()))
        lines.append(f"{g['corners']} ({1e3 * g['publish_period_s']:g} ms wake, {g.get('layout', 'processes')}, "
                     f"{g.get('streams', 'corner')} streams): "
                     f"{cpu['total_percent']:.0f} % of a core ({parts}); "
                     f"machine idle {cpu['machine_idle_percent']:.0f} %; " + "; ".join(g["loss"]))
    return lines


if __name__ == "__main__":
    result = run(duration=float(sys.argv[1]) if len(sys.argv) > 1 else None)
    print("\n".join(report(result)))
    print(json.dumps(result, indent=1))
