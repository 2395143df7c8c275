"""The observer's pipeline: a bulk run equals feeding the samples one at a time, faults and all.

Also its status and reconfiguration.
"""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rz_model.estimation.input_guard import Fault, InputLimits
from rz_model.estimation.observer import EstimatorParams, NormalReactionObserver
from rz_model.levels import Level
from rz_model.parameters.params import CornerParams, SuspensionMode
from rz_model.physics.drive import drive
from rz_model.physics.scenario import Scenario
from rz_model.physics.sensor import SensorParams, TravelSensor
from rz_model.pipelines.observer_pipeline import Estimates, ObserverPipeline, grid_stamps

pytestmark = pytest.mark.offline

MS = 1_000_000
JOINT = "fl_suspension"
_ACTIVE = Scenario(suspension=dataclasses.replace(Scenario().suspension, mode=SuspensionMode.ACTIVE))
_RUN = drive(_ACTIVE, 3.0).trajectory
TRAVEL = TravelSensor(SensorParams(noise_std=5e-5, seed=3)).measure(_RUN.travel)
FORCE = _RUN.damper_force


def _pipeline(mode: str = "active", estimator: str = "kalman") -> ObserverPipeline:
    return ObserverPipeline(CornerParams(), mode, EstimatorParams(name=estimator), 1000.0, InputLimits(), JOINT)


# One event of a stream: (kind, size). Clean stretches dominate, so the fast path carries most samples.
_events = st.lists(st.one_of(
    st.tuples(st.just("clean"), st.integers(1, 400)),
    st.tuples(st.sampled_from(["nan_travel", "nan_force", "inf_force", "out_of_range", "spike", "jitter",
                               "duplicate", "nanosec", "early"]), st.just(1)),
    st.tuples(st.sampled_from(["gap", "slow", "fast", "backwards", "clock_restart"]), st.integers(1, 40)),
), min_size=1, max_size=25)


def _stream(events: list[tuple[str, int]]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(sec, nanosec, travel, force) of the messages the events describe, on a 1 kHz grid from 1000 s."""
    sec, nanosec, travel, force = [], [], [], []
    stamp, k = 1000 * 1000 * MS, 0

    def emit(at: int, length: float | None = None, f: float | None = None, ns_over: bool = False) -> None:
        nonlocal k
        s, n = divmod(at, 1_000_000_000)
        sec.append(s)
        nanosec.append(n + 1_000_000_000 if ns_over else n)
        travel.append(float(TRAVEL[k % TRAVEL.size]) if length is None else length)
        force.append(float(FORCE[k % FORCE.size]) if f is None else f)
        k += 1

    for kind, size in events:
        step = {"slow": 2 * MS, "fast": MS // 2}.get(kind, MS)
        if kind in ("clean", "slow", "fast"):
            for _ in range(size):
                stamp += step
                emit(stamp)
        elif kind == "gap":
            stamp += (size + 1) * MS
            emit(stamp)
        elif kind in ("backwards", "clock_restart"):
            back = size * MS if kind == "backwards" else 500_000 * MS
            for j in range(12 if kind == "clock_restart" else 1):
                emit(stamp - back + j * MS)
        elif kind == "duplicate":
            emit(stamp)
        elif kind == "jitter":
            stamp += MS
            emit(stamp + 300_000)
        elif kind == "early":
            emit(stamp + 400_000)
        else:
            stamp += MS
            emit(stamp, length={"nan_travel": math.nan, "out_of_range": 0.7, "spike": 0.45}.get(kind),
                 f={"nan_force": math.nan, "inf_force": math.inf}.get(kind), ns_over=kind == "nanosec")
    return (np.array(sec, dtype=np.int64), np.array(nanosec, dtype=np.int64), np.array(travel), np.array(force))


def _one_at_a_time(pipeline: ObserverPipeline, sec: np.ndarray, nanosec: np.ndarray, travel: np.ndarray,
                   force: np.ndarray | None) -> Estimates:
    published, values = [], []
    for i in range(sec.size):
        effort = [] if force is None else [float(force[i])]
        out = pipeline.step(int(sec[i]), int(nanosec[i]), [JOINT], [float(travel[i])], effort, 0.0)
        published.append(out is not None)
        values.append(math.nan if out is None else out)
    return Estimates(np.array(published, dtype=bool), np.array(values))


@settings(max_examples=80, deadline=None)
@given(_events, st.lists(st.integers(0, 4000), max_size=6), st.sampled_from(["active", "passive"]),
       st.sampled_from(["kalman", "kalman_kinematic", "super_twisting"]))
def test_a_bulk_run_equals_the_samples_fed_one_at_a_time(events: list[tuple[str, int]], cuts: list[int], mode: str,
                                                        estimator: str) -> None:
    sec, nanosec, travel, force = _stream(events)
    effort = force[:, None] if mode == "active" else np.zeros((sec.size, 0))  # passive: no F_sd sent
    live = _pipeline(mode, estimator)
    expected = _one_at_a_time(live, sec, nanosec, travel, force if mode == "active" else None)
    bulk = _pipeline(mode, estimator)
    edges = sorted({0, sec.size, *[c for c in cuts if c < sec.size]})  # blocks of any length, as a bag may split
    got = Estimates.concatenate([bulk.run_block(sec[a:b], nanosec[a:b], (JOINT,), travel[a:b, None], effort[a:b])
                                 for a, b in itertools.pairwise(edges)])
    assert np.array_equal(got.published, expected.published)
    # rtol 1e-9, and 1 uN absolute: near 0 N the vectorised rounding (~2e-9 N, found by hypothesis on a
    # kalman_kinematic estimate of -1.43 N) exceeds any relative bound
    assert np.allclose(got.r_z[got.published], expected.r_z[expected.published], rtol=1e-9, atol=1e-6)
    (bulk_level, bulk_text, bulk_values), (live_level, live_text, live_values) = bulk.status(0.0), live.status(0.0)
    assert (bulk_level, bulk_text) == (live_level, live_text) and bulk_values.keys() == live_values.keys()
    for key, value in live_values.items():  # every count and the off-grid stamps exactly; the static load's floats
        assert bulk_values[key] == (value if isinstance(value, int) else pytest.approx(value, rel=1e-9, abs=1e-9)), key
    assert bulk.guard.last_ns == live.guard.last_ns and bulk.settling == live.settling


def test_a_long_clean_drive_takes_the_fast_path_and_settles_once() -> None:
    pipeline = _pipeline()
    out = pipeline.run(grid_stamps(TRAVEL.size, 1000.0), TRAVEL, FORCE)
    settle = pipeline.observer.settle_samples
    assert not out.published[:settle].any() and out.published[settle:].all()
    assert np.isnan(out.r_z[:settle]).all() and np.isfinite(out.r_z[settle:]).all()
    values = pipeline.status(0.0)[2]
    assert values["accepted"] == TRAVEL.size and values["published"] == TRAVEL.size - settle
    assert values["restarts"] == 0


@pytest.mark.parametrize(("names", "effort", "fault"), [(("fr_suspension",), 1, Fault.WRONG_JOINT),
                                                        ((), 1, Fault.NO_JOINT_NAME), ((JOINT,), 0, Fault.NO_EFFORT)])
def test_a_block_without_our_joint_is_refused_whole(names: tuple[str, ...], effort: int, fault: Fault) -> None:
    pipeline = _pipeline()
    sec = np.full(5, 1000)
    nanosec = np.array([1, 2, 1_000_000_000, 4, 5])  # one stamp with nanosec 1e9
    out = pipeline.run_block(sec, nanosec, names, np.zeros((5, 1)), np.zeros((5, effort)))
    assert not out.published.any()
    assert pipeline.health.counts[fault] == 4 and pipeline.health.counts[Fault.MALFORMED] == 1


def test_the_status_is_due_on_a_change_at_most_every_50_ms() -> None:
    pipeline = _pipeline()
    assert not pipeline.status_due(0.0, poll=True)  # still STALE, no fault: nothing new
    pipeline.malformed("garbage", 1.0)
    assert pipeline.status_due(1.0)  # a fault changes the kind of fault: due at once
    assert pipeline.status(1.0)[:2] == (Level.ERROR, "all travel input refused: malformed message: garbage")
    pipeline.step(1, 0, ["fr_suspension"], [0.0], [0.0], 1.01)
    assert not pipeline.status_due(1.01)  # another kind of fault, 10 ms later: held back ...
    assert pipeline.status_due(1.06, poll=True)  # ... until the periodic check after 50 ms
    assert not pipeline.status_due(1.2)  # nothing happened since


def test_the_first_status_is_due_after_the_first_sample() -> None:
    pipeline = _pipeline()
    assert pipeline.step(1000, 0, [JOINT], [0.0], [0.0], 0.0) is None
    assert not pipeline.status_due(0.0)  # accepted and settling: no fault, nothing to look at
    assert pipeline.status_due(0.0, poll=True) and pipeline.status(0.0)[:2] == (
        Level.OK, "estimate settling after a restart")


def test_a_reconfiguration_keeps_the_record_and_the_stamp_checks() -> None:
    old = _pipeline()
    old.run(grid_stamps(300, 1000.0), TRAVEL[:300], FORCE[:300])
    new = _pipeline(estimator="finite_difference")
    new.continue_from(old)
    assert new.health.accepted == 300 and new.settling  # the record goes on; the estimate restarts
    assert new.step(1, 0, [JOINT], [0.0], [0.0], 0.0) is None
    assert new.health.counts[Fault.BACKWARDS_STAMP] == 1  # the stamp before the last is still refused
    faster = ObserverPipeline(CornerParams(), "active", EstimatorParams(), 2000.0, InputLimits(), JOINT)
    faster.continue_from(old)
    assert faster.guard.last_ns is None  # another rate: the stamp grid starts afresh


@pytest.mark.parametrize("at", [10, 300])  # in the start-up transient (the stale states are inf), and settled
def test_a_restart_after_an_overflow_starts_afresh(at: int) -> None:
    """A damper force that is finite but absurd (1e308 N) overflows the adaptive bank; the restart that
    follows must start from the measurement alone, so the estimate of a wheel at rest settles on R_z,s
    again. (Found by the live fuzzing test: a restart's first step read the stale overflowed states,
    and every later estimate came out as 0 N.) The observer pipeline now refuses such a force before
    the estimator sees it (input.force_limit), so the estimator is driven here directly."""
    observer = NormalReactionObserver(CornerParams(), SuspensionMode.ACTIVE, EstimatorParams(), 1000.0)
    static = observer.static_reaction
    for _ in range(at):
        observer.step(0.0, 0.0)
    overflowed = [observer.step(0.0, 1e308 if k == 0 else 0.0).unclipped for k in range(5)]
    assert not all(math.isfinite(v) for v in overflowed), overflowed
    observer.reset()
    after = [observer.step(0.0, 0.0) for _ in range(2000)]
    settled = [e.value for e in after if e.trusted]
    assert len(settled) >= 2000 - observer.settle_samples
    assert all(abs(v - static) < 1.0 for v in settled), settled[:3]


def _at_rest_with_one_force(path: str, force: float, at: int, values: dict[str, float] | None = None,
                            n: int = 2000) -> tuple[ObserverPipeline, list[tuple[int, float]]]:
    """An active corner at rest (L = 0) whose applied F_sd is ``force`` at sample ``at`` only, fed one
    sample at a time as the node does, or as one block as ``rz analyze`` does: (pipeline, published)."""
    pipeline = ObserverPipeline.from_parameters({"suspension.mode": "active", "rate_hz": 1000.0, **(values or {})},
                                                "fl_suspension")
    forces = np.zeros(n)
    forces[at] = force
    stamps = 1_000_000_000_000 + np.arange(n, dtype=np.int64) * 1_000_000
    if path == "step":
        out = [pipeline.step(int(s) // 10**9, int(s) % 10**9, ["fl_suspension"], [0.0], [float(f)], 0.0)
               for s, f in zip(stamps, forces, strict=True)]
        return pipeline, [(k, v) for k, v in enumerate(out) if v is not None]
    block = pipeline.run(stamps, np.zeros(n), forces)
    return pipeline, [(int(k), float(block.r_z[k])) for k in np.flatnonzero(block.published)]


@pytest.mark.parametrize("force", [-1e14, -1.4e6, 1.4e6, 1e14])
@pytest.mark.parametrize("path", ["step", "run"])
def test_a_damper_force_beyond_its_limit_is_refused(force: float, path: str) -> None:
    """|F_sd| above input.force_limit (100) x R_z,s (1.375 MN here) is no actuator's force: the sample is
    refused by name, and the estimate goes on through it (a one-sample dropout, bridged), live or block
    by block."""
    pipeline, published = _at_rest_with_one_force(path, force, 300)
    static = pipeline.observer.static_reaction
    assert pipeline.health.counts[Fault.FORCE_OUT_OF_RANGE] == 1
    assert pipeline.health.counts[Fault.IMPLAUSIBLE_ESTIMATE] == 0
    assert [k for k, _ in published] == [k for k in range(pipeline.observer.settle_samples, 2000) if k != 300]
    assert all(abs(v - static) < 1e-6 * static for _, v in published)


@pytest.mark.parametrize("force", [1e6, 3e6, 1e7, 1.3e7])  # each drives the estimate downwards
@pytest.mark.parametrize("path", ["step", "run"])
def test_an_absurd_estimate_is_judged_before_the_0_n_clamp(force: float, path: str) -> None:
    """With the force limit opened (input.force_limit 1000), an absurd F_sd drives the estimate far outside
    R_z,s +- 10 R_z,s. Downwards, the adaptive estimator's 0 N clamp would make it a believable lift-off,
    so the plausibility check judges the unclamped estimate: within 4 samples it is refused and the
    estimate restarts, and nothing published after that is far from R_z,s (the corner is at rest).
    (In those 4 samples the bank's lift-off hypothesis explains the force best: 1-4 estimates of 0 N.
    Judging the clamped value, 1e7 N published 114 estimates of 0 N and no refusal.)"""
    pipeline, published = _at_rest_with_one_force(path, force, 300, {"input.force_limit": 1000.0})
    static = pipeline.observer.static_reaction
    assert pipeline.health.counts[Fault.IMPLAUSIBLE_ESTIMATE] == 1
    assert {k for k, v in published if v <= 0.0} <= {301, 302, 303, 304}
    after = [v for k, v in published if k > 300 + 4]
    assert all(abs(v - static) < 0.01 * static for v in after), min(after)
    assert len(after) >= 2000 - 305 - 2 * pipeline.observer.settle_samples
