"""The Foxglove bridge under load: its CPU, messages delivered per second, and end-to-end latency.

For 1 and 4 corners, ``rz graph --foxglove`` (active, 1 kHz, recording) runs with one client,
Foxglove's own ``@foxglove/ws-protocol`` in node (``tests/js/foxglove_client.js bench``),
subscribed to every channel, and beside it the raw rclpy probe of ``bench_latency.py``
(``latency_nodes.py sink``) on ``/fl/suspension/travel``: the floor, one rclpy hop, measured in
the same run. Latency = receipt minus the header stamp (the simulator stamps at publish), on
the same clock. Then the 4-corner graph again with the bridge and no client: the budget (a third
of the two cores idle, no loss) must still hold.

Usage: ``python -m bench.bench_bridge [duration_s]`` (needs ``make test-deps`` for the client);
:func:`run` serves ``bench/run.py``.
"""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from bench.bench_latency import RZ, WARMUP, CpuWindow, bench_env, start_node, stats, stop_processes
from bench.latency_nodes import load_delays
from bench.procstat import children

CLIENT = Path(__file__).resolve().parents[1] / "tests" / "js" / "foxglove_client.js"
TRAVEL = "/fl/suspension/travel"


def _after_warmup(delay: np.ndarray, received: np.ndarray) -> np.ndarray:
    return delay[received >= received.min() + WARMUP] if received.size else delay


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def measure(corners: str, duration: float, tmp: Path, client: bool = True, bridge: bool = True) -> dict[str, Any]:
    """One drive with the bridge (or without: the reference): CPU per process, loss, and (with
    ``client``) throughput and latency."""
    env = bench_env()
    n = corners.count(",") + 1
    client = client and bridge
    port, tag = _free_port(), f"{n}_{'client' if client else 'idle' if bridge else 'none'}"
    probe_out, client_out = tmp / f"probe_{tag}.npz", tmp / f"client_{tag}.json"
    sink = start_node("sink", env, f"output:={probe_out}", f'topics:=["{TRAVEL}:sensor_msgs/msg/JointState"]')
    proc = subprocess.Popen([RZ, "graph", "--duration", str(duration), "--corners", corners, "--mode", "active",
                             "--bag", str(tmp / f"bag_{tag}"), *(["--foxglove", str(port)] if bridge else [])], env=env,
                            stdout=subprocess.PIPE, text=True)
    node = None
    deadline = time.monotonic() + 60
    while bridge and time.monotonic() < deadline:  # the bridge listens once its process has started
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                break
        time.sleep(0.2)
    if client:
        node = subprocess.Popen(["node", str(CLIENT), "bench", f"ws://127.0.0.1:{port}", str(duration - 10.0),
                                 str(client_out)], cwd=CLIENT.parent)
    time.sleep(8.0)
    window = CpuWindow()
    window.begin(children(proc.pid))
    time.sleep(max(duration - 10.0, 1.0))
    cpu = window.end()
    summary, _ = proc.communicate(timeout=duration + 120)
    stop_processes(sink)
    if node is not None:
        node.wait(timeout=60)
    bridge_cpu = next((v for k, v in cpu["cpu_percent"].items() if "bridge" in k), 0.0)
    result: dict[str, Any] = {
        "corners": corners, "bridge": bridge, "client": client, "bridge_cpu_percent": bridge_cpu, "cpu": cpu,
        "loss": [ln.strip() for ln in summary.splitlines() if "dropped" in ln], "exit_status": proc.returncode,
        "raw_rclpy_hop": stats(_after_warmup(*load_delays(str(probe_out))[TRAVEL]))}
    if node is not None:
        got = json.loads(client_out.read_text())
        result["delivered_per_s"] = sum(got["counts"].values()) / got["window_s"]
        result["client_travel"] = stats(np.asarray(got["delays_ms"].get(TRAVEL, []), dtype=float) / 1e3)
        result["client_normal_reaction"] = stats(
            np.asarray(got["delays_ms"].get("/fl/normal_reaction", []), dtype=float) / 1e3)
    return result


def run(quick: bool = False, duration: float | None = None) -> dict[str, Any]:
    """1 and 4 corners with a client, then 4 corners with the bridge and no client, and without a
    bridge (the machine's reference in the same run; ``quick``: 1 corner, short)."""
    seconds = duration or (14.0 if quick else 25.0)
    cases = [("fl", True, True)] if quick else [("fl", True, True), ("fl,fr,rl,rr", True, True),
                                                ("fl,fr,rl,rr", False, True), ("fl,fr,rl,rr", False, False)]
    with tempfile.TemporaryDirectory() as tmp:
        return {"duration_s": seconds, "warmup_s": WARMUP,
                "runs": [measure(c, seconds, Path(tmp), client, bridge) for c, client, bridge in cases]}


def report(result: dict[str, Any]) -> list[str]:
    """The figures as text lines."""
    lines = []
    for r in result["runs"]:
        head = f"{r['corners']:<12} {'client' if r['client'] else 'no client' if r['bridge'] else 'no bridge':<9}"
        raw = r["raw_rclpy_hop"]
        line = (f"{head} bridge {r['bridge_cpu_percent']:5.1f} % of a core, machine idle "
                f"{r['cpu']['machine_idle_percent']:5.1f} %; raw rclpy hop p50/p99 {raw['p50_ms']:.2f}/"
                f"{raw['p99_ms']:.2f} ms")
        if r["client"]:
            t, nr = r["client_travel"], r["client_normal_reaction"]
            line += (f"; delivered {r['delivered_per_s']:.0f} msg/s; client travel p50/p99 {t['p50_ms']:.2f}/"
                     f"{t['p99_ms']:.2f} ms, normal_reaction {nr['p50_ms']:.2f}/{nr['p99_ms']:.2f} ms")
        lines.append(line + f"; {'; '.join(r['loss'])}")
    return lines


if __name__ == "__main__":
    res = run(duration=float(sys.argv[1]) if len(sys.argv) > 1 else None)
    print("\n".join(report(res)))
    print(json.dumps(res, indent=1, default=float))
