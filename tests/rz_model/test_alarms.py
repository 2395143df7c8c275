"""Alarm levels: thresholds, hysteresis, debounce; and the per-sample monitor."""

from __future__ import annotations

import numpy as np
import pytest

from rz_model.levels import Level
from rz_model.monitoring.alarms import AlarmParams, BoundaryAlarm, describe
from rz_model.monitoring.boundaries import BoundaryTable
from rz_model.monitoring.monitor import MarginMonitor, WorstCase
from rz_model.parameters.params import CornerParams, SoilParams, TireParams, TractionParams

pytestmark = pytest.mark.offline


def _feed(alarm: BoundaryAlarm, margins: list[float]) -> list[Level]:
    return [alarm.step(m) for m in margins]


def test_levels_follow_the_margin_with_debounce() -> None:
    alarm = BoundaryAlarm(warn_margin=100.0, hysteresis=10.0, raise_samples=3, clear_samples=5)
    levels = _feed(alarm, [500, 50, 50, 50, -1, -1, -1, 200, 200, 200, 200, 200])
    assert levels == [Level.OK, Level.OK, Level.OK, Level.WARN, Level.WARN, Level.WARN, Level.ERROR,
                      Level.ERROR, Level.ERROR, Level.ERROR, Level.ERROR, Level.OK]


def test_short_spikes_do_not_raise_and_hysteresis_stops_chatter() -> None:
    alarm = BoundaryAlarm(warn_margin=100.0, hysteresis=20.0, raise_samples=3, clear_samples=2)
    assert _feed(alarm, [-5, -5, 300, -5, 300]) == [Level.OK] * 5
    _feed(alarm, [50, 50, 50])
    assert alarm.level is Level.WARN
    assert _feed(alarm, [105, 110, 115, 105]) == [Level.WARN] * 4  # within the hysteresis band: stays
    assert _feed(alarm, [125, 125]) == [Level.WARN, Level.OK]


def test_messages_name_the_boundary() -> None:
    assert describe("bearing", Level.ERROR).startswith("bearing capacity exceeded")
    assert describe("traction", Level.WARN) == "traction margin low"
    assert "steering" in describe("steering", Level.ERROR)


def test_monitor_step_and_run_agree() -> None:
    table = BoundaryTable(CornerParams(), TireParams(), SoilParams(), TractionParams())
    rng = np.random.default_rng(0)
    r_z = 13751.0 + 5000.0 * np.sin(np.linspace(0.0, 6.0 * np.pi, 3000)) + rng.normal(scale=100.0, size=3000)
    mu = np.full(r_z.size, 0.27)
    batch = MarginMonitor(table, AlarmParams(), 1000.0).run(r_z, mu)
    live = MarginMonitor(table, AlarmParams(), 1000.0)
    steps = [live.step(float(r), 0.27) for r in r_z]
    assert np.allclose([s.bearing_capacity for s in steps], batch["bearing_capacity"], rtol=1e-12)
    assert np.allclose([s.minimum_reaction for s in steps], batch["minimum_reaction"], rtol=1e-12)
    assert [int(s.levels[0]) for s in steps] == batch["bearing_level"].tolist()
    assert set(batch["bearing_level"].tolist()) >= {0, 2}  # the walk crosses W_s


def test_worst_case_keeps_the_smallest_margins() -> None:
    table = BoundaryTable(CornerParams(), TireParams(), SoilParams(), TractionParams())
    monitor = MarginMonitor(table, AlarmParams(), 1000.0)
    window = WorstCase()
    for r in (13000.0, 16000.0, 9000.0):
        window.add(monitor.step(r, 0.3))
    margins, _ = window.take()
    assert margins[0] == pytest.approx(table.at(16000.0, 0.3)[0] - 16000.0)
    assert margins[2] == pytest.approx(9000.0 - table.steering)
    assert window.count == 0 and window.margins[0] == np.inf


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_run_fast_forward_equals_sample_by_sample(seed: int) -> None:
    rng = np.random.default_rng(seed)
    margins = np.repeat(rng.normal(300.0, 400.0, size=400), rng.integers(1, 60, size=400))
    fast = BoundaryAlarm(warn_margin=200.0, hysteresis=30.0, raise_samples=3, clear_samples=25)
    slow = BoundaryAlarm(warn_margin=200.0, hysteresis=30.0, raise_samples=3, clear_samples=25)
    expected = [int(slow.step(float(m))) for m in margins]
    assert fast.run(margins).tolist() == expected
    assert len(set(expected)) == 3


@pytest.mark.parametrize(("seed", "latch"), [(3, False), (4, True), (5, False)])
def test_run_equals_step_with_rates_bands_look_ahead_min_on_and_latch(seed: int, latch: bool) -> None:
    rng = np.random.default_rng(seed)
    n = 400
    margins = np.repeat(rng.normal(300.0, 400.0, size=n), rng.integers(1, 60, size=n))
    rates = np.repeat(rng.normal(0.0, 4000.0, size=n), rng.integers(1, 60, size=n))[:margins.size]
    rates = np.pad(rates, (0, margins.size - rates.size))
    bands = np.abs(np.repeat(rng.normal(150.0, 120.0, size=n), rng.integers(1, 60, size=n)))[:margins.size]
    bands = np.pad(bands, (0, margins.size - bands.size), constant_values=100.0)

    def alarm() -> BoundaryAlarm:
        return BoundaryAlarm(warn_margin=200.0, hysteresis=30.0, raise_samples=3, clear_samples=25,
                             error_margin=80.0, lead_time=0.05, min_on_samples=40, latch=latch)

    fast, slow = alarm(), alarm()
    expected = [int(slow.step(float(m), float(r), float(b))) for m, r, b in zip(margins, rates, bands, strict=True)]
    half = margins.size // 2  # two blocks: the state carries over
    got = np.concatenate([fast.run(margins[:half], rates[:half], bands[:half]),
                          fast.run(margins[half:], rates[half:], bands[half:])])
    assert got.tolist() == expected
    assert len(set(expected)) == 3
    state = ("level", "predicting", "_up", "_down", "_on", "_latched", "error_margin", "warn_margin")
    assert [getattr(fast, k) for k in state] == [getattr(slow, k) for k in state]
    if latch:
        assert fast.release() and slow.release()
