"""The monitor's pipeline: a bulk run equals the samples fed one at a time; windows, staleness and friction."""

from __future__ import annotations

import numpy as np
import pytest

from rz_model.errors import ParameterError
from rz_model.levels import Level
from rz_model.monitoring.alarms import BOUNDARIES, AlarmParams
from rz_model.physics.scenario import Scenario
from rz_model.pipelines.monitor_pipeline import MonitorPipeline

pytestmark = pytest.mark.offline

MS = 1_000_000
R_ZS = 13750.677


def _script() -> tuple[np.ndarray, np.ndarray]:
    """Stamps [ns] and R_z [N]: nominal, over W_s, a 0.3 s silence while over it, over again, under the
    steering limit."""
    parts = [(13751.0, 300), (19000.0, 200), (None, 300), (19000.0, 100), (13751.0, 300), (2000.0, 150),
             (None, 250), (13751.0, 200), (16600.0, 100), (np.nan, 5), (16600.0, 100)]
    stamps, values, k = [], [], 0
    for value, count in parts:
        for _ in range(count):
            k += 1
            if value is not None:
                stamps.append(1000 * 1000 * MS + k * MS)
                values.append(value)
    noise = np.random.default_rng(3).normal(0.0, 200.0, len(values))
    return np.array(stamps, dtype=np.int64), np.array(values) + noise


def _friction(stamps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A window minimum every 10 ms: 0.27, a stretch of 0.03 (traction lost), and values the monitor must ignore."""
    f_stamps = stamps[::10] - MS // 2
    mu = np.full(f_stamps.size, 0.27)
    mu[40:60] = 0.03
    mu[[5, 70, 90]] = [np.nan, 0.0, -0.1]
    return f_stamps, mu


@pytest.mark.parametrize("ahead", [0, 50], ids=["in order", "friction 50 samples ahead"])
def test_a_bulk_run_equals_the_samples_fed_one_at_a_time(ahead: int) -> None:
    """Each friction window holds from its stamp on, however early it arrived (the simulator's windows reach
    the monitor before the R_z the observer makes of the same samples, by up to the lockstep window)."""
    stamps, r_z = _script()
    f_stamps, mu = _friction(stamps)
    bulk = MonitorPipeline(Scenario(), AlarmParams()).run(stamps, r_z, f_stamps, mu)
    live = MonitorPipeline(Scenario(), AlarmParams(), now=stamps[0] / 1e9)
    levels, margins, used_mu = [], [], []
    j = 0
    for stamp, value in zip(stamps.tolist(), r_z.tolist(), strict=False):
        while j < f_stamps.size and f_stamps[j] <= stamp + ahead * MS:  # the windows that arrived before this sample
            live.friction(*divmod(int(f_stamps[j]), 1_000_000_000), float(mu[j]))
            j += 1
        live.check_stale(stamp / 1e9)  # the node's timer, on the bag's clock
        live.step(stamp // 1_000_000_000, stamp % 1_000_000_000, value, stamp / 1e9)
        if np.isfinite(value):
            levels.append(live.last.levels)
            margins.append(live.last.margins)
            used_mu.append(live.last.peak_friction)
    finite = np.isfinite(r_z)
    assert np.array_equal(bulk["stamps_ns"], stamps[finite])
    assert np.array_equal(bulk["peak_friction"], used_mu)
    for i, b in enumerate(BOUNDARIES):
        assert np.array_equal(bulk[f"{b}_level"], [lv[i] for lv in levels]), b
        assert np.allclose(bulk[f"{b}_margin"], [m[i] for m in margins], rtol=1e-12, atol=1e-9)
    levels_seen = {b: set(bulk[f"{b}_level"].tolist()) for b in BOUNDARIES}
    assert levels_seen["bearing"] >= {0, 1, 2} and 2 in levels_seen["traction"] and 2 in levels_seen["steering"]


def test_a_silence_restarts_the_alarms_from_ok() -> None:
    stamps, r_z = _script()
    run = MonitorPipeline(Scenario(), AlarmParams()).run(stamps, r_z)
    after = np.flatnonzero(np.diff(stamps) > 0.2e9)[0] + 1  # first sample after the 0.3 s silence, still over W_s
    assert run["bearing_level"][after - 1] == Level.ERROR and run["bearing_level"][after] == Level.OK
    assert run["bearing_level"][after + 10] == Level.ERROR  # raised again after the debounce
    without = MonitorPipeline(Scenario(), AlarmParams(stale_timeout=1.0)).run(stamps, r_z)
    assert without["bearing_level"][after] == Level.ERROR  # a silence shorter than the timeout holds the level


def test_windows_carry_the_worst_case_and_the_closing_stamp() -> None:
    pipeline = MonitorPipeline(Scenario(), AlarmParams(), margins_rate_hz=100.0)
    values = [13751.0, 15000.0, 12000.0, 14000.0, 13000.0, 13500.0, 13600.0, 13700.0, 13800.0, 13900.0]
    windows = [pipeline.step(7, k * MS, v, 0.0)[0] for k, v in enumerate(values)]
    assert windows[:9] == [None] * 9
    window = windows[9]
    assert (window.sec, window.nanosec) == (7, 9 * MS)
    w_s = pipeline.monitor.table.at(15000.0, pipeline.peak_friction)[0]
    assert window.margins[0] == pytest.approx(w_s - 15000.0)  # the closest approach to W_s
    assert window.limits[0] == pytest.approx(w_s)
    assert window.margins[2] == pytest.approx(12000.0 - pipeline.monitor.table.steering)


def test_stale_on_the_clock_passed_in_then_live_again() -> None:
    pipeline = MonitorPipeline(Scenario(), AlarmParams(stale_timeout=0.2), now=10.0)
    assert all(level is Level.STALE for level, _, _ in pipeline.report(10.1).values())
    assert pipeline.report(10.1)["traction"][1] == ("no normal_reaction input yet; mu_px from the soil "
                                                    "(Mohr-Coulomb at R_z,s), no peak_friction topic yet")
    _, changed = pipeline.step(1, 0, 19000.0, 10.2)
    assert changed and pipeline.report(10.2)["bearing capacity"][0] is Level.OK  # first sample: report at once
    for k in range(1, 10):
        pipeline.step(1, k * MS, 19000.0, 10.2 + k * 1e-3)
    assert pipeline.report(10.21)["bearing capacity"][0] is Level.ERROR
    assert not pipeline.check_stale(10.3) and pipeline.check_stale(10.5) and not pipeline.check_stale(10.6)
    assert pipeline.report(10.6)["bearing capacity"][:2] == (Level.STALE, "no normal_reaction input for 0.39 s")
    assert pipeline.monitor.levels == (Level.OK, Level.OK, Level.OK)  # the alarms restart from OK
    assert pipeline.step(1, 0, np.nan, 10.7) == (None, False)  # a NaN is not input
    assert pipeline.step(2, 0, 13751.0, 10.8)[1]


def test_measured_friction_survives_a_reconfiguration_and_bad_values_are_ignored() -> None:
    old = MonitorPipeline(Scenario(), AlarmParams())
    default = old.peak_friction
    for bad in (np.nan, 0.0, -1.0, np.inf):
        old.friction(1, 0, bad)
    old.step(1, MS, 13751.0, 0.0)
    assert old.peak_friction == default and not old.friction_seen
    old.friction(1, 2 * MS, 0.12)
    old.step(1, 2 * MS, 13751.0, 0.0)
    new = MonitorPipeline.from_parameters({"soil.name": "heavy_clay_40", "margins_rate_hz": 50.0,
                                           "peak_friction_default": 0.5})
    new.continue_from(old)
    assert new.peak_friction == 0.12
    fresh = MonitorPipeline.from_parameters({"peak_friction_default": 0.5})
    fresh.continue_from(MonitorPipeline(Scenario(), AlarmParams()))
    assert fresh.peak_friction == 0.5  # no measured value yet: the new default holds


def test_the_traction_status_says_where_mu_px_comes_from() -> None:
    soil = MonitorPipeline(Scenario(), AlarmParams())
    parameter = MonitorPipeline.from_parameters({"peak_friction_default": 0.4})
    mean = MonitorPipeline.from_parameters({"terrain.friction_mean": 0.6})
    assert (soil.friction_source, parameter.friction_source, mean.friction_source) == ("soil", "parameter",
                                                                                       "parameter")
    assert (parameter.peak_friction, mean.peak_friction) == (0.4, 0.6)
    soil.step(1, 0, 13751.0, 0.0)
    assert soil.report(0.0)["traction"][1].endswith("mu_px from the soil (Mohr-Coulomb at R_z,s), no peak_friction "
                                                    "topic yet")
    assert "mu_px" not in soil.report(0.0)["bearing capacity"][1]
    soil.friction(1, MS, 0.3)
    soil.step(1, MS, 13751.0, 0.001)
    assert soil.friction_source == "topic"
    assert soil.report(0.0)["traction"][1].endswith("; mu_px from the peak_friction topic")
    assert float(soil.report(0.0)["traction"][2]["mu_px [-]"]) == 0.3


def test_a_window_rate_above_the_sample_rate_is_refused() -> None:
    with pytest.raises(ParameterError, match=r"margins_rate_hz must be in \(0, rate_hz = 1000\], got 2000.0"):
        MonitorPipeline(Scenario(), AlarmParams(), margins_rate_hz=2000.0)


def test_a_friction_topic_without_one_usable_value_leaves_the_default() -> None:
    stamps, r_z = _script()
    f_stamps = stamps[::10]
    default = MonitorPipeline(Scenario(), AlarmParams()).run(stamps, r_z)
    for junk in (np.full(f_stamps.size, np.nan), np.zeros(f_stamps.size)):
        pipeline = MonitorPipeline(Scenario(), AlarmParams())
        run = pipeline.run(stamps, r_z, f_stamps, junk)
        assert np.array_equal(run["peak_friction"], default["peak_friction"])
        assert not pipeline.friction_seen
