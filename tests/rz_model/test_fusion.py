"""The unsprung accelerometer (its sign, noise and parameters) and the observer's fusion of it."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.signal import welch

from rz_model.errors import ParameterError
from rz_model.estimation.fusion import FusedKalman, FusionParams, ImuPairing
from rz_model.estimation.input_guard import Fault, InputLimits
from rz_model.estimation.observer import EstimatorParams, NormalReactionObserver
from rz_model.levels import Level
from rz_model.parameters.params import CornerParams, SuspensionMode, SuspensionParams
from rz_model.physics.accelerometer import STANDARD_GRAVITY, Accelerometer, AccelerometerParams, sample_sigma
from rz_model.physics.coupling import static_normal_reaction
from rz_model.physics.drive import drive
from rz_model.physics.dynamics import CornerModel
from rz_model.physics.scenario import Scenario
from rz_model.physics.sensor import SensorParams, TravelSensor
from rz_model.physics.terrain import TerrainParams
from rz_model.pipelines.observer_pipeline import ObserverPipeline, grid_stamps

pytestmark = pytest.mark.offline

CORNER = CornerParams()
R_ZS = static_normal_reaction(CORNER)
JOINT = "fl_suspension"
ON = FusionParams(enabled=True)


def _run(mode: str, seconds: float = 20.0, bias: float = 0.2, seed: int = 3):
    sc = Scenario(suspension=SuspensionParams(mode=mode),
                  terrain=TerrainParams(terrain_class="D", seed=seed, length=seconds * 40 / 3.6 + 100.0))
    tr = drive(sc, seconds).trajectory
    travel = TravelSensor(SensorParams(noise_std=5e-5, seed=1000 + seed)).measure(tr.travel)
    accel = Accelerometer(AccelerometerParams(bias=bias, seed=2000 + seed), 1000.0, CORNER.gravity).measure(tr.a_u)
    return tr, travel, accel


def _pipeline(mode: str, fusion: FusionParams | None) -> ObserverPipeline:
    return ObserverPipeline(CORNER, mode, EstimatorParams(), 1000.0, InputLimits(), JOINT, fusion)


# --- the sensor --------------------------------------------------------------------------------------------


def test_reads_plus_g_at_rest() -> None:
    """Specific force along REP 103 z: the wheel carrier at rest is held up against gravity, +g."""
    model = CornerModel(CORNER, SuspensionParams(), 1000.0)
    rest = model.simulate(np.zeros(2001))
    quiet = Accelerometer(AccelerometerParams(noise_density=0.0), 1000.0, CORNER.gravity)
    assert np.allclose(quiet.measure(rest.a_u), CORNER.gravity, atol=1e-12)
    assert CORNER.gravity == pytest.approx(9.81)


def test_sign_under_a_known_motion_against_the_second_difference_of_the_height() -> None:
    """The wheel pressed into the ground (z_u down 1 cm) is pushed up: f_z > g, and f_z - g is d^2 h_u / dt^2.

    The oracle is the unsprung mass' height (REP 103, up) differenced twice, not the model's a_u.
    """
    model = CornerModel(CORNER, SuspensionParams(), 1000.0)
    start = np.array([0.0, 0.01, 0.0, 0.0])  # z_u 1 cm down: tire compressed, R_z above R_z,s
    tr = model.simulate(np.zeros(401), initial_state=start)
    f_z = Accelerometer(AccelerometerParams(noise_density=0.0), 1000.0, CORNER.gravity).measure(tr.a_u)
    assert tr.normal_reaction[0] > R_ZS and f_z[0] > CORNER.gravity + 1.0  # pushed up: more than g
    height = -tr.z_u
    second = (height[2:] - 2 * height[1:-1] + height[:-2]) / tr.dt**2
    assert np.allclose(f_z[1:-1] - CORNER.gravity, second, atol=1e-2 * np.max(np.abs(second)))  # O(dt^2)


def test_noise_level_per_sample_and_as_a_density() -> None:
    params = AccelerometerParams()
    assert params.noise_density == pytest.approx(100e-6 * STANDARD_GRAVITY)
    sensor = Accelerometer(dataclasses.replace(params, seed=7), 1000.0, CORNER.gravity)
    assert sensor.sigma == pytest.approx(100e-6 * 9.80665 * math.sqrt(500.0))  # 0.0219 m/s^2
    noise = sensor.measure(np.zeros(200_000)) - CORNER.gravity
    assert np.std(noise) == pytest.approx(sensor.sigma, rel=0.01)
    _, psd = welch(noise, fs=1000.0, nperseg=4096)  # one-sided [(m/s^2)^2/Hz]
    assert np.sqrt(np.median(psd[1:-1])) == pytest.approx(params.noise_density, rel=0.05)
    assert sample_sigma(params.noise_density, 500.0) == pytest.approx(sensor.sigma / math.sqrt(2.0))


def test_bias_is_added_as_is() -> None:
    sensor = Accelerometer(AccelerometerParams(noise_density=0.0, bias=-0.3), 1000.0, 9.81)
    assert np.allclose(sensor.measure(np.array([0.0, 1.0])), [9.51, 8.51])


@pytest.mark.parametrize(("cls", "kwargs", "message"), [
    (AccelerometerParams, {"noise_density": -1e-4}, "accelerometer.noise_density must be in [0, 0.1], got -0.0001"),
    (AccelerometerParams, {"bias": 50.0}, "accelerometer.bias must be in [-20, 20], got 50.0"),
    (AccelerometerParams, {"enabled": "yes"}, "accelerometer.enabled must be true or false, got 'yes'"),
    (AccelerometerParams, {"seed": -1}, "accelerometer.seed must be an integer >= 0, got -1"),
    (FusionParams, {"bias_walk": 0.0}, "fusion.bias_walk must be in [1e-12, 1], got 0.0"),
    (FusionParams, {"max_gap": -1.0}, "fusion.max_gap must be in [0, 10], got -1.0"),
    (FusionParams, {"hold": 2.0}, "fusion.hold must be in [0, 1], got 2.0"),
    (FusionParams, {"enabled": 1}, "fusion.enabled must be true or false, got 1"),
])
def test_parameters_are_validated(cls: type, kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ParameterError) as err:
        cls(**kwargs)
    assert str(err.value) == message


# --- fusion --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("mode", ["passive", "active"])
def test_fused_beats_travel_alone_on_class_d(mode: str) -> None:
    tr, travel, accel = _run(mode)
    stamps = grid_stamps(travel.size, 1000.0)
    force = None if mode == "passive" else tr.damper_force
    plain = _pipeline(mode, None).run(stamps, travel, force)
    fused = _pipeline(mode, ON).run(stamps, travel, force, accel=accel)
    keep = plain.published & fused.published
    keep[:2000] = False
    err_plain = np.sqrt(np.mean((plain.r_z - tr.normal_reaction)[keep] ** 2))
    err_fused = np.sqrt(np.mean((fused.r_z - tr.normal_reaction)[keep] ** 2))
    assert err_fused < 0.3 * err_plain  # measured 0.03-0.06x
    assert err_fused < 0.005 * R_ZS  # the target is 0.3 %; measured 0.03-0.09 %
    # The fused sigma is calibrated too: the truth inside +-2 sigma for most samples (the bench reports the figure).
    inside = np.mean(np.abs(fused.r_z - tr.normal_reaction)[keep] <= 2.0 * fused.sigma[keep])
    assert 0.85 <= inside <= 0.99, inside


def test_the_bias_is_learnt() -> None:
    _, travel, accel = _run("passive", bias=0.5)
    kf = FusedKalman(CORNER, SuspensionMode.PASSIVE, ON, 5e-5, 1000.0)
    kf.run(travel, np.zeros_like(travel), accel)
    assert kf.bias == pytest.approx(0.5, abs=0.01)


@pytest.mark.parametrize("mode", ["passive", "semi_active", "active"])
def test_vectorised_and_per_sample_paths_agree(mode: str) -> None:
    tr, travel, accel = _run(mode, seconds=6.0)
    accel[3000:3010] = math.nan  # a short gap: held over
    accel[4000:4100] = math.nan  # a long gap: the fused estimate restarts
    force = np.zeros_like(travel) if mode == "passive" else tr.damper_force
    block = NormalReactionObserver(CORNER, mode, EstimatorParams(), 1000.0, ON)
    whole = block.run(travel, force, accel)
    single = NormalReactionObserver(CORNER, mode, EstimatorParams(), 1000.0, ON)
    steps = [single.step(z, f, a) for z, f, a in zip(travel.tolist(), force.tolist(), accel.tolist(), strict=True)]
    assert np.array_equal(whole.trusted, [s.trusted for s in steps])
    assert np.max(np.abs(whole.value - np.array([s.value for s in steps]))) < 1e-6  # N; measured ~1e-9
    assert block.fused_samples == single.fused_samples
    # The same again in blocks of 100 (the vectorised path), with the gaps inside blocks.
    chunked = NormalReactionObserver(CORNER, mode, EstimatorParams(), 1000.0, ON)
    parts = [chunked.run(travel[i:i + 100], force[i:i + 100], accel[i:i + 100]).value for i in range(0, 6000, 100)]
    assert np.max(np.abs(np.concatenate(parts) - whole.value)) < 1e-6


def test_without_fusion_nothing_changes_bit_for_bit() -> None:
    tr, travel, accel = _run("active", seconds=5.0)
    stamps = grid_stamps(travel.size, 1000.0)
    reference = _pipeline("active", None).run(stamps, travel, tr.damper_force)
    off = _pipeline("active", FusionParams(enabled=False)).run(stamps, travel, tr.damper_force, accel=accel)
    given = _pipeline("active", None).run(stamps, travel, tr.damper_force, accel=accel)
    for other in (off, given):
        assert np.array_equal(other.published, reference.published)
        assert np.array_equal(other.r_z, reference.r_z, equal_nan=True)
    observer = NormalReactionObserver(CORNER, "active", EstimatorParams(), 1000.0)
    with_accel = NormalReactionObserver(CORNER, "active", EstimatorParams(), 1000.0, FusionParams())
    a = [observer.step(z, f) for z, f in zip(travel[:500].tolist(), tr.damper_force[:500].tolist(), strict=True)]
    b = [with_accel.step(z, f, g) for z, f, g in zip(travel[:500].tolist(), tr.damper_force[:500].tolist(),
                                                     accel[:500].tolist(), strict=True)]
    assert a == b
    assert with_accel.fused is None and observer.force_sigma == with_accel.force_sigma


def test_accelerometer_stopping_falls_back_to_the_travel_and_says_so() -> None:
    tr, travel, accel = _run("passive", seconds=8.0)
    stamps = grid_stamps(travel.size, 1000.0)
    plain = _pipeline("passive", None).run(stamps, travel)
    live = _pipeline("passive", ON)
    out: dict[int, float] = {}
    names = [JOINT]
    for k in range(travel.size):
        sec, ns = divmod(int(stamps[k]), 1_000_000_000)
        now = k * 1e-3
        if k < 5000:  # the accelerometer stops after 5 s
            out.update((t, r) for t, r, _ in live.imu(sec, ns, float(accel[k]), now))
        out.update((t, r) for t, r, _ in live.travel_paired(sec, ns, names, [float(travel[k])], [], now))
        if k == 4999:
            assert live.accelerometer_status(now)[0] is Level.OK
            assert live.accelerometer_status(now)[1] == "fusing the accelerometer"
    level, message, values = live.accelerometer_status(8.0)
    assert level is Level.WARN and "estimating from the travel alone" in message
    assert values["unpaired travel samples"] == 3000
    got = np.array([out.get(int(s), math.nan) for s in stamps])
    assert np.array_equal(np.isfinite(got), plain.published)  # every sample still estimated, none lost, no NaN out
    after = slice(5100, None)  # once the hold of the first missing samples is over: the travel-alone estimate
    assert np.allclose(got[after], plain.r_z[after], rtol=0.0, atol=1e-6)  # vectorised vs per-sample rounding
    err = (got - tr.normal_reaction)[2000:5000]
    assert np.sqrt(np.mean(err**2)) < 0.005 * R_ZS


def test_pairing_in_any_order_gives_the_block_result() -> None:
    _, travel, accel = _run("passive", seconds=4.0)
    stamps = grid_stamps(travel.size, 1000.0)
    block = _pipeline("passive", ON).run(stamps, travel, accel=accel)
    live = _pipeline("passive", ON)
    rng = np.random.default_rng(0)
    pending_imu: list[int] = []
    out: dict[int, tuple[float, float | None]] = {}
    for k in range(travel.size):
        sec, ns = divmod(int(stamps[k]), 1_000_000_000)
        pending_imu.append(k)
        if rng.random() < 0.5:  # the accelerometer's samples arrive before or up to a few samples after
            for j in pending_imu:
                s, n = divmod(int(stamps[j]), 1_000_000_000)
                out.update((t, (r, e)) for t, r, e in live.imu(s, n, float(accel[j]), 0.0))
            pending_imu = []
        out.update((t, (r, e)) for t, r, e in live.travel_paired(sec, ns, [JOINT], [float(travel[k])], [], 0.0))
    got = np.array([out.get(int(s), (math.nan, None))[0] for s in stamps[:-50]])
    assert np.array_equal(np.isfinite(got), block.published[:-50])
    assert np.nanmax(np.abs(got - block.r_z[:-50])) < 1e-6
    sigma = np.array([np.nan if (e := out.get(int(s), (0.0, None))[1]) is None else e for s in stamps[:-50]])
    assert np.array_equal(np.isfinite(sigma), block.published[:-50])  # a sigma with every estimate, live and block
    assert np.nanmax(np.abs(sigma - block.sigma[:-50])) < 1e-6


def test_pairing_releases_unmatched_samples() -> None:
    pairing: ImuPairing[int] = ImuPairing(1000.0, hold_samples=3)
    assert pairing.travel(0, 0) == []  # waits for its accelerometer sample
    assert pairing.imu(200_000, 1.0) == [(0, 1.0)]  # within half a sample
    assert pairing.travel(2_000_000, 2) == []
    [(item, value)] = pairing.imu(3_000_000, 3.0)  # the accelerometer passed stamp 2 ms: released without
    assert item == 2 and math.isnan(value)
    assert pairing.travel(3_000_000, 3) == [(3, 3.0)]
    assert [pairing.travel(k * 1_000_000, k) for k in (4, 5, 6)] == [[], [], []]
    released = pairing.travel(7_000_000, 7)  # a fourth waiting: give up, the accelerometer counts as absent
    assert [k for k, _ in released] == [4, 5, 6, 7] and all(math.isnan(v) for _, v in released)
    assert not pairing.present
    [(item, value)] = pairing.travel(8_000_000, 8)  # absent: no waiting
    assert item == 8 and math.isnan(value)
    assert pairing.imu(9_000_000, 9.0) == [] and pairing.present
    assert pairing.travel(9_000_000, 9) == [(9, 9.0)]
    assert pairing.unpaired == 6


def test_a_reconfiguration_keeps_the_waiting_samples() -> None:
    old = _pipeline("passive", ON)
    assert old.travel_paired(1, 0, [JOINT], [0.001], [], 0.0) == []  # waits for its accelerometer sample
    new = _pipeline("passive", ON)
    new.continue_from(old)
    assert new.imu(1, 0, 9.81, 0.0) == []  # released and estimated by the new pipeline (still settling)
    assert new.observer.samples_since_reset == 1 and new.observer.fused is not None
    assert new.observer.fused.count == 1 and new.imu_received == 1


@pytest.mark.parametrize("absurd", [1999.0, 9.9e4])
def test_an_absurd_accelerometer_sample_restarts_once_and_live_equals_block(absurd: float) -> None:
    """One absurd f_z sample within fusion.accel_limit (opened to its top, 1e5 m/s^2) spoils the fused
    estimate, which is refused as implausible; that restart forgets the learnt bias too (it may be
    what the sample spoilt), so the estimate settles once and stays on R_z,s, and the live and block
    paths publish the same estimates and count the same fused ones. (Keeping the bias, before the
    limit: 1e300 m/s^2 restarted the estimate 10 times and withheld 2/3 of the 3 s after it; 1e6 left
    the block path's bias 186 N off the live path's, and the block path counted the samples it
    re-estimated after each restart again: 7179 fused of 6000. Keeping it now: 2230 of 5601
    estimates differ between the paths.)"""
    n, at = 6000, 3000
    stamps = 1_000_000_000_000 + np.arange(n, dtype=np.int64) * 1_000_000
    accel = np.full(n, STANDARD_GRAVITY)  # at rest the specific force is +g along z (REP 103)
    accel[at] = absurd
    params = {"suspension.mode": "passive", "rate_hz": 1000.0, "fusion.enabled": True, "fusion.accel_limit": 1e5}
    live, block = (ObserverPipeline.from_parameters(params, JOINT) for _ in range(2))
    released = []
    for s, a in zip(stamps.tolist(), accel.tolist(), strict=True):
        released += live.travel_paired(s // 10**9, s % 10**9, [JOINT], [0.0], [], 0.0)
        released += live.imu(s // 10**9, s % 10**9, a, 0.0)
    out = block.run(stamps, np.zeros(n), None, 0.0, accel)
    assert [r[0] for r in released] == stamps[out.published].tolist()
    np.testing.assert_allclose([r[1] for r in released], out.r_z[out.published], rtol=1e-9)
    for pipeline in (live, block):
        assert pipeline.health.counts[Fault.IMPLAUSIBLE_ESTIMATE] == 1
    assert live.observer.fused_samples == block.observer.fused_samples <= n
    after = out.r_z[out.published & (np.arange(n) > at)]
    assert after.size >= n - at - 2 * block.observer.settle_samples
    assert np.all(np.abs(after - R_ZS) < 1e-3 * R_ZS)


@pytest.mark.parametrize("absurd", [1e308, -1e308, 2001.0, math.inf])
@pytest.mark.parametrize("path", ["live", "block"])
def test_an_accelerometer_sample_beyond_its_limit_is_refused(absurd: float, path: str) -> None:
    """|f_z| above fusion.accel_limit (2000 m/s^2) is no accelerometer's sample: refused and counted, the
    travel sample it pairs with estimated as without one, the fused estimate left unspoilt: nothing
    implausible, live or block. (1e308 m/s^2 made the fused value inf, which the fused filter dropped
    silently, and its bias could stay inf through every restart.)"""
    n, at = 4000, 2500
    stamps = 1_000_000_000_000 + np.arange(n, dtype=np.int64) * 1_000_000
    accel = np.full(n, STANDARD_GRAVITY)
    accel[at] = absurd
    pipeline = ObserverPipeline.from_parameters({"suspension.mode": "passive", "rate_hz": 1000.0,
                                                 "fusion.enabled": True}, JOINT)
    if path == "live":
        got = []
        for s, a in zip(stamps.tolist(), accel.tolist(), strict=True):
            got += pipeline.travel_paired(s // 10**9, s % 10**9, [JOINT], [0.0], [], 0.0)
            got += pipeline.imu(s // 10**9, s % 10**9, a, 0.0)
        values = np.array([r[1] for r in got])
    else:
        out = pipeline.run(stamps, np.zeros(n), None, 0.0, accel)
        values = out.r_z[out.published]
    assert pipeline.imu_refused == 1 and pipeline.imu_received == n - 1
    assert pipeline.health.counts[Fault.IMPLAUSIBLE_ESTIMATE] == 0
    assert values.size >= n - pipeline.observer.settle_samples and np.all(np.abs(values - R_ZS) < 1e-3 * R_ZS)


def test_a_restart_never_keeps_a_bias_that_is_not_finite() -> None:
    kf = FusedKalman(CORNER, SuspensionMode.PASSIVE, ON, 5e-5, 1000.0)
    kf.bias = 0.3
    kf.reset()
    assert kf.bias == 0.3  # a gap's restart keeps a learnt bias
    for spoilt in (math.nan, math.inf):
        kf.bias = spoilt
        kf.reset()
        assert kf.bias == 0.0
