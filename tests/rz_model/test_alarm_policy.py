"""The alarm policy (docs/diagnostics.md "Alarm policy"): confidence, predictive WARN, no chatter, the latch."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rz_model.errors import ParameterError
from rz_model.estimation.observer import EstimatorParams, NormalReactionObserver
from rz_model.levels import Level
from rz_model.monitoring.alarms import AlarmParams, BoundaryAlarm
from rz_model.monitoring.monitor import MarginRate
from rz_model.parameters.params import CornerParams
from rz_model.physics.scenario import Scenario
from rz_model.pipelines.monitor_pipeline import MonitorPipeline, reaction_sigma
from rz_model.reference.metrics import runs

pytestmark = pytest.mark.offline

RATE = 1000.0
R_ZS = 13750.677
SIGMA = 300.0  # [N], as set by alarm.reaction_sigma below


def _alarm(**kw: float | bool) -> tuple[BoundaryAlarm, AlarmParams]:
    params = AlarmParams(**{"reaction_sigma": SIGMA, **kw})  # type: ignore[arg-type]
    return BoundaryAlarm.for_boundary("bearing", params, R_ZS, RATE, SIGMA), params


def _levels(alarm: BoundaryAlarm, margins: np.ndarray) -> np.ndarray:
    rates = MarginRate(20, RATE).run(margins)
    return np.array([alarm.step(float(m), float(v)) for m, v in zip(margins, rates, strict=True)])


def test_the_default_sigma_is_the_filter_and_the_model_allowance() -> None:
    observer = NormalReactionObserver(CornerParams(), Scenario().suspension.mode, EstimatorParams(), RATE)
    assert observer.force_sigma is not None and 50.0 < observer.force_sigma < 500.0
    sigma = reaction_sigma(Scenario(), AlarmParams())
    assert sigma == pytest.approx(math.hypot(observer.force_sigma, 0.0175 * observer.static_reaction))
    assert reaction_sigma(Scenario(), AlarmParams(reaction_sigma=123.0)) == 123.0
    noisier = reaction_sigma(Scenario(), AlarmParams(), EstimatorParams(noise_std=5e-4))
    assert noisier > sigma  # a noisier sensor: a wider band


def test_a_margin_within_the_uncertainty_is_warn_never_error() -> None:
    alarm, params = _alarm()
    band = params.z * SIGMA
    rng = np.random.default_rng(5)
    margins = np.clip(rng.normal(-0.3 * band, 0.3 * band, 3000), -0.95 * band, 0.95 * band)  # crossed, not surely
    levels = _levels(alarm, margins)
    assert Level.ERROR not in levels.tolist()
    assert (levels[10:] == Level.WARN).all()


def test_a_clear_crossing_gives_error_within_the_on_delay() -> None:
    alarm, params = _alarm()
    margins = np.concatenate([np.full(500, 2000.0), np.full(200, -params.z * SIGMA - 200.0)])
    levels = _levels(alarm, margins)
    first = int(np.argmax(levels == Level.ERROR))
    assert 500 <= first <= 500 + math.ceil(params.raise_debounce * RATE)


def test_a_ramp_towards_w_s_warns_lead_time_before_the_crossing() -> None:
    params = AlarmParams(bearing_warn_fraction=0.0, reaction_sigma=1e-3, raise_debounce=0.0, lead_time=0.1)
    pipeline = MonitorPipeline(Scenario(), params, RATE)
    r_z = np.linspace(R_ZS, 2.0 * R_ZS, 3001)  # 10 kN/s, across W_s
    stamps = (1e9 + np.arange(r_z.size) * 1e6).astype(np.int64)
    out = pipeline.run(stamps, r_z)
    crossing = int(np.argmax(out["bearing_margin"] < 0.0))
    warned = int(np.argmax(out["bearing_level"] >= Level.WARN))
    assert 0 < crossing < r_z.size - 1
    assert abs((crossing - warned) - params.lead_time * RATE) <= 1  # T before, within one sample
    live = MonitorPipeline(Scenario(), params, RATE, now=1.0)
    for k in range(warned + 1):
        live.step(1, k * 1_000_000, float(r_z[k]), 1.0 + k / RATE)
    level, message, _ = live.report(2.0)["bearing capacity"]
    assert level is Level.WARN and message.endswith("crossing expected within 0.10 s")


@pytest.mark.parametrize("frequency", [2.0, 10.0])  # 2 Hz, and about the wheel-hop frequency
def test_a_train_of_crossings_is_one_error_episode_with_the_clear_delay(frequency: float) -> None:
    alarm, params = _alarm()
    t = np.arange(0.0, 8.0, 1.0 / RATE)
    margins = np.full(t.size, 3000.0)
    period = 1.0 / frequency
    crossing = ((t % period) < 0.3 * period) & (t >= 1.0) & (t < 4.0)
    margins[crossing] = -params.z * SIGMA - 500.0
    levels = _levels(alarm, margins)
    episodes = runs(levels == Level.ERROR)
    assert len(episodes) == 1
    last = int(np.flatnonzero(crossing)[-1])
    assert episodes[0, 1] - (last + 1) == math.ceil(params.clear_hold * RATE) - 1  # off-delay after the last one
    bulk, _ = _alarm()
    assert bulk.run(margins, MarginRate(20, RATE).run(margins)).tolist() == levels.tolist()


def test_min_on_time_holds_a_short_alarm() -> None:
    alarm, _ = _alarm(clear_hold=0.01, min_on_time=0.5)
    margins = np.concatenate([np.full(100, 3000.0), np.full(30, -2000.0), np.full(1000, 3000.0)])
    episodes = runs(_levels(alarm, margins) == Level.ERROR)
    assert len(episodes) == 1 and episodes[0, 1] - episodes[0, 0] == pytest.approx(0.5 * RATE, abs=2)


def test_a_latched_error_holds_until_released() -> None:
    alarm, _ = _alarm(latch=True, clear_hold=0.1)
    margins = np.concatenate([np.full(100, 3000.0), np.full(50, -2000.0), np.full(2000, 3000.0)])
    levels = _levels(alarm, margins)
    assert (levels[160:] == Level.ERROR).all()
    alarm.restart()  # a silence keeps the latch
    assert alarm.level is Level.ERROR
    assert alarm.release() and not alarm.release()
    assert alarm.step(3000.0) is Level.ERROR  # the off-delay counts afresh after the silence
    assert [alarm.step(3000.0) for _ in range(100)][-1] is Level.OK
    bulk, _ = _alarm(latch=True, clear_hold=0.1)
    assert (bulk.run(margins, MarginRate(20, RATE).run(margins))[160:] == Level.ERROR).all()


def test_the_pipeline_releases_its_latches() -> None:
    pipeline = MonitorPipeline(Scenario(), AlarmParams(latch=True, clear_hold=0.05), RATE)
    stamps = (1e9 + np.arange(1500) * 1e6).astype(np.int64)
    r_z = np.concatenate([np.full(300, R_ZS), np.full(200, 19000.0), np.full(1000, R_ZS)])
    out = pipeline.run(stamps, r_z)
    assert out["bearing_level"][-1] == Level.ERROR
    assert pipeline.release_latches() == 1
    pipeline.step(2, 600_000_000, R_ZS, 2.6)
    assert pipeline.last is not None and pipeline.last.levels[0] is Level.OK


@pytest.mark.parametrize(("name", "value"), [("confidence", 0.3), ("confidence", 1.0), ("reaction_sigma", -1.0),
                                             ("model_error_fraction", 2.0), ("lead_time", -0.1),
                                             ("rate_window", 5.0), ("min_on_time", -1.0), ("clear_hold", 100.0),
                                             ("latch", "yes")])
def test_every_new_parameter_is_checked(name: str, value: object) -> None:
    with pytest.raises(ParameterError) as err:
        AlarmParams(**{name: value})  # type: ignore[arg-type]
    text = str(err.value)
    assert f"alarm.{name}" in text and str(value) in text
