"""CPU time and resident memory of processes, read from /proc (Linux)."""

from __future__ import annotations

import os
from pathlib import Path

TICK = os.sysconf("SC_CLK_TCK")


def machine_times() -> tuple[int, int]:
    """(total, idle + iowait) jiffies of the whole machine since boot."""
    fields = [int(v) for v in Path("/proc/stat").read_text().splitlines()[0].split()[1:]]
    return sum(fields), fields[3] + fields[4]


def children(pid: int) -> dict[int, str]:
    """Direct children of ``pid``, named by their first ``rz_*``/``sim_*``/bench argument."""
    out = {}
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            stat = (proc / "stat").read_text()
            if int(stat.rsplit(")", 1)[1].split()[1]) != pid:
                continue
            cmd = [c.decode() for c in (proc / "cmdline").read_bytes().split(b"\0") if c]
        except (OSError, IndexError, ValueError):
            continue
        if not cmd:  # exiting (a zombie has no command line): not a child to measure
            continue
        module = next((c for c in cmd if c.startswith(("rz_", "sim_"))), None)
        script = next((i for i, c in enumerate(cmd) if c.endswith(".py")), None)
        if module is not None:
            out[int(proc.name)] = module
        elif script is not None:  # a bench script: its name and its role
            out[int(proc.name)] = " ".join([Path(cmd[script]).name, *cmd[script + 1:script + 2]])
        else:
            out[int(proc.name)] = cmd[0]
    return out


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of ``pid`` [s]."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICK


def resident_bytes(pid: int) -> int:
    """Resident set size of ``pid`` [bytes]."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) * 1024
    raise OSError(f"no VmRSS for {pid}")
