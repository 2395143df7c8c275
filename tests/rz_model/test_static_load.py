"""The static load found online: a payload the observer was not told about, from the travel alone."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rz_model.errors import ParameterError
from rz_model.estimation.input_guard import InputLimits
from rz_model.estimation.observer import EstimatorParams
from rz_model.estimation.static_load import StaticLoadEstimator
from rz_model.monitoring.alarms import AlarmParams
from rz_model.parameters.params import CornerParams, SuspensionParams
from rz_model.physics.coupling import static_normal_reaction
from rz_model.physics.drive import drive
from rz_model.physics.plant import PlantParams
from rz_model.physics.recurrence import first_order
from rz_model.physics.scenario import Scenario, terrain_for
from rz_model.physics.sensor import SensorParams, TravelSensor
from rz_model.physics.terrain import TerrainParams
from rz_model.pipelines.monitor_pipeline import MonitorPipeline
from rz_model.pipelines.observer_pipeline import ObserverPipeline, grid_stamps

pytestmark = pytest.mark.offline

CORNER = CornerParams()
R_ZS = static_normal_reaction(CORNER)
RATE = 1000.0


def _estimator(**kw: float) -> StaticLoadEstimator:
    args = {"window": 10.0, "settle": 1.5, "payload_sigma": 0.15, "force_noise": 200e3 * 5e-5,
            "converged_fraction": 0.01, **kw}
    return StaticLoadEstimator(CORNER, RATE, **args)


def _drive(cls: str, scale: float, seconds: float, seed: int = 101, mode: str = "passive",
           zero: str = "nominal_load") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(true R_z, measured travel, F_sd) of a corner whose sprung mass is ``scale`` x nominal."""
    scenario = Scenario(terrain=TerrainParams(length=seconds * 40 / 3.6 + 100.0, terrain_class=cls, seed=seed),
                        suspension=SuspensionParams(mode=mode), rate_hz=RATE)
    plant = PlantParams(sprung_mass_scale=scale, travel_zero=zero)
    tr = drive(scenario, seconds, profile=terrain_for(scenario), plant=plant).trajectory
    travel = TravelSensor(SensorParams(seed=1000 + seed), RATE, plant.travel_offset(CORNER)).measure(tr.travel)
    return tr.normal_reaction, travel, tr.damper_force


def _true_excess(scale: float) -> float:
    return (scale - 1.0) * CORNER.sprung_mass * CORNER.gravity


def test_the_travel_zero_shows_a_payload_as_compression_and_the_true_zero_hides_it() -> None:
    heavy = PlantParams(sprung_mass_scale=1.3)
    stiff = PlantParams(sprung_mass_scale=1.3, stiffness_scale=1.25)
    assert heavy.travel_offset(CORNER) == pytest.approx(0.3 * 1221.7 * 9.81 / 200e3)  # 18 mm, compression
    assert stiff.travel_offset(CORNER) == pytest.approx(0.3 * 1221.7 * 9.81 / 250e3)  # the true spring's
    assert PlantParams(sprung_mass_scale=0.8).travel_offset(CORNER) < 0.0  # lighter: the spring extends
    assert PlantParams(stiffness_scale=1.2).travel_offset(CORNER) == 0.0  # calibrated on this spring at nominal
    assert dataclasses.replace(heavy, travel_zero="true_ride_height").travel_offset(CORNER) == 0.0
    with pytest.raises(ParameterError, match=r"plant\.travel_zero must be one of nominal_load, true_ride_height"):
        PlantParams(travel_zero="ride_height")


@pytest.mark.parametrize("field, value", [("static_load_window", -1.0), ("static_load_settle", 0.0),
                                          ("payload_sigma", 11.0), ("static_load_converged", 0.0)])
def test_its_parameters_are_refused_with_their_name_and_range(field: str, value: float) -> None:
    with pytest.raises(ParameterError, match=rf"estimator\.{field} must be in"):
        EstimatorParams(**{field: value})


def test_samples_one_by_one_equal_any_blocks_of_them() -> None:
    _, travel, _ = _drive("D", 1.2, 15.0)
    one = _estimator()
    live = np.array([[one.step(x), one.sigma] for x in travel.tolist()])
    block = _estimator()
    parts, start = [], 0
    for n in (1, 2, 497, 500, 501, 3, 9000, 4000, 496):  # across block closes and the end of the growing mean
        parts.append(np.column_stack(block.run(travel[start:start + n])))
        start += n
    assert start == travel.size
    np.testing.assert_allclose(np.concatenate(parts), live, rtol=1e-9, atol=1e-6)
    assert (block.excess, block.sigma) == pytest.approx((one.excess, one.sigma), rel=1e-9)


def test_an_absurd_sample_is_not_learnt_from_in_either_path() -> None:
    _, travel, _ = _drive("C", 1.1, 4.0)
    force = np.zeros(travel.size)
    force[1200] = 1e308  # finite, absurd
    travel = travel.copy()
    travel[2500] = np.nan
    clean = _estimator()
    clean.run(np.delete(travel, [1200, 2500]))
    for path in ("step", "run"):
        est = _estimator()
        if path == "step":
            for x, f in zip(travel.tolist(), force.tolist(), strict=True):
                est.step(x, f)
        else:
            est.run(travel, force)
        assert (est.excess, est.sigma) == pytest.approx((clean.excess, clean.sigma), rel=1e-9)


def test_the_prior_holds_until_the_settling_travel_is_in_then_the_data_take_over() -> None:
    est = _estimator()
    for _ in range(round(1.5 * RATE) - 1):  # estimator.static_load_settle
        est.step(0.01)  # 2 kN of payload, at rest
    assert est.excess == 0.0
    assert est.sigma == pytest.approx(0.15 * 1221.7 * 9.81)
    assert not est.converged
    est.step(0.01)
    assert est.excess == pytest.approx(2000.0, rel=1e-3) and est.converged


@pytest.mark.parametrize("scale", [0.8, 1.0, 1.3])
def test_at_rest_a_payload_is_found_within_two_seconds(scale: float) -> None:
    offset = PlantParams(sprung_mass_scale=scale).travel_offset(CORNER)
    travel = TravelSensor(SensorParams(seed=5), RATE, offset).measure(np.zeros(round(2.0 * RATE)))
    est = _estimator()
    for x in travel.tolist():
        est.step(x)
    truth = R_ZS + _true_excess(scale)
    assert abs(est.static_reaction - truth) <= 0.02 * truth
    assert est.converged
    assert est.payload == pytest.approx((scale - 1.0) * 1221.7, abs=0.02 * truth / 9.81)


@pytest.mark.parametrize("cls", ["C", "E"])
@pytest.mark.parametrize("scale", [0.8, 1.3])
def test_driving_a_payload_is_found_within_ten_seconds(cls: str, scale: float) -> None:
    _, travel, _ = _drive(cls, scale, 10.0)
    est = _estimator()
    est.run(travel)
    truth = R_ZS + _true_excess(scale)
    assert abs(est.static_reaction - truth) <= 0.02 * truth
    assert abs(est.static_reaction - truth) <= 4.0 * est.sigma  # and it knows about how well


@pytest.mark.parametrize("tau", [0.3, 1.0])
def test_its_sigma_is_the_spread_of_its_error_when_the_force_departs_as_a_momentum_derivative(tau: float) -> None:
    """An oracle of Newton's law for the body, not the simulator: s = Delta R + d/dt(m v) with v a bounded random
    body velocity (Ornstein-Uhlenbeck, 0.3 m/s, correlation time ``tau``), plus the sensor's white noise, and
    Delta R drawn from the prior. The posterior's 2-sigma holds the error about 95 % of the time, and its sigma is
    the error's RMS, where batch means of s took the departures as independent and claimed about 3x more.
    Slower body motion is claimed too small (1.5 s: 88 %, 3 s: 82 %; the module's docstring)."""
    mass, speed = 1221.7, 0.3
    prior = 0.15 * mass * 9.81
    a = np.exp(-1.0 / (tau * RATE))
    inside, err_sq, sigma_sq = [], [], []
    for seed in range(60):
        rng = np.random.default_rng(seed)
        shocks = rng.normal(0.0, speed * np.sqrt(1.0 - a * a), round(20.0 * RATE) + 1)
        shocks[0] = rng.normal(0.0, speed)  # v starts in its stationary spread: no start-up impulse in s
        v = first_order(a, shocks, 0.0)
        excess = rng.normal(0.0, prior)
        s = excess + mass * np.diff(v) * RATE + rng.normal(0.0, 10.0, v.size - 1)
        est = _estimator()
        out, sigma = est.run_force(s)
        at = np.arange(round(3.0 * RATE), s.size, 500)
        error = np.asarray(out)[at] - excess
        inside.append(np.abs(error) <= 2.0 * np.asarray(sigma)[at])
        err_sq.append(error**2)
        sigma_sq.append(np.asarray(sigma)[at] ** 2)
    coverage = float(np.mean(np.concatenate(inside)))
    ratio = float(np.sqrt(np.mean(np.concatenate(err_sq)) / np.mean(np.concatenate(sigma_sq))))
    assert 0.90 <= coverage <= 0.99, coverage
    assert 0.7 <= ratio <= 1.3, ratio


@pytest.mark.parametrize("seed", [101, 103])
def test_under_a_saturating_active_actuator_a_payload_is_found_within_ten_seconds(seed: int) -> None:
    """A 10 kN actuator saturates in about half the samples of class E: the body swings, and a payload of -20 % is
    still found within 2 % from 10 s on (batch means erred by 2.8 and 3.8 % after 10 s on these seeds, and held
    the estimate near the prior for 22 and 16 s)."""
    scale, seconds, noise = 0.8, 30.0, 5e-5
    scenario = Scenario(terrain=TerrainParams(length=seconds * 40 / 3.6 + 100.0, terrain_class="E", seed=seed),
                        suspension=SuspensionParams(mode="active", active_force_limit=10e3), rate_hz=RATE)
    plant = PlantParams(sprung_mass_scale=scale)
    tr = drive(scenario, seconds, profile=terrain_for(scenario), plant=plant).trajectory
    travel = TravelSensor(SensorParams(seed=1000 + seed, noise_std=noise), RATE,
                          plant.travel_offset(CORNER)).measure(tr.travel)
    assert np.mean(np.abs(tr.damper_force) >= 0.999 * 10e3) > 0.3  # it does saturate
    excess, _ = _estimator(force_noise=200e3 * noise).run(travel, tr.damper_force)
    truth = R_ZS + _true_excess(scale)
    error = np.abs(R_ZS + np.asarray(excess) - truth)
    assert np.all(error[round(10.0 * RATE):] <= 0.02 * truth), float(error[round(10.0 * RATE):].max() / truth)


@pytest.mark.parametrize("mode, loaded, bound", [("active", 0.8, 1.12), ("passive", 1.3, 1.03)])
def test_a_payload_costs_the_observer_little_while_the_suspension_force_swings(mode: str, loaded: float,
                                                                                bound: float) -> None:
    """Class E: the payload's input scales with S + m_s g, S the whole suspension force (the other body moves more
    or less under S), so the R_z error after 10 s stays near the nominal vehicle's. Active, -20 % with a saturating
    10 kN actuator, S stays large (the static share alone cost 1.31x); passive, +30 %, S holds the damper's
    C_s L' (without it, 1.07x)."""
    rms = {}
    for scale in (1.0, loaded):
        scenario = Scenario(terrain=TerrainParams(length=30.0 * 40 / 3.6 + 100.0, terrain_class="E", seed=101),
                            suspension=SuspensionParams(mode=mode, active_force_limit=10e3), rate_hz=RATE)
        plant = PlantParams(sprung_mass_scale=scale)
        tr = drive(scenario, 30.0, profile=terrain_for(scenario), plant=plant).trajectory
        travel = TravelSensor(SensorParams(seed=1101, noise_std=5e-5), RATE,
                              plant.travel_offset(CORNER)).measure(tr.travel)
        pipeline = ObserverPipeline(CORNER, mode, EstimatorParams(noise_std=5e-5), RATE, InputLimits(),
                                    "fl_suspension")
        out = pipeline.run(grid_stamps(travel.size, RATE), travel, tr.damper_force if mode == "active" else None)
        late = out.published & (np.arange(travel.size) >= round(10.0 * RATE))
        rms[scale] = float(np.sqrt(np.mean((out.r_z[late] - tr.normal_reaction[late]) ** 2)))
    assert rms[loaded] <= bound * rms[1.0], rms


def test_the_observer_is_right_under_an_untold_payload_and_wrong_without_the_static_load() -> None:
    truth, travel, _ = _drive("D", 1.3, 20.0)
    stamps = grid_stamps(travel.size, RATE)

    def rms(window: float) -> float:
        pipeline = ObserverPipeline(CORNER, "passive", EstimatorParams(static_load_window=window), RATE,
                                    InputLimits(), "fl_suspension")
        out = pipeline.run(stamps, travel)
        keep = out.published.copy()
        keep[:round(10.0 * RATE)] = False  # after convergence
        return float(np.sqrt(np.mean((out.r_z - truth)[keep] ** 2)))

    with_static, without = rms(10.0), rms(0.0)
    assert with_static < 0.02 * R_ZS  # the nominal corner's figure on class D is ~1.4 %
    assert without > 2.0 * with_static  # the (1 + m_u/m_s) factor applied to the payload's deflection


def test_a_payload_added_at_a_stop_is_followed() -> None:
    _, before, _ = _drive("D", 1.0, 10.0, seed=7)
    _, after, _ = _drive("D", 1.3, 40.0, seed=8)  # 30 % loaded at the stop, then on again
    est = _estimator()
    est.run(before)
    assert abs(est.excess) <= 0.02 * R_ZS
    est.run(after)
    assert abs(est.excess - _true_excess(1.3)) <= 0.02 * R_ZS


def test_the_travel_input_status_carries_the_static_load_and_the_payload() -> None:
    _, travel, _ = _drive("C", 1.2, 12.0)
    pipeline = ObserverPipeline(CORNER, "passive", EstimatorParams(), RATE, InputLimits(), "fl_suspension")
    pipeline.run(grid_stamps(travel.size, RATE), travel)
    _, _, values = pipeline.status(0.0)
    truth = R_ZS + _true_excess(1.2)
    assert abs(values["static load [N]"] - truth) <= 0.02 * truth
    assert values["payload [kg]"] == pytest.approx(0.2 * 1221.7, abs=0.02 * truth / 9.81)
    assert 0.0 < values["static load 1-sigma [N]"] <= 0.01 * R_ZS and values["static load converged"] == 1
    plain = ObserverPipeline(CORNER, "passive", EstimatorParams(static_load_window=0.0), RATE, InputLimits(),
                             "fl_suspension")
    assert "static load [N]" not in plain.status(0.0)[2]  # off: nothing claimed


def test_the_monitor_limits_follow_a_payload_added_at_a_stop() -> None:
    """The steering limit (0.2 R_z,s) and the contact-load floor of R_z^min follow the static load the R_z
    estimates show, live and in a bulk run alike; with the static load off they stay at the nominal."""
    before, _, _ = _drive("D", 1.0, 20.0, seed=7)
    after, _, _ = _drive("D", 1.3, 40.0, seed=8)
    r_z = np.concatenate([before, after])
    stamps = grid_stamps(r_z.size, RATE)
    scenario = Scenario(rate_hz=RATE)
    bulk = MonitorPipeline(scenario, AlarmParams()).run(stamps, r_z)
    steering = bulk["normal_reaction"] - bulk["steering_margin"]
    at_stop, end = before.size - 1, r_z.size - 1
    assert steering[at_stop] == pytest.approx(0.2 * R_ZS, rel=0.02)
    assert steering[end] == pytest.approx(0.2 * (R_ZS + _true_excess(1.3)), rel=0.02)
    live = MonitorPipeline(scenario, AlarmParams())
    limits = []
    for stamp, value in zip(stamps.tolist(), r_z.tolist(), strict=True):
        live.step(*divmod(stamp, 1_000_000_000), value, stamp / 1e9)
        limits.append(live.last.steering_limit)
    np.testing.assert_allclose(limits, steering, rtol=1e-9)
    assert live.report(stamps[-1] / 1e9)["steering"][2]["static load [N]"] == pytest.approx(steering[end] / 0.2)
    fixed = MonitorPipeline(scenario, AlarmParams(), estimator=EstimatorParams(static_load_window=0.0)).run(stamps, r_z)
    assert np.all(fixed["normal_reaction"] - fixed["steering_margin"] == pytest.approx(0.2 * R_ZS))


def _asymmetric_drive(corner_ratio: float, plant_ratio: float) -> tuple[np.ndarray, np.ndarray, CornerParams]:
    corner = CornerParams(damping_rebound_ratio=corner_ratio)
    scenario = Scenario(corner=corner, terrain=TerrainParams(length=20.0 * 40 / 3.6 + 100.0, terrain_class="E",
                                                              seed=101), rate_hz=RATE)
    tr = drive(scenario, 20.0, profile=terrain_for(scenario), plant=PlantParams(damper_rebound_ratio=plant_ratio))
    return tr.trajectory.normal_reaction, TravelSensor(SensorParams(seed=1101), RATE).measure(tr.trajectory.travel), \
        corner


def test_a_known_asymmetric_damper_costs_little_and_an_unknown_one_much() -> None:
    """compression : rebound = 1 : 2 on class E: told (corner.damping_rebound_ratio), the observer applies the
    remainder -(C_c - C_r)/2 |L'| as a known force; untold (the plant's own ratio), it misses it."""
    def rms(corner_ratio: float, plant_ratio: float) -> float:
        truth, travel, corner = _asymmetric_drive(corner_ratio, plant_ratio)
        out = ObserverPipeline(corner, "passive", EstimatorParams(), RATE, InputLimits(), "fl_suspension").run(
            grid_stamps(travel.size, RATE), travel)
        keep = out.published.copy()
        keep[:1000] = False
        return float(np.sqrt(np.mean((out.r_z - truth)[keep] ** 2)))

    nominal, known, unknown = rms(1.0, 1.0), rms(2.0, 1.0), rms(1.0, 2.0)
    assert known <= 1.15 * nominal  # bench_rough: 1.02-1.10x on classes C-F
    assert unknown >= 2.0 * nominal  # 1.9-3.6x


def test_the_asymmetric_damper_path_equals_sample_by_sample() -> None:
    _, travel, corner = _asymmetric_drive(2.0, 1.0)
    travel = travel[:3000]
    stamps = grid_stamps(travel.size, RATE)
    block = ObserverPipeline(corner, "passive", EstimatorParams(), RATE, InputLimits(), "fl_suspension").run(
        stamps, travel)
    one = ObserverPipeline(corner, "passive", EstimatorParams(), RATE, InputLimits(), "fl_suspension")
    live = [one.step(int(s) // 1_000_000_000, int(s) % 1_000_000_000, ["fl_suspension"], [float(x)], [], 0.0)
            for s, x in zip(stamps, travel, strict=True)]
    published = np.array([v is not None for v in live])
    assert np.array_equal(published, block.published)
    np.testing.assert_allclose(np.array([v for v in live if v is not None]), block.r_z[block.published], rtol=1e-9)


def test_the_true_ride_height_zero_hides_the_payload_and_the_nominal_load_zero_shows_it() -> None:
    """The documented difference (docs/vehicle.md "Payload and the static load").

    Zeroed at the true ride height, 20 % more body reads no travel, so the observer keeps the nominal
    static load and misses the payload's weight in every estimate; zeroed at the nominal-load ride
    height, as vehicles calibrate, it finds both."""
    payload = _true_excess(1.2)
    found = {}
    for zero in ("true_ride_height", "nominal_load"):
        truth, travel, _ = _drive("D", 1.2, 20.0, zero=zero)
        pipeline = ObserverPipeline(CORNER, "passive", EstimatorParams(), RATE, InputLimits(), "fl_suspension")
        out = pipeline.run(grid_stamps(travel.size, RATE), travel)
        keep = out.published.copy()
        keep[:round(10.0 * RATE)] = False
        found[zero] = (float(np.mean((out.r_z - truth)[keep])), pipeline.status(0.0)[2]["static load [N]"])
    bias, static = found["true_ride_height"]
    assert bias == pytest.approx(-payload, rel=0.05)  # the whole payload's weight, missed
    assert static == pytest.approx(R_ZS, abs=0.01 * R_ZS)
    bias, static = found["nominal_load"]
    assert abs(bias) < 0.01 * payload
    assert static == pytest.approx(R_ZS + payload, rel=0.02)
