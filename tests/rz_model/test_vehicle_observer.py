"""The vehicle observer: one JointState for every corner equals each corner's own observer fed its own joint.

Oracle: a separate :class:`ObserverPipeline` per corner, fed a JointState that carries only its
joint (or none, where the vehicle's message lacks it), one sample at a time. Corners differ in
their masses and suspension modes; faults are put on one corner while the others go on.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import pytest

from rz_model.estimation.input_guard import Fault, InputLimits
from rz_model.estimation.observer import EstimatorParams
from rz_model.parameters.params import CornerParams, SuspensionMode
from rz_model.physics.drive import drive
from rz_model.physics.scenario import Scenario
from rz_model.physics.sensor import SensorParams, TravelSensor
from rz_model.pipelines.observer_pipeline import ObserverPipeline
from rz_model.pipelines.vehicle_observer import CornerState, VehicleObserver

pytestmark = pytest.mark.offline

MS = 1_000_000
CORNERS = ("fl", "fr", "rl", "rr")
COUNT = 1500
# Front corners lighter than the rear ones; the rear ones active (eq 19 needs the damper force).
MASSES = {"fl": 1.0, "fr": 1.0, "rl": 1.25, "rr": 1.25}
MODES = {"fl": "passive", "fr": "passive", "rl": "active", "rr": "active"}


def _corner(c: str) -> CornerParams:
    base = CornerParams()
    return dataclasses.replace(base, sprung_mass=base.sprung_mass * MASSES[c])


def _pipeline(c: str) -> ObserverPipeline:
    return ObserverPipeline(_corner(c), MODES[c], EstimatorParams(), 1000.0, InputLimits(), f"{c}_suspension")


@functools.cache  # at first use, not at import: every xdist worker imports the file
def _series() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Each corner's measured travel [m] and damper force [N] on its own seed."""
    out = {}
    for k, c in enumerate(CORNERS):
        base = Scenario()
        scenario = Scenario(corner=_corner(c), terrain=dataclasses.replace(base.terrain, seed=20 + k),
                            suspension=dataclasses.replace(base.suspension, mode=SuspensionMode.parse(MODES[c])))
        run = drive(scenario, COUNT / 1000.0).trajectory
        travel = TravelSensor(SensorParams(noise_std=5e-5, seed=3 + k)).measure(run.travel)
        out[c] = (travel[:COUNT], run.damper_force[:COUNT])
    return out




def _message(k: int, missing: set[str], nan: set[str], extra: bool, order: np.random.Generator | None
             ) -> tuple[list[str], list[float], list[float]]:
    """Sample k as a vehicle driver publishes it: every present corner's joint, maybe extra joints, in some order."""
    joints = [(f"{c}_suspension", float(_series()[c][0][k]) if c not in nan else math.nan, float(_series()[c][1][k]))
              for c in CORNERS if c not in missing]
    if extra:
        joints += [(f"{c}_wheel", 3.0 * k, -1.0) for c in CORNERS] + [("steering", 0.1, 0.0)]
    if order is not None:
        joints = [joints[i] for i in order.permutation(len(joints))]
    return [j[0] for j in joints], [j[1] for j in joints], [j[2] for j in joints]


def _faults(k: int) -> tuple[set[str], set[str]]:
    """(corners missing from the message, corners whose travel is NaN) at sample k."""
    missing = {"fr"} if 400 <= k < 460 else set()
    nan = {"rl"} if 700 <= k < 703 or 900 <= k < 1000 else set()
    return missing, nan


def _run_vehicle(extra: bool, shuffle: bool) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    vehicle = VehicleObserver(CORNERS, [_pipeline(c) for c in CORNERS])
    rng = np.random.default_rng(5) if shuffle else None
    out = []
    for k in range(COUNT):
        order = rng if rng is not None and k % 100 == 0 else None  # a new order every 100 samples
        if shuffle and order is None:
            order = np.random.default_rng(k // 100)
        names, position, effort = _message(k, *_faults(k), extra, order)
        est = vehicle.step(1000 + k // 1000, (k % 1000) * MS, names, position, effort, now=k / 1000)
        assert est is not None and est.stamp_ns == (1000 + k // 1000) * 10**9 + (k % 1000) * MS
        out.append((est.r_z, est.sigma, est.state))
    return out


@functools.cache
def _run_corners() -> dict[str, list[float | None]]:
    out = {}
    for c in CORNERS:
        pipeline = _pipeline(c)
        values: list[float | None] = []
        for k in range(COUNT):
            missing, nan = _faults(k)
            travel = math.nan if c in nan else float(_series()[c][0][k])
            names = [] if c in missing else [f"{c}_suspension"]
            position = [0.0] if c in missing else [travel]  # a message with no name for this corner
            value = pipeline.step(1000 + k // 1000, (k % 1000) * MS, names or ["other"], position,
                                    [float(_series()[c][1][k])], now=k / 1000)
            values.append(value)
        out[c] = values
    return out




@pytest.mark.parametrize(("extra", "shuffle"), [(False, False), (True, True)], ids=["own-joints", "extra-shuffled"])
def test_every_corner_equals_its_own_observer_through_faults_on_others(extra: bool, shuffle: bool) -> None:
    got = _run_vehicle(extra, shuffle)
    for c_index, c in enumerate(CORNERS):
        for k, (r_z, _sigma, state) in enumerate(got):
            expected = _run_corners()[c][k]
            if expected is None:
                assert not state[c_index] & CornerState.VALID and r_z[c_index] == 0.0, (c, k)
            else:
                assert state[c_index] & CornerState.VALID and r_z[c_index] == expected, (c, k, r_z[c_index], expected)
    published = {c: sum(v is not None for v in _run_corners()[c]) for c in CORNERS}
    assert all(n > COUNT // 2 for n in published.values()), published


def test_a_corners_fault_is_its_own() -> None:
    got = _run_vehicle(False, False)
    states = np.array([s for _, _, s in got])
    fr, rl = CORNERS.index("fr"), CORNERS.index("rl")
    assert (states[400:460, fr] == CornerState.REFUSED).all()  # missing from the message
    assert (states[700:703, rl] == CornerState.REFUSED).all() and (states[900:1000, rl] == CornerState.REFUSED).all()
    # While fr is missing and rl is NaN, fl and rr keep their estimates at every sample.
    for c in ("fl", "rr"):
        i = CORNERS.index(c)
        assert (states[300:1100, i] & CornerState.VALID).all(), c
    # fr settles again after its joint returns; rl's 3-sample gap is bridged, its 100-sample one restarts it.
    assert states[460, fr] & CornerState.SETTLING and (states[700:, fr] & CornerState.VALID).all()
    assert states[703, rl] & CornerState.VALID and states[1000, rl] & CornerState.SETTLING
    vehicle = VehicleObserver(CORNERS, [_pipeline(c) for c in CORNERS])
    vehicle.step(1, 0, ["fl_suspension"], [0.01], [0.0], now=0.0)
    assert vehicle.pipelines[1].health.last_fault is not None
    assert vehicle.pipelines[1].health.last_fault[0] is Fault.WRONG_JOINT


def test_sigma_and_state_bits_follow_the_estimate() -> None:
    got = _run_vehicle(False, False)
    for r_z, sigma, state in got[300:]:
        valid = (state & CornerState.VALID) > 0
        assert ((state & CornerState.HAS_SIGMA) > 0).tolist() == valid.tolist()  # the adaptive estimator's sigma
        assert (sigma[valid] > 0).all() and (sigma[~valid] == 0).all() and np.isfinite(r_z).all()
        assert (((state & CornerState.IN_CONTACT) > 0) == (valid & (r_z > 0))).all()


def test_the_block_path_equals_the_sample_path_per_corner() -> None:
    names = [f"{c}_suspension" for c in CORNERS] + ["steering"]
    position = np.column_stack([_series()[c][0] for c in CORNERS] + [np.zeros(COUNT)])
    effort = np.column_stack([_series()[c][1] for c in CORNERS] + [np.zeros(COUNT)])
    k = np.arange(COUNT)
    sec, nanosec = 1000 + k // 1000, (k % 1000) * MS
    published, r_z, sigma = VehicleObserver(CORNERS, [_pipeline(c) for c in CORNERS]).run_block(
        sec, nanosec, names, position, effort)
    live = VehicleObserver(CORNERS, [_pipeline(c) for c in CORNERS])
    for i in range(COUNT):
        est = live.step(int(sec[i]), int(nanosec[i]), names, position[i].tolist(), effort[i].tolist(), 0.0)
        assert est is not None
        valid = (est.state & CornerState.VALID) > 0
        assert valid.tolist() == published[i].tolist()
        np.testing.assert_allclose(est.r_z[valid], r_z[i][valid], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(est.sigma[valid], sigma[i][valid], rtol=1e-9, atol=1e-9)


def test_a_stamp_no_corner_can_carry_gives_nothing_and_is_counted_by_each() -> None:
    vehicle = VehicleObserver(CORNERS, [_pipeline(c) for c in CORNERS])
    assert vehicle.step(1, 1_000_000_000, [f"{c}_suspension" for c in CORNERS], [0.0] * 4, [0.0] * 4, 0.0) is None
    assert all(p.health.last_fault is not None and p.health.last_fault[0] is Fault.MALFORMED
               for p in vehicle.pipelines)


def test_corners_must_be_distinct_and_read_distinct_joints() -> None:
    with pytest.raises(ValueError, match="repeat"):
        VehicleObserver(("fl", "fl"), [_pipeline("fl"), _pipeline("fr")])
    with pytest.raises(ValueError, match="same joint"):
        VehicleObserver(("fl", "fr"), [_pipeline("fl"), _pipeline("fl")])
