"""Grid points per minute of ``rz sweep`` (10 s of 1 kHz simulation per point), with 1 and 2 workers.

Usage: ``python -m bench.bench_sweep [points]``.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from rz_bringup.sweep import run_sweep

TARGET = 60.0  # points per minute


def run(points: int = 120) -> dict[str, Any]:
    """Points per minute with 1 and 2 workers, and the scaling between them."""
    seeds = list(range(max(points // 8, 1)))
    grid = ("soil: [norfolk_sandy_loam, dry_sand]\nmode: [passive, active]\nspeed_kph: [20, 40]\n"
            f"seed: {seeds}\nduration_s: 10\n")
    rates: dict[int, float] = {}
    with tempfile.TemporaryDirectory() as tmp, open(os.devnull, "w") as devnull:
        path = Path(tmp) / "grid.yaml"
        path.write_text(grid)
        for workers in (1, 2):
            start = time.perf_counter()
            added = run_sweep(path, Path(tmp) / f"w{workers}.sqlite", workers, out=devnull)
            rates[workers] = added / (time.perf_counter() - start) * 60.0
    return {"points": 8 * len(seeds), "points_per_min": rates, "scaling": rates[2] / rates[1],
            "target_points_per_min": TARGET}


def main() -> None:
    result = run(int(sys.argv[1]) if len(sys.argv) > 1 else 120)
    print(f"{'workers':<10}{'points/min':>12}")
    for workers, rate in result["points_per_min"].items():
        print(f"{workers:<10}{rate:>12.0f}")
    print(f"scaling 1 -> 2 workers: {result['scaling']:.2f}x (target: >= {TARGET:g} points/min)")


if __name__ == "__main__":
    main()
