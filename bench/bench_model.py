"""Benchmark of the forward model: one simulated hour of one corner at 1 kHz, and batches.

Prints wall time and simulated seconds per wall second, side by side for each mode, and
the batch path against the same scenarios run one by one (both measured in the same run). Then the
live simulator's way: the same corner in blocks of ``sim_publisher.corner_samples.BLOCK`` samples, as
``corner_sim`` simulates it while it publishes (each block starts from the last one's state).
Run with ``python -m bench.bench_model [--quick]``; ``bench/run.py`` calls :func:`run`.
"""

from __future__ import annotations

import argparse
import dataclasses
import platform
import time
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np

from rz_model.parameters.conventions import paper_from_height
from rz_model.parameters.params import SuspensionParams
from rz_model.physics.drive import drive
from rz_model.physics.dynamics import CornerModel
from rz_model.physics.scenario import Scenario, terrain_for
from rz_model.physics.stream import CornerStream
from rz_model.physics.terrain import TerrainParams
from sim_publisher.corner_samples import BLOCK

__all__ = ["run"]

T = TypeVar("T")


def _timed(fn: Callable[[], T]) -> tuple[float, T]:
    start = time.perf_counter()
    out = fn()
    return time.perf_counter() - start, out


def run(quick: bool = False) -> dict[str, Any]:
    """Simulated seconds per wall second: one corner per mode, and batches against one-by-one calls.

    Args:
        quick: 60 s instead of one hour (the batch is 16 x 3.75 s instead of 16 x 225 s).
    """
    seconds = 60.0 if quick else 3600.0
    base = Scenario(terrain=TerrainParams(length=seconds * 40 / 3.6 + 100.0))
    terrain_s, profile = _timed(lambda: terrain_for(base))
    out: dict[str, Any] = {"simulated_s": seconds, "rate_hz": base.rate_hz, "terrain_generation_s": terrain_s,
                           "one_corner": {}, "batch": {}, "live_blocks": {}}
    for mode in ("passive", "active", "semi_active"):
        scenario = dataclasses.replace(base, suspension=SuspensionParams(mode=mode))
        wall, result = _timed(lambda scenario=scenario: drive(scenario, seconds, profile=profile))
        assert result.trajectory.normal_reaction.size == int(seconds * base.rate_hz)
        out["one_corner"][mode] = {"wall_s": wall, "sim_s_per_wall_s": seconds / wall}
    live_s = 10.0 if quick else 120.0
    for mode in ("passive", "active", "semi_active"):
        scenario = dataclasses.replace(base, suspension=SuspensionParams(mode=mode))
        stream = CornerStream(scenario, profile)
        blocks = round(live_s * base.rate_hz / BLOCK)
        wall, _ = _timed(lambda stream=stream, blocks=blocks: [stream.next_block(BLOCK) for _ in range(blocks)])
        out["live_blocks"][mode] = {"block": BLOCK, "simulated_s": live_s, "wall_s": wall,
                                    "sim_s_per_wall_s": live_s / wall, "cpu_percent_per_corner": 100.0 * wall / live_s}
    batch, each = 16, seconds / 16  # 16 scenarios sharing the simulated time
    n = int(each * base.rate_hz)
    grounds = np.empty((batch, n + 1))
    for b in range(batch):
        x = each * base.speed * b + base.speed * np.arange(n + 1) / base.rate_hz  # 16 different stretches of track
        grounds[b] = paper_from_height(profile.height_at(x))
    for mode in ("passive", "semi_active"):
        model = CornerModel(base.corner, SuspensionParams(mode=mode), base.rate_hz)
        wall_batch, _ = _timed(lambda model=model: model.simulate(grounds))
        wall_loop, _ = _timed(lambda model=model: [model.simulate(g) for g in grounds])
        out["batch"][mode] = {"scenarios": batch, "each_s": each, "wall_s": wall_batch, "one_by_one_wall_s": wall_loop,
                              "sim_s_per_wall_s": batch * each / wall_batch,
                              "one_by_one_sim_s_per_wall_s": batch * each / wall_loop,
                              "speedup": wall_loop / wall_batch}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description="forward-model throughput")
    parser.add_argument("--quick", action="store_true", help="60 s instead of one hour")
    result = run(parser.parse_args().quick)
    seconds = result["simulated_s"]
    print(f"machine: {platform.machine()}, {platform.python_implementation()} {platform.python_version()}")
    print(f"terrain generation: {result['terrain_generation_s']:.2f} s")
    print(f"{f'one corner, {seconds:g} s at 1 kHz':<34}{'wall s':>8}{'sim s / wall s':>16}")
    for mode, r in result["one_corner"].items():
        print(f"{mode:<34}{r['wall_s']:>8.2f}{r['sim_s_per_wall_s']:>16.0f}")
    for mode, r in result["batch"].items():
        title = f"batch of 16 x {r['each_s']:g} s ({mode})"
        print(f"{title:<34}{'wall s':>8}{'sim s / wall s':>16}")
        print(f"{'one vectorised call':<34}{r['wall_s']:>8.2f}{r['sim_s_per_wall_s']:>16.0f}")
        print(f"{'16 calls one by one':<34}{r['one_by_one_wall_s']:>8.2f}{r['one_by_one_sim_s_per_wall_s']:>16.0f}")
        print(f"batch / one-by-one speed ratio: {r['speedup']:.2f}")


if __name__ == "__main__":
    main()
