"""The suspension identified online from a body accelerometer, and the observer that uses it."""

from __future__ import annotations

import dataclasses
import math
from functools import cache

import numpy as np
import pytest

from rz_model.errors import ParameterError
from rz_model.estimation.identification import IdentificationParams, SuspensionIdentifier
from rz_model.estimation.input_guard import Fault
from rz_model.estimation.observer import EstimatorParams, NormalReactionObserver
from rz_model.parameters.params import CornerParams, SuspensionMode, SuspensionParams
from rz_model.physics.accelerometer import Accelerometer, AccelerometerParams
from rz_model.physics.coupling import static_normal_reaction
from rz_model.physics.drive import drive
from rz_model.physics.plant import PlantParams
from rz_model.physics.scenario import Scenario, terrain_for
from rz_model.physics.sensor import SensorParams, TravelSensor
from rz_model.physics.terrain import TerrainParams
from rz_model.pipelines.observer_pipeline import ObserverPipeline, grid_stamps

pytestmark = pytest.mark.offline

CORNER = CornerParams()
R_ZS = static_normal_reaction(CORNER)
RATE = 1000.0
NOISE = 5e-5
ON = IdentificationParams(enabled=True)


@cache
def _drive(cls: str, mode: str, plant: PlantParams, seconds: float, seed: int = 101) -> tuple[np.ndarray, ...]:
    """(true R_z, measured travel, F_sd, body f_z) of a drive; the body accelerometer reads g - z_s'' plus noise."""
    scenario = Scenario(terrain=TerrainParams(length=seconds * 40 / 3.6 + 100.0, terrain_class=cls, seed=seed),
                        suspension=SuspensionParams(mode=mode), rate_hz=RATE)
    tr = drive(scenario, seconds, profile=terrain_for(scenario), plant=plant).trajectory
    travel = TravelSensor(SensorParams(noise_std=NOISE, seed=1000 + seed), RATE,
                          plant.travel_offset(CORNER)).measure(tr.travel)
    body = Accelerometer(AccelerometerParams(seed=7), RATE, CORNER.gravity).measure(tr.a_s)
    return tr.normal_reaction, travel, tr.damper_force, body


def _truth(plant: PlantParams) -> dict[str, float]:
    true = plant.true_corner(CORNER)
    c_c, c_r = true.damper_coefficients(plant.damper_rebound_ratio)
    return {"sprung_mass": true.sprung_mass, "suspension_stiffness": true.suspension_stiffness,
            "damping_compression": c_c, "damping_rebound": c_r}


def _observe(mode: str, data: tuple[np.ndarray, ...], identification: IdentificationParams | None,
             after: float = 30.0) -> tuple[float, NormalReactionObserver]:
    """R_z RMS [% of R_z,s] after ``after`` seconds, and the observer."""
    truth, travel, force, body = data
    observer = NormalReactionObserver(CORNER, SuspensionMode(mode), EstimatorParams(noise_std=NOISE), RATE,
                                      identification=identification)
    out = observer.run(travel, force, body_accel=body)
    start = round(after * RATE)
    return 100.0 * float(np.sqrt(np.mean((out.value - truth)[start:] ** 2))) / R_ZS, observer


@cache
def _nominal_rms(mode: str) -> float:
    """The nominal plant's R_z RMS after 30 s, observed without identification: the reference of the ratios."""
    return _observe(mode, _drive("D", mode, PlantParams(), 40.0), None)[0]


@pytest.mark.parametrize(("mode", "plant"), [
    ("passive", PlantParams(stiffness_scale=1.1)),
    ("passive", PlantParams(stiffness_scale=0.9)),
    ("passive", PlantParams(damper_rebound_ratio=2.0)),
    ("active", PlantParams(stiffness_scale=1.1)),
], ids=["passive K_s +10 %", "passive K_s -10 %", "passive damper 1:2", "active K_s +10 %"])
def test_a_mis_set_suspension_is_identified_within_3_percent_and_r_z_is_within_1_2x_nominal(
        mode: str, plant: PlantParams) -> None:
    """Class D, 40 s: after 30 s the identified values are within 3 % of the plant's, and R_z is within 1.2x the
    nominal plant's RMS (the issue's targets) and better than without identification (1.06-1.1x nominal for the
    passive spring, 2.6x for the damper, 3.5x for the active spring)."""
    nominal = _nominal_rms(mode)
    data = _drive("D", mode, plant, 40.0)
    told, observer = _observe(mode, data, ON)
    untold, _ = _observe(mode, data, None)
    result = observer.identified
    assert result is not None and result.converged
    truth = _truth(plant)
    for name, value, sigma in zip(result.names, result.values, result.sigmas, strict=True):
        assert value == pytest.approx(truth[name], rel=0.03), name
        assert 0.0 < sigma < 0.01 * value, name
    print(f"{mode} {plant}: RMS {told:.3f} % identified, {untold:.3f} % not, nominal plant {nominal:.3f} %")
    assert told <= 1.2 * nominal
    assert told < untold


def test_the_nominal_plant_is_not_made_worse() -> None:
    nominal = _nominal_rms("passive")
    told, observer = _observe("passive", _drive("D", "passive", PlantParams(), 40.0), ON)
    assert observer.identified is not None and observer.identified.converged
    assert told <= 1.02 * nominal


def test_without_excitation_nothing_is_learnt_and_nothing_drifts() -> None:
    """At rest (noise only) no sample is learnt; a drive then a minute at rest leaves the values as they were."""
    rng = np.random.default_rng(3)
    rest = 60_000
    travel = rng.normal(0.0, NOISE, rest)
    body = CORNER.gravity + rng.normal(0.0, 0.022, rest)
    ident = SuspensionIdentifier(CORNER, SuspensionMode.PASSIVE, ON, RATE)
    for z, f in zip(travel.tolist(), body.tolist(), strict=True):
        ident.step(z, 0.0, f)
    assert ident.learnt == 0 and not ident.converged
    assert ident.departure() == (0.0, 0.0, 0.0)

    _, driven, _, accel = _drive("D", "passive", PlantParams(stiffness_scale=1.1), 40.0)
    ident = SuspensionIdentifier(CORNER, SuspensionMode.PASSIVE, ON, RATE)
    for z, f in zip(driven.tolist(), accel.tolist(), strict=True):
        ident.step(z, 0.0, f)
    assert ident.converged
    parked = (driven[-1] + travel).tolist()  # stopped where the drive ended
    for z, f in zip(parked[:1000], body[:1000].tolist(), strict=True):  # the L' fit's window leaves the drive
        ident.step(z, 0.0, f)
    before, learnt = ident.result.values, ident.learnt
    for z, f in zip(parked[1000:], body[1000:].tolist(), strict=True):
        ident.step(z, 0.0, f)
    assert ident.learnt == learnt and ident.result.values == pytest.approx(before, rel=1e-12)


def test_one_by_one_equals_any_blocks() -> None:
    _, travel, force, body = _drive("D", "passive", PlantParams(damper_rebound_ratio=2.0), 8.0)
    params = IdentificationParams(enabled=True, update=0.05, window=5.0)

    def make() -> NormalReactionObserver:
        return NormalReactionObserver(CORNER, SuspensionMode.PASSIVE, EstimatorParams(noise_std=NOISE), RATE,
                                      identification=params)

    whole = make()
    out = whole.run(travel, force, body_accel=body)
    single = make()
    one = np.array([single.step(z, f, body_accel=a).value
                    for z, f, a in zip(travel.tolist(), force.tolist(), body.tolist(), strict=True)])
    blocks = make()
    parts = np.concatenate([blocks.run(travel[k:k + 777], force[k:k + 777], body_accel=body[k:k + 777]).value
                            for k in range(0, travel.size, 777)])
    assert whole.identified is not None and whole.identified.converged
    assert whole.identified == single.identified == blocks.identified
    np.testing.assert_allclose(one, out.value, rtol=0.0, atol=1e-6 * R_ZS)
    np.testing.assert_allclose(parts, out.value, rtol=0.0, atol=1e-6 * R_ZS)


def test_a_gap_keeps_what_was_learnt_and_an_implausible_restart_forgets_it() -> None:
    _, travel, force, body = _drive("D", "active", PlantParams(stiffness_scale=1.1), 20.0)
    observer = NormalReactionObserver(CORNER, SuspensionMode.ACTIVE, EstimatorParams(noise_std=NOISE), RATE,
                                      identification=ON)
    observer.run(travel, force, body_accel=body)
    learnt = observer.identified
    assert learnt is not None and learnt.converged
    observer.reset()  # a dropout: the suspension is still the same
    assert observer.identified == learnt
    observer.reset(keep_bias=False)  # an implausible estimate: anything learnt may be what went wrong
    after = observer.identified
    assert after is not None and not after.converged and after.learnt == 0
    assert after.values == (CORNER.sprung_mass, CORNER.suspension_stiffness)


def test_absurd_or_missing_body_samples_are_not_learnt_from() -> None:
    ident = SuspensionIdentifier(CORNER, SuspensionMode.ACTIVE, ON, RATE)
    _, travel, force, body = _drive("D", "active", PlantParams(), 5.0)
    spoilt = body.copy()
    spoilt[1000:1100] = 1e6  # refused (beyond accel_limit)
    spoilt[2000:2100] = math.nan  # no sample
    for z, f, a in zip(travel.tolist(), force.tolist(), spoilt.tolist(), strict=True):
        ident.step(z, f, a)
    assert ident.refused == 100
    assert ident.converged and ident.result.values[1] == pytest.approx(CORNER.suspension_stiffness, rel=0.01)


def test_without_a_body_accelerometer_the_observer_is_the_nominal_one() -> None:
    _, travel, force, _ = _drive("D", "passive", PlantParams(damper_rebound_ratio=2.0), 5.0)
    told = NormalReactionObserver(CORNER, SuspensionMode.PASSIVE, EstimatorParams(noise_std=NOISE), RATE,
                                  identification=ON)
    plain = NormalReactionObserver(CORNER, SuspensionMode.PASSIVE, EstimatorParams(noise_std=NOISE), RATE)
    np.testing.assert_array_equal(told.run(travel, force).value, plain.run(travel, force).value)
    assert told.identified is not None and told.identified.learnt == 0


@pytest.mark.parametrize(("field", "value"), [("window", 0.5), ("rate_window", 0.001), ("min_rate", -1.0),
                                              ("update", 0.0), ("converged", 0.0), ("accel_limit", 0.5)])
def test_its_parameters_are_refused_with_their_name_and_range(field: str, value: float) -> None:
    with pytest.raises(ParameterError, match=rf"identification\.{field}"):
        IdentificationParams(**{field: value})
    with pytest.raises(ParameterError, match=r"identification\.enabled.*true or false"):
        IdentificationParams(enabled="yes")  # type: ignore[arg-type]


DECLARED = {"sprung_mass_tolerance": 0.1, "unsprung_mass_tolerance": 0.1, "suspension_stiffness_tolerance": 0.1,
            "suspension_damping_tolerance": 0.2}


def _with_tolerances(mode: str, data: tuple[np.ndarray, ...], identification: IdentificationParams | None,
                     **tolerances: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(estimate, sigma, truth) after 30 s, the observer's corner with these tolerances declared."""
    truth, travel, force, body = data
    corner = dataclasses.replace(CORNER, **tolerances)
    out = NormalReactionObserver(corner, SuspensionMode(mode), EstimatorParams(noise_std=NOISE), RATE,
                                 identification=identification).run(travel, force, body_accel=body)
    start = round(30.0 * RATE)
    return out.value[start:], out.sigma[start:], truth[start:]


def test_declared_tolerances_widen_the_sigma_and_change_no_estimate() -> None:
    """Active, class D, the true spring 10 % stiffer than told: declaring the spring's 10 % tolerance takes the
    +-2 sigma coverage from about 45 % to about 80 % (at the tolerance's edge a normal 2-sigma bound covers less
    than 95 %); the estimate itself is the same to the bit."""
    data = _drive("D", "active", PlantParams(stiffness_scale=1.1), 40.0)
    plain, plain_sigma, truth = _with_tolerances("active", data, None)
    told, told_sigma, _ = _with_tolerances("active", data, None, **DECLARED)
    np.testing.assert_array_equal(told, plain)
    assert np.all(told_sigma >= plain_sigma) and np.mean(told_sigma) > 1.5 * np.mean(plain_sigma)
    before = np.mean(np.abs(plain - truth) <= 2.0 * plain_sigma)
    after = np.mean(np.abs(told - truth) <= 2.0 * told_sigma)
    print(f"K_s +10 % active: coverage {100 * before:.1f} % undeclared, {100 * after:.1f} % with 10 % declared")
    assert before < 0.6 and after > 0.75


def test_what_identification_learnt_no_longer_counts_as_unknown() -> None:
    """Identified and applied, the spring's and damper's share of the sigma is their identified 1-sigma: the
    sigma shrinks back near the undeclared one, and the identified estimate is covered."""
    data = _drive("D", "active", PlantParams(stiffness_scale=1.1), 40.0)  # active: the spring's share dominates
    _, declared_sigma, _ = _with_tolerances("active", data, None, **DECLARED)
    value, learnt_sigma, truth = _with_tolerances("active", data, ON, **DECLARED)
    assert np.mean(learnt_sigma) < 0.7 * np.mean(declared_sigma)
    assert 0.93 <= np.mean(np.abs(value - truth) <= 2.0 * learnt_sigma) <= 0.99


@pytest.mark.parametrize("field", list(DECLARED))
def test_tolerances_are_refused_with_their_name_and_range(field: str) -> None:
    with pytest.raises(ParameterError, match=rf"corner\.{field} must be in \[0, 1\], got 1.5"):
        CornerParams(**{field: 1.5})


def test_after_an_implausible_restart_the_block_path_still_equals_the_live_one() -> None:
    """An absurd F_sd (1e7 N, the force limit opened) at 9 s makes the estimate implausible: the restart forgets
    what was identified. The block path runs the samples after it again; it then gives what the live path gives,
    sample for sample, with the same identification and the same count of refused body samples."""
    _, travel, force, body = _drive("D", "active", PlantParams(stiffness_scale=1.1), 12.0)
    force, body = force.copy(), body.copy()
    force[9000] = 1e7
    body[9500:9510] = 1e6  # absurd body samples after the restart, refused (and counted once) in either path
    values = {"suspension.mode": "active", "rate_hz": RATE, "input.force_limit": 1000.0,
              "estimator.noise_std": NOISE, "identification.enabled": True}
    stamps = grid_stamps(travel.size, RATE)
    block = ObserverPipeline.from_parameters(values, "fl_suspension")
    out = block.run(stamps, travel, force, body_accel=body)
    live = ObserverPipeline.from_parameters(values, "fl_suspension")
    one = [live.estimate(int(s), float(z), float(f), 0.0, body_accel=float(a))
           for s, z, f, a in zip(stamps, travel, force, body, strict=True)]
    assert block.health.counts[Fault.IMPLAUSIBLE_ESTIMATE] == live.health.counts[Fault.IMPLAUSIBLE_ESTIMATE] == 1
    published = np.array([v is not None for v in one])
    np.testing.assert_array_equal(out.published, published)
    np.testing.assert_allclose(out.r_z[published], np.array([v for v in one if v is not None]), rtol=0.0,
                               atol=1e-6 * R_ZS)
    assert block.observer.identified == live.observer.identified
    assert live.observer.identified is not None and live.observer.identified.refused == 10
    counted = "body accelerometer samples"  # body_imu() counts them live; estimate() is called directly here
    assert ({k: v for k, v in block.identification_status(0.0)[2].items() if k != counted}
            == {k: v for k, v in live.identification_status(0.0)[2].items() if k != counted})
