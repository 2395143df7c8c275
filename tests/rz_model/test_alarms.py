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


class _Reference:
    """The oracle: BoundaryAlarm's rules written out plainly, one sample at a time (its code before step()
    and run() shared one implementation)."""

    def __init__(self, warn: float, h: float, raise_n: int, clear_n: int, band: float, lead: float, min_on: int,
                 latch: bool) -> None:
        self.base, self.band, self.warn, self.h, self.lead = warn, band, max(warn, band), h, lead
        self.raise_n, self.clear_n, self.min_on, self.latch = max(1, raise_n), max(1, clear_n), max(0, min_on), latch
        self.level, self.up, self.down, self.on, self.latched, self.predicting = 0, 0, 0, 0, False, False

    def _enter(self, level: int) -> None:
        self.level, self.up, self.down, self.on, self.latched = level, 0, 0, 0, self.latch and level == 2

    def step(self, margin: float, rate: float, band: float | None) -> int:
        if band is not None:
            self.band, self.warn = band, max(self.base, band)
        self.predicting = False
        held = self.level >= 1
        if margin < -self.band or (self.level == 2 and margin < self.h - self.band):
            candidate = 2
        elif margin < self.warn or (held and margin < self.warn + self.h):
            candidate = 1
        elif rate < 0.0 and margin + rate * self.lead < (self.h if held else 0.0):
            self.predicting, candidate = True, 1
        else:
            candidate = 0
        self.on += 1
        if candidate > self.level:
            self.up, self.down = self.up + 1, 0
            if self.up >= self.raise_n:
                self._enter(candidate)
        elif candidate < self.level:
            self.down, self.up = self.down + 1, 0
            if self.down >= self.clear_n and self.on >= self.min_on and not self.latched:
                self._enter(candidate)
        else:
            self.up = self.down = 0
        return self.level


@pytest.mark.parametrize("seed", range(8))
def test_step_and_run_follow_the_rules_written_out_plainly(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    n = 300
    margins = np.repeat(rng.normal(300.0, 400.0, size=n), rng.integers(1, 40, size=n))
    rates = rng.normal(0.0, 4000.0, size=margins.size)
    bands = np.abs(rng.normal(150.0, 120.0, size=margins.size))
    bands[::97] = np.nan  # a band the alarm cannot use: max() keeps the base WARN margin
    args = (200.0, 30.0, 1 + seed % 4, 1 + 3 * seed, 80.0, 0.05 * (seed % 3), 7 * seed, seed % 2 == 1)
    per_sample = None if seed % 3 == 0 else bands
    oracle = _Reference(*args)
    want = [oracle.step(float(m), float(r), None if per_sample is None else float(b))
            for m, r, b in zip(margins, rates, bands, strict=True)]
    stepped, ran = BoundaryAlarm(*args), BoundaryAlarm(*args)
    got = [int(stepped.step(float(m), float(r), None if per_sample is None else float(b)))
           for m, r, b in zip(margins, rates, bands, strict=True)]
    assert got == want and ran.run(margins, rates, per_sample).tolist() == want
    assert {0, 2} <= set(want) and (args[-1] or 1 in want)  # every level seen (WARN, unless an early latch)
    if args[-1]:
        assert want[-1] == 2  # a latched ERROR holds on
    for alarm in (stepped, ran):
        assert (int(alarm.level), alarm.predicting) == (oracle.level, oracle.predicting)
