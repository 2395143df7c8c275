"""CPU of rz graph's live status line: the rz process's own CPU during a drive, with and without it.

    python -m bench.bench_status [seconds] [corners]   # default 35 s, fl,fr,rl,rr

Runs the drive three times: on a pseudo-terminal (the line rewritten once a second), through a
pipe (a plain line every 10 s) and with --quiet. The rz process's own utime + stime (its
children, the nodes, are not counted) is sampled every 0.25 s; the figure is its rate over the
25 s before the simulator ends, when the drive runs in every case.
"""

from __future__ import annotations

import os
import pty
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from bench.bench_latency import stop_processes
from bench.procstat import children, cpu_seconds

RZ = str(Path(sys.executable).parent / "rz")
WINDOW = 25.0


def _drain(fd: int) -> None:
    try:
        while os.read(fd, 1 << 16):
            pass
    except OSError:  # nothing more for now (or the terminal has closed)
        return


def measure(mode: str, duration: float, corners: str) -> tuple[float, float]:
    """(% of a core during the drive, CPU seconds of the whole run) of the rz process in ``mode``."""
    with tempfile.TemporaryDirectory() as tmp:
        args = [RZ, "graph", "--duration", str(duration), "--corners", corners, "--mode", "active",
                "--bag", f"{tmp}/bag", *(["--quiet"] if mode == "quiet" else [])]
        env = dict(os.environ, ROS_DOMAIN_ID=os.environ.get("ROS_DOMAIN_ID", "61"), COLUMNS="200")
        env.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)  # rz graph's default: LOCALHOST
        master = None
        if mode == "pipe":
            proc = subprocess.Popen(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
            assert proc.stdout is not None
            os.set_blocking(proc.stdout.fileno(), False)
            out_fd = proc.stdout.fileno()
        else:
            master, slave = pty.openpty()
            proc = subprocess.Popen(args, env=env, stdin=slave, stdout=slave, stderr=slave)
            os.close(slave)
            os.set_blocking(master, False)
            out_fd = master
        t0 = time.monotonic()
        series: list[tuple[float, float]] = []
        sim: int | None = None
        sim_end: float | None = None
        try:  # a failure here must not leave the graph running (rz graph SIGINTs its nodes)
            while proc.poll() is None:
                now = time.monotonic() - t0
                try:
                    series.append((now, cpu_seconds(proc.pid)))
                except OSError:
                    break
                if sim is None:
                    sim = next((p for p, name in children(proc.pid).items() if name.startswith("sim_publisher")), None)
                elif sim_end is None and sim not in children(proc.pid):
                    sim_end = now
                _drain(out_fd)
                time.sleep(0.25)
        finally:
            stop_processes(proc)
            if master is not None:
                os.close(master)
    if sim_end is None:
        raise RuntimeError(f"{mode}: the simulator's end was not seen")
    window = [x for x in series if sim_end - WINDOW <= x[0] <= sim_end]
    (ta, ca), (tb, cb) = window[0], window[-1]
    return 100.0 * (cb - ca) / (tb - ta), series[-1][1]


def run(duration: float = 35.0, corners: str = "fl,fr,rl,rr") -> dict[str, Any]:
    """The rz process's CPU with the status line on a terminal, through a pipe, and with --quiet."""
    if duration < WINDOW + 5.0:
        raise ValueError(f"duration must be at least {WINDOW + 5.0:g} s, got {duration:g}")
    modes = {}
    for mode in ("tty", "pipe", "quiet"):
        rate, total = measure(mode, duration, corners)
        modes[mode] = {"percent_of_a_core": rate, "cpu_s": total}
    return {"duration_s": duration, "corners": corners, "window_s": WINDOW, "modes": modes}


def main() -> None:
    duration = float(sys.argv[1]) if len(sys.argv) > 1 else 35.0
    corners = sys.argv[2] if len(sys.argv) > 2 else "fl,fr,rl,rr"
    result = run(duration, corners)
    print(f"rz process CPU, corners {corners}, {duration:g} s drives (window: the {WINDOW:g} s before the sim ends)")
    for mode, m in result["modes"].items():
        print(f"  {mode:<6}{m['percent_of_a_core']:6.2f} % of a core during the drive; {m['cpu_s']:6.2f} s CPU over "
              "the whole run")


if __name__ == "__main__":
    main()
