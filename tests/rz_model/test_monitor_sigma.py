"""The alarms take each sample's own sigma: joined by stamp live, given as a series in bulk, fixed as a fallback."""

from __future__ import annotations

import numpy as np
import pytest

from rz_model.levels import Level
from rz_model.monitoring.alarms import AlarmParams, BoundaryAlarm
from rz_model.physics.scenario import Scenario
from rz_model.pipelines.monitor_pipeline import MonitorPipeline

pytestmark = pytest.mark.offline

MS = 1_000_000
R_ZS = 13750.677


def _series() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stamps [ns], R_z [N] dipping under the steering limit (0.2 R_z,s) and back, and a sigma that varies."""
    n = 3000
    k = np.arange(n)
    r_z = R_ZS - 12800.0 * np.exp(-(((k - 1500) / 300.0) ** 2)) + np.random.default_rng(5).normal(0, 150, n)
    sigma = 200.0 + 400.0 * (k > 1200) + np.random.default_rng(6).uniform(0, 50, n)
    return 1_000_000 * MS + k * MS, r_z, sigma


def test_a_wider_sigma_delays_the_error_a_narrow_one_raises() -> None:
    margins = np.concatenate([np.full(50, 1000.0), np.full(50, -300.0)])
    narrow = BoundaryAlarm(500.0, 100.0, 1, 1000).run(margins, None, np.full(100, 100.0))
    wide = BoundaryAlarm(500.0, 100.0, 1, 1000).run(margins, None, np.full(100, 600.0))
    assert narrow[-1] == Level.ERROR and wide[-1] == Level.WARN  # -300 N is beyond -100 N, not beyond -600 N


def test_a_bulk_run_with_sigmas_equals_the_samples_joined_by_stamp_one_at_a_time() -> None:
    stamps, r_z, sigma = _series()
    bulk = MonitorPipeline(Scenario(), AlarmParams()).run(stamps, r_z, sigma=sigma)
    live = MonitorPipeline(Scenario(), AlarmParams(), now=stamps[0] / 1e9)
    levels = []
    for stamp, value, s in zip(stamps.tolist(), r_z.tolist(), sigma.tolist(), strict=True):
        sec, nanosec = divmod(stamp, 1_000_000_000)
        live.sigma_sample(sec, nanosec, s)  # the sigma topic, just before its R_z
        live.step(sec, nanosec, value, stamp / 1e9)
        levels.append(live.last.levels)
    got = np.array(levels)
    for i, b in enumerate(("bearing", "traction", "steering")):
        assert np.array_equal(bulk[f"{b}_level"], got[:, i])
    assert live.sigma_fallbacks == 0 and live.last_sigma == sigma[-1]
    assert (bulk["steering_level"] == Level.ERROR).any()
    # The per-sample sigma makes a difference against the fixed one.
    fixed = MonitorPipeline(Scenario(), AlarmParams()).run(stamps, r_z)
    assert not np.array_equal(fixed["steering_level"], bulk["steering_level"])


def test_a_missing_sigma_falls_back_to_the_fixed_value_and_counts_it() -> None:
    stamps, r_z, _ = _series()
    live = MonitorPipeline(Scenario(), AlarmParams(), now=stamps[0] / 1e9)
    sec, nanosec = divmod(int(stamps[0]), 1_000_000_000)
    live.sigma_sample(sec, nanosec + 1, 300.0)  # another stamp: no join
    live.step(sec, nanosec, float(r_z[0]), stamps[0] / 1e9)
    assert live.sigma_fallbacks == 1 and live.last_sigma is None
    _, _, values = live.report(stamps[0] / 1e9)["steering"]
    assert values["sigma [N]"] == live.sigma and values["sigma_fallbacks [-]"] == 1.0  # the fixed one, counted
    live.sigma_sample(sec, nanosec + MS, 250.0)
    live.step(sec, nanosec + MS, float(r_z[1]), stamps[1] / 1e9)
    _, _, values = live.report(stamps[1] / 1e9)["steering"]
    assert values["sigma [N]"] == 250.0 and values["sigma_fallbacks [-]"] == 1.0
    # Bulk: a NaN sigma is a missing one, as live.
    bulk = MonitorPipeline(Scenario(), AlarmParams())
    bulk.run(stamps[:10], r_z[:10], sigma=np.where(np.arange(10) < 3, np.nan, 250.0))
    assert bulk.sigma_fallbacks == 3


def test_a_set_reaction_sigma_overrides_the_per_sample_one() -> None:
    stamps, r_z, sigma = _series()
    alarm = AlarmParams(reaction_sigma=400.0)
    with_sigma = MonitorPipeline(Scenario(), alarm).run(stamps, r_z, sigma=sigma)
    without = MonitorPipeline(Scenario(), alarm).run(stamps, r_z)
    assert np.array_equal(with_sigma["steering_level"], without["steering_level"])
