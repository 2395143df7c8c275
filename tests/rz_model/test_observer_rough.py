"""The adaptive observer on rough ground: lift-off and landing, one tuning for classes A-G, a calibrated sigma."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rz_model.errors import ParameterError
from rz_model.estimation.observer import EstimatorParams, NormalReactionObserver
from rz_model.parameters.params import CornerParams, SuspensionParams
from rz_model.physics.coupling import static_normal_reaction, tire_ground_damping, tire_ground_stiffness
from rz_model.physics.drive import drive
from rz_model.physics.scenario import Scenario
from rz_model.physics.sensor import SensorParams, TravelSensor
from rz_model.physics.terrain import TerrainParams

pytestmark = pytest.mark.offline

CORNER = CornerParams()
R_ZS = static_normal_reaction(CORNER)
NOISE = 5e-5
LEDGE_AT = 1.0  # s
LEDGE_DEPTH = 0.6  # m: the soft soil carries the wheel 0.43 m deep at rest, so only a deep ledge unloads it


def _ledge_drive() -> tuple[np.ndarray, np.ndarray]:
    """(true R_z [N], travel [m]) at 1 kHz of a passive corner driven off a ledge: the wheel flies, then lands.

    An independent oracle: the two masses in height coordinates (up positive) with a unilateral
    tire-ground spring-damper, integrated by ``solve_ivp``; none of the project's dynamics.
    """
    c = CORNER
    k_t, c_t = tire_ground_stiffness(c), tire_ground_damping(c)
    m_s, m_u, k_s, c_s = c.sprung_mass, c.unsprung_mass, c.suspension_stiffness, c.suspension_damping

    def ground(t: float) -> tuple[float, float]:
        ramp = min(max((t - LEDGE_AT) / 0.01, 0.0), 1.0)
        return -LEDGE_DEPTH * ramp, (-LEDGE_DEPTH / 0.01 if LEDGE_AT <= t < LEDGE_AT + 0.01 else 0.0)

    def reaction(t: float, y: np.ndarray) -> float:
        h_g, v_g = ground(t)
        squeeze = h_g - y[1] + R_ZS / k_t
        return max(0.0, k_t * squeeze + c_t * (v_g - y[3])) if squeeze > 0.0 else 0.0  # a tire cannot pull

    def rhs(t: float, y: np.ndarray) -> list[float]:
        spring = k_s * (y[1] - y[0]) + c_s * (y[3] - y[2])  # deviation from rest, compression positive
        return [y[2], y[3], spring / m_s, (reaction(t, y) - R_ZS - spring) / m_u]

    t = np.arange(0.0, 3.0, 1e-3)
    sol = solve_ivp(rhs, (0.0, t[-1]), [0.0, 0.0, 0.0, 0.0], t_eval=t, max_step=2e-4, rtol=1e-8, atol=1e-10)
    truth = np.array([reaction(ti, sol.y[:, i]) for i, ti in enumerate(t)])
    travel = sol.y[1] - sol.y[0]
    return truth, travel + np.random.default_rng(7).normal(0.0, NOISE, t.size)


def test_through_a_lift_off_the_estimate_stays_finite_near_zero_and_settles_after_landing() -> None:
    truth, travel = _ledge_drive()
    flight = np.flatnonzero(truth == 0.0)
    assert flight.size > 100 and flight[-1] < truth.size - 1500  # a real flight, landed well before the end
    observer = NormalReactionObserver(CORNER, "passive", EstimatorParams(), 1000.0)
    out = observer.run(travel)
    r_z, sigma = out.value, out.sigma
    assert np.isfinite(r_z).all() and np.isfinite(sigma).all() and (sigma > 0.0).all()
    assert (r_z >= 0.0).all()  # never a pulling tire
    # The travel cannot show the lift-off for the first few ms (R_z,s / m_u x t^2 / 2 < sigma_L): judged after 5 ms.
    in_flight = np.abs(r_z[flight[5:]]) <= 0.03 * R_ZS
    assert in_flight.mean() >= 0.9, in_flight.mean()  # the bench reports the exact share
    settled = slice(flight[-1] + 300, flight[-1] + 1300)
    assert np.sqrt(np.mean((r_z - truth)[settled] ** 2)) < 0.03 * R_ZS
    # The live path gives the same numbers through flight and landing.
    live = NormalReactionObserver(CORNER, "passive", EstimatorParams(), 1000.0)
    steps = [live.step(float(z)) for z in travel]
    assert np.allclose([s.value for s in steps], r_z, rtol=0, atol=1e-9 * R_ZS)
    assert np.allclose([s.sigma for s in steps], sigma, rtol=0, atol=1e-9 * R_ZS)


@pytest.mark.parametrize("mode", ["passive", "active"])
def test_the_vectorised_bank_equals_its_per_sample_path(mode: str) -> None:
    scenario = Scenario(suspension=SuspensionParams(mode=mode), terrain=TerrainParams(terrain_class="F", seed=3))
    traj = drive(scenario, 4.0).trajectory
    travel = traj.travel + np.random.default_rng(3).normal(scale=NOISE, size=traj.travel.size)
    block = NormalReactionObserver(CORNER, mode, EstimatorParams(), 1000.0)
    out = block.run(travel, traj.damper_force)
    live = NormalReactionObserver(CORNER, mode, EstimatorParams(), 1000.0)
    steps = [live.step(float(z), float(f)) for z, f in zip(travel, traj.damper_force, strict=True)]
    assert np.allclose([s.value for s in steps], out.value, rtol=0, atol=1e-9 * R_ZS)
    assert np.allclose([s.sigma for s in steps], out.sigma, rtol=0, atol=1e-9 * R_ZS)
    assert [s.trusted for s in steps] == out.trusted.tolist()


def _observed(cls: str, mode: str, seed: int, duration: float = 20.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    scenario = Scenario(suspension=SuspensionParams(mode=mode),
                        terrain=TerrainParams(terrain_class=cls, seed=seed, length=duration * 40 / 3.6 + 100.0))
    traj = drive(scenario, duration).trajectory
    travel = TravelSensor(SensorParams(noise_std=NOISE, seed=1000 + seed)).measure(traj.travel)
    out = NormalReactionObserver(CORNER, mode, EstimatorParams(), 1000.0).run(travel, traj.damper_force)
    r_z, sigma, trusted = out.value, out.sigma, out.trusted
    keep = trusted.copy()
    keep[:1000] = False
    return r_z[keep], sigma[keep], traj.normal_reaction[keep]


@pytest.mark.parametrize(("cls", "bound_pct"), [("A", 0.8), ("G", 8.0)])
@pytest.mark.parametrize("mode", ["passive", "active"])
def test_one_default_tuning_serves_smooth_and_very_rough_ground(cls: str, bound_pct: float, mode: str) -> None:
    r_z, _, truth = _observed(cls, mode, seed=3)
    contact = truth >= 0.0  # the linear plant's pulling ground (R_z < 0) has no physical estimate to match
    rms_pct = 100 * np.sqrt(np.mean((r_z - truth)[contact] ** 2)) / R_ZS
    assert rms_pct < bound_pct, rms_pct  # generous; bench/bench_rough.py reports the figures against a tuned filter


@pytest.mark.parametrize("cls", ["C", "D", "E", "F"])
def test_the_published_sigma_covers_the_truth(cls: str) -> None:
    r_z, sigma, truth = _observed(cls, "active", seed=3)
    coverage = np.mean(np.abs(r_z - truth) <= 2.0 * sigma)
    assert 0.85 <= coverage <= 0.99, coverage


@pytest.mark.parametrize(("field", "value", "allowed"), [
    ("bank_size", 2.5, "a whole number"), ("bank_size", 0, r"in \[1, 32\]"),
    ("bank_min_noise", 0.0, r"in \[1, 1e\+16\]"), ("bank_window", 0.0, r"in \[0.001, 60\]"),
    ("flight_window", -1.0, r"in \[0, 1\]"), ("flight_noise", 0.0, r"in \[1e-06, 1e\+06\]"),
    ("model_error_floor", 2.0, r"in \[0, 1\]"), ("model_error_gain", -0.1, r"in \[0, 10\]"),
    ("model_error_window", 0.0, r"in \[0.001, 600\]"),
])
def test_every_new_estimator_parameter_is_validated(field: str, value: float, allowed: str) -> None:
    with pytest.raises(ParameterError, match=rf"estimator\.{field} must be {allowed}.*got {value:g}"):
        EstimatorParams(**{field: value})


def test_the_bank_noise_range_must_be_ordered() -> None:
    with pytest.raises(ParameterError, match=r"estimator\.bank_max_noise must be >= estimator\.bank_min_noise"):
        dataclasses.replace(EstimatorParams(), bank_min_noise=1e12, bank_max_noise=1e9)
