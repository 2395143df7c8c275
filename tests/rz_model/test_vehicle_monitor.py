"""The vehicle monitor: one WheelLoads per sample equals each corner's own monitor and a separate load balance.

Oracle: a :class:`MonitorPipeline` per corner fed that corner's samples (closing its own windows),
and a :class:`LoadBalance` fed every corner's samples, as the per-corner graph runs them.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rz_model.config import scenario_to_parameters
from rz_model.levels import Level
from rz_model.monitoring.alarms import AlarmParams
from rz_model.monitoring.load_balance import TASK, LoadBalance
from rz_model.parameters.params import CornerParams
from rz_model.physics.drive import drive
from rz_model.physics.scenario import Scenario
from rz_model.pipelines.monitor_pipeline import MonitorPipeline
from rz_model.pipelines.vehicle_monitor import VehicleMonitor
from rz_model.pipelines.vehicle_observer import CornerState

pytestmark = pytest.mark.offline

CORNERS = ("fl", "fr", "rl", "rr")
COUNT = 3000
MS = 1_000_000
OK_BITS = CornerState.VALID | CornerState.IN_CONTACT | CornerState.HAS_SIGMA


def _loads() -> np.ndarray:
    """(COUNT, 4) true R_z [N] of the four corners on their own terrain seeds."""
    base = Scenario()
    cols = [drive(dataclasses.replace(base, terrain=dataclasses.replace(base.terrain, seed=40 + k)),
                  COUNT / 1000).trajectory.normal_reaction[:COUNT] for k in range(4)]
    return np.column_stack(cols)


LOADS = _loads()
SIGMA = np.full(4, 150.0)
VALUES = scenario_to_parameters(Scenario())


def _stamp(k: int) -> tuple[int, int]:
    return divmod(10**12 + k * MS, 10**9)


def _state(k: int, c: int, gap: tuple[int, int] | None) -> int:
    return int(CornerState.REFUSED) if gap is not None and c == 1 and gap[0] <= k < gap[1] else int(OK_BITS)


@pytest.mark.parametrize("gap", [None, (1000, 2600)], ids=["all-valid", "fr-gap"])
def test_each_corner_equals_its_own_monitor_and_the_balance_its_own_check(gap: tuple[int, int] | None) -> None:
    vehicle = VehicleMonitor.from_parameters(VALUES, CORNERS)
    assert vehicle.balance is not None and vehicle.every == 20
    own = [MonitorPipeline.from_parameters(VALUES) for _ in CORNERS]
    balance = LoadBalance.from_parameters(VALUES)
    own_windows: list[list[tuple[int, list[float], list[float]]]] = [[] for _ in CORNERS]
    vehicle_windows = []
    for k in range(COUNT):
        sec, nanosec = _stamp(k)
        now = k / 1000
        state = np.array([_state(k, c, gap) for c in range(4)], dtype=np.uint8)
        window, _ = vehicle.step(sec, nanosec, LOADS[k], SIGMA, state, now)
        if window is not None:
            vehicle_windows.append(window)
        for c, pipeline in enumerate(own):
            if state[c] & CornerState.VALID:
                w, _ = pipeline.step(sec, nanosec, float(LOADS[k, c]), now, float(SIGMA[c]))
                balance.step(c, sec * 10**9 + nanosec, float(LOADS[k, c]), now)
                if w is not None:
                    own_windows[c].append((w.sec * 10**9 + w.nanosec, w.margins, w.limits))
            pipeline.check_stale(now)
        vehicle.check_stale(now)
        balance.check_stale(now)
        for c in range(4):  # every sample: the same levels and margins as the corner's own monitor
            assert vehicle.pipelines[c].last == own[c].last, (k, c)
            assert vehicle.pipelines[c].stale == own[c].stale, (k, c)
    assert len(vehicle_windows) == COUNT // 20
    for c in range(4):
        got = [(w.sec * 10**9 + w.nanosec, w.margins[:, c].tolist(), w.limits[:, c].tolist())
               for w in vehicle_windows if w.valid[c]]
        if gap is None or c != 1:
            assert got == own_windows[c], c  # the same windows, stamp for stamp
        else:  # fr: no window while it had no value; its others are its own monitor's up to where they split
            inside = [w for w in vehicle_windows if gap[0] + 20 <= (w.sec * 10**9 + w.nanosec - 10**12) // MS < gap[1]]
            assert inside and not any(w.valid[1] for w in inside)
            assert got[:gap[0] // 20 - 1] == own_windows[c][:gap[0] // 20 - 1]
    report = vehicle.report(COUNT / 1000)
    assert report[(TASK, "vehicle")] == balance.report(COUNT / 1000)
    for c, corner in enumerate(CORNERS):
        assert {task: status for (task, hw), status in report.items() if hw == corner} == own[c].report(COUNT / 1000)


def test_a_silent_corner_goes_stale_alone() -> None:
    vehicle = VehicleMonitor.from_parameters(VALUES, CORNERS)
    timeout = AlarmParams().stale_timeout
    stop = 1000 + round(2 * timeout * 1000)
    for k in range(stop):
        state = np.array([_state(k, c, (1000, stop)) for c in range(4)], dtype=np.uint8)
        vehicle.step(*_stamp(k), LOADS[k], SIGMA, state, k / 1000)
        vehicle.check_stale(k / 1000)
    report = vehicle.report(stop / 1000)
    levels = {hw: status[0] for (task, hw), status in report.items() if task == "traction"}
    assert levels["fr"] is Level.STALE and all(levels[c] is not Level.STALE for c in ("fl", "rl", "rr"))


def test_per_corner_overrides_and_no_balance_without_the_four_corners() -> None:
    values = {**VALUES, "rl.corner.sprung_mass": 1500.0, "rr.corner.sprung_mass": 1500.0}
    vehicle = VehicleMonitor.from_parameters(values, CORNERS)
    static = [p.monitor.table.static_reaction for p in vehicle.pipelines]
    assert static[0] == static[1] < static[2] == static[3]
    heavy = MonitorPipeline.from_parameters({**VALUES, "corner.sprung_mass": 1500.0})
    assert static[2] == heavy.monitor.table.static_reaction
    # The load balance expects each corner's own static load (front and rear differ), not the shared one's.
    assert vehicle.balance is not None
    np.testing.assert_allclose(vehicle.balance.shares, static, rtol=1e-12)
    truck = VehicleMonitor.from_parameters(VALUES, ("fl", "fr", "ml", "mr", "rl", "rr"))
    assert truck.balance is None and len(truck.pipelines) == 6
    with pytest.raises(Exception, match=r"rl\.corner\.sprung_mass must be"):
        VehicleMonitor.from_parameters({**VALUES, "rl.corner.sprung_mass": -1.0}, CORNERS)
    assert CornerParams().sprung_mass != 1500.0
