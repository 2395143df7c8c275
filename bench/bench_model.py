"""Benchmark of the forward model: one simulated hour of one corner at 1 kHz, and batches.

Prints wall time and simulated seconds per wall second, side by side for each mode, and
the batch path against the same scenarios run one by one. Run with ``make bench``.
"""

from __future__ import annotations

import dataclasses
import platform
import time

import numpy as np

from rz_model.conventions import paper_from_height
from rz_model.dynamics import CornerModel
from rz_model.params import SuspensionParams
from rz_model.scenario import Scenario, drive, terrain_for
from rz_model.terrain import TerrainParams


def _timed(fn):
    start = time.perf_counter()
    out = fn()
    return time.perf_counter() - start, out


def main() -> None:
    hour = 3600.0
    base = Scenario(terrain=TerrainParams(length=hour * 40 / 3.6 + 100.0))
    terrain_s, profile = _timed(lambda: terrain_for(base))
    print(f"machine: {platform.machine()}, {platform.python_implementation()} {platform.python_version()}")
    print(f"terrain generation, {profile.length / 1e3:.1f} km at {base.terrain.spacing} m: {terrain_s:.2f} s")
    print(f"{'one corner, 3600 s at 1 kHz':<34}{'wall s':>8}{'sim s / wall s':>16}")
    for mode in ("passive", "active", "semi_active"):
        scenario = dataclasses.replace(base, suspension=SuspensionParams(mode=mode))
        wall, run = _timed(lambda: drive(scenario, hour, profile=profile))
        assert run.trajectory.normal_reaction.size == int(hour * 1000)
        print(f"{mode:<34}{wall:>8.2f}{hour / wall:>16.0f}")

    batch, each = 16, 225.0  # 16 scenarios x 225 s = one simulated hour
    rate = base.rate_hz
    n = int(each * rate)
    grounds = np.empty((batch, n + 1))
    for b in range(batch):
        offset = 1000.0 * b  # 16 different stretches of track
        x = offset + base.speed * np.arange(n + 1) / rate
        grounds[b] = paper_from_height(profile.height_at(x))
    print(f"{'batch of 16 x 225 s (passive)':<34}{'wall s':>8}{'sim s / wall s':>16}")
    model = CornerModel(base.corner, base.suspension, rate)
    wall_batch, _ = _timed(lambda: model.simulate(grounds))
    wall_loop, _ = _timed(lambda: [model.simulate(g) for g in grounds])
    print(f"{'one vectorised call':<34}{wall_batch:>8.2f}{batch * each / wall_batch:>16.0f}")
    print(f"{'16 calls one by one':<34}{wall_loop:>8.2f}{batch * each / wall_loop:>16.0f}")
    print(f"batch / one-by-one speed ratio: {wall_loop / wall_batch:.2f}")
    semi = CornerModel(base.corner, SuspensionParams(mode="semi_active"), rate)
    print(f"{'batch of 16 x 225 s (semi_active)':<34}{'wall s':>8}{'sim s / wall s':>16}")
    wall_batch, _ = _timed(lambda: semi.simulate(grounds))
    wall_loop, _ = _timed(lambda: [semi.simulate(g) for g in grounds])
    print(f"{'one vectorised call':<34}{wall_batch:>8.2f}{batch * each / wall_batch:>16.0f}")
    print(f"{'16 calls one by one':<34}{wall_loop:>8.2f}{batch * each / wall_loop:>16.0f}")
    print(f"batch / one-by-one speed ratio: {wall_loop / wall_batch:.2f}")


if __name__ == "__main__":
    main()
