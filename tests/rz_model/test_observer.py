"""The observer recovers R_z from noisy travel, without the tire or ground stiffness."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rz_model.errors import ParameterError
from rz_model.estimation.observer import ESTIMATORS, EstimatorParams, NormalReactionObserver
from rz_model.parameters.params import CornerParams, SuspensionParams
from rz_model.physics.coupling import static_normal_reaction
from rz_model.physics.drive import drive
from rz_model.physics.scenario import Scenario
from rz_model.physics.terrain import TerrainParams

pytestmark = pytest.mark.offline

R_ZS = static_normal_reaction(CornerParams())
NOISE = 5e-5


def _noisy_run(mode: str, seed: int = 3):
    scenario = Scenario(suspension=SuspensionParams(mode=mode), terrain=TerrainParams(terrain_class="D", seed=seed))
    run = drive(scenario, 30.0)
    traj = run.trajectory
    return traj, traj.travel + np.random.default_rng(seed).normal(scale=NOISE, size=traj.travel.size)


def _rms_percent(observer: NormalReactionObserver, traj, travel) -> float:
    out = observer.run(travel, traj.damper_force)
    err = (out.value - traj.normal_reaction)[out.trusted]
    return float(100 * np.sqrt(np.mean(err**2)) / R_ZS)


@pytest.mark.parametrize("mode", ["passive", "semi_active", "active"])
def test_default_estimator_tracks_ground_truth_and_beats_finite_differences(mode: str) -> None:
    traj, travel = _noisy_run(mode)
    corner = CornerParams()
    kalman = _rms_percent(NormalReactionObserver(corner, mode, EstimatorParams(), 1000.0), traj, travel)
    baseline = _rms_percent(
        NormalReactionObserver(corner, mode, EstimatorParams(name="finite_difference"), 1000.0), traj, travel)
    assert kalman < 2.0  # % of R_z,s, at sigma_L = 0.05 mm on class D terrain
    assert baseline > 50 * kalman


def test_observer_does_not_use_tire_or_ground_stiffness() -> None:
    traj, travel = _noisy_run("active")
    soft = dataclasses.replace(CornerParams(), tire_stiffness=1e5, ground_stiffness=1e3, tire_damping=1.0,
                               ground_damping=1.0)
    a = NormalReactionObserver(CornerParams(), "active", EstimatorParams(), 1000.0).run(travel, traj.damper_force).value
    b = NormalReactionObserver(soft, "active", EstimatorParams(), 1000.0).run(travel, traj.damper_force).value
    assert np.array_equal(a, b)


@pytest.mark.parametrize("name", ESTIMATORS)
def test_live_blocks_give_the_offline_numbers(name: str) -> None:
    traj, travel = _noisy_run("semi_active")
    params = EstimatorParams(name=name)
    offline = NormalReactionObserver(CornerParams(), "semi_active", params, 1000.0).run(travel, traj.damper_force).value
    live = NormalReactionObserver(CornerParams(), "semi_active", params, 1000.0)
    blocks = [live.run(travel[i:i + 5], traj.damper_force[i:i + 5]).value for i in range(0, 4000, 5)]
    assert np.allclose(np.concatenate(blocks), offline[:4000], rtol=0, atol=1e-9 * R_ZS)


def test_settling_flags_the_first_samples_after_reset() -> None:
    _traj, travel = _noisy_run("passive")
    observer = NormalReactionObserver(CornerParams(), "passive", EstimatorParams(), 1000.0)
    trusted = observer.run(travel[:500]).trusted
    assert not trusted[: observer.settle_samples].any() and trusted[observer.settle_samples:].all()
    observer.reset()
    trusted = observer.run(travel[500:510]).trusted
    assert not trusted.any()


def test_unknown_estimator_is_refused() -> None:
    with pytest.raises(ParameterError, match=r"estimator\.name must be one of adaptive, kalman"):
        EstimatorParams(name="magic")


@pytest.mark.parametrize("name", ESTIMATORS)
@pytest.mark.parametrize("mode", ["passive", "active"])
def test_single_sample_steps_equal_the_block_path(mode: str, name: str) -> None:
    traj, travel = _noisy_run(mode)
    params = EstimatorParams(name=name)
    block = NormalReactionObserver(CornerParams(), mode, params, 1000.0).run(travel[:3000], traj.damper_force[:3000])
    live = NormalReactionObserver(CornerParams(), mode, params, 1000.0)
    steps = [live.step(float(x), float(f)) for x, f in zip(travel[:3000], traj.damper_force[:3000], strict=False)]
    # The vectorised recurrence runs on a balanced state (a travel in m beside a force rate in N/s),
    # so it keeps to rounding of the sample-by-sample loop: 1e-9 of R_z,s is ~1e4 times that.
    assert np.allclose([s.value for s in steps], block.value, rtol=0, atol=1e-9 * R_ZS)
    assert [s.trusted for s in steps] == block.trusted.tolist()
