"""CPU budget of the live graph: per-process and total CPU, and the machine's idle share.

Runs ``rz graph`` for 1 and 4 corners at 1 kHz and samples /proc over a steady window
(after start-up, before the drive ends). Usage:
``python bench/bench_graph.py [duration] [corners ...] [--layout processes|composed]``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from procstat import children as _children
from procstat import cpu_seconds as _cpu
from procstat import machine_times as _machine


def measure(corners: str, duration: float, layout: str = "processes") -> None:
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
                   ROS_DOMAIN_ID=os.environ.get("ROS_DOMAIN_ID", "61"))
        rz = str(Path(sys.executable).parent / "rz")
        proc = subprocess.Popen([rz, "graph", "--duration", str(duration), "--corners", corners, "--mode", "active",
                                 "--bag", f"{tmp}/bag", "--layout", layout], env=env, stdout=subprocess.PIPE, text=True)
        time.sleep(8.0)
        kids = _children(proc.pid)
        t0, (m0, i0) = time.monotonic(), _machine()
        c0 = {p: _cpu(p) for p in kids}
        time.sleep(max(duration - 6.0, 2.0))
        t1, (m1, i1) = time.monotonic(), _machine()
        c1 = {p: _cpu(p) for p in kids}
        out, _ = proc.communicate(timeout=120)
    wall = t1 - t0
    print(f"corners {corners}, layout {layout}: steady window {wall:.1f} s")
    total = 0.0
    for p, name in kids.items():
        used = (c1[p] - c0[p]) / wall
        total += used
        print(f"  {name:<28}{100 * used:6.1f} % of a core")
    print(f"  {'all nodes':<28}{100 * total:6.1f} % of a core ({100 * total / os.cpu_count():.1f} % of the machine)")
    print(f"  machine idle {100 * (i1 - i0) / (m1 - m0):.1f} % (target >= 33.3 %)")
    print("  " + "\n  ".join(line for line in out.splitlines() if "dropped" in line or "samples" in line))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("duration", nargs="?", type=float, default=20.0)
    parser.add_argument("corners", nargs="*", default=["fl", "fl,fr,rl,rr"])
    parser.add_argument("--layout", default="processes", choices=("processes", "composed"))
    options = parser.parse_args()
    for corners in options.corners:
        measure(corners, options.duration, options.layout)
