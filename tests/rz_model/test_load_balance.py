"""The load-balance check: a simulated 4-corner drive stays OK, a biased travel sensor is named, grade and load
transfer are known terms, silent corners are reported."""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest

from rz_model.config import scenario_to_parameters
from rz_model.errors import ParameterError
from rz_model.estimation.input_guard import InputLimits
from rz_model.estimation.observer import EstimatorParams
from rz_model.levels import Level
from rz_model.monitoring.load_balance import CORNERS, BalanceParams, LoadBalance, expected_shares, geometry_from_static
from rz_model.parameters.params import TractionParams
from rz_model.physics.scenario import Scenario, corner_scenario, terrain_for
from rz_model.physics.sensor import SensorParams, TravelSensor
from rz_model.physics.stream import CornerStream
from rz_model.pipelines.observer_pipeline import ObserverPipeline, grid_stamps

pytestmark = pytest.mark.offline

RATE = 1000.0
MASS = 4 * (1221.7 + 180.0)
G = 9.81


def _drive(seconds: float, bias: dict[str, float] | None = None, terrain_class: str = "E",
           seed: int = 0) -> tuple[np.ndarray, list[np.ndarray]]:
    """Stamps [ns] and each corner's estimated R_z [N]: the corner model over its track, the travel sensor (plus
    ``bias`` [m]) and the observer, as the graph runs them."""
    base = Scenario()
    base = dataclasses.replace(base, terrain=dataclasses.replace(base.terrain, terrain_class=terrain_class,
                                                                 seed=seed))
    n = round(seconds * base.rate_hz)
    stamps = grid_stamps(n, base.rate_hz)
    out = []
    for c in CORNERS:
        scenario, offset = corner_scenario(base, c, 3.0)
        trajectory = CornerStream(scenario, terrain_for(scenario), offset=offset).next_block(n).trajectory
        travel = TravelSensor(SensorParams(seed=1)).measure(trajectory.z_s - trajectory.z_u)
        observer = ObserverPipeline(scenario.corner, scenario.suspension.mode, EstimatorParams(), scenario.rate_hz,
                                    InputLimits(), f"{c}_suspension")
        out.append(observer.run(stamps, travel + (bias or {}).get(c, 0.0)).r_z)
    return stamps, out


def _feed(check: LoadBalance, stamps: np.ndarray, r_z: list[np.ndarray], t0: float = 0.0) -> list[tuple[float, Level]]:
    """Feed every sample at ``now`` = its stamp time; return (time, level) at each change."""
    changes: list[tuple[float, Level]] = []
    for k, stamp in enumerate(stamps.tolist()):
        now = t0 + k / RATE
        for i in range(len(CORNERS)):
            value = float(r_z[i][k])
            if math.isfinite(value) and check.step(i, stamp, value, now):
                changes.append((now, check.report(now)[0]))
    return changes


def _constant(values: list[float], seconds: float, noise: float = 50.0) -> tuple[np.ndarray, list[np.ndarray]]:
    n = round(seconds * RATE)
    rng = np.random.default_rng(7)
    return grid_stamps(n, RATE), [v + rng.normal(0.0, noise, n) for v in values]


def _check(**values: float | str) -> LoadBalance:
    return LoadBalance.from_parameters({**scenario_to_parameters(Scenario()), **values})


def test_a_correct_drive_stays_ok() -> None:
    stamps, r_z = _drive(14.0)
    check = _check()
    changes = _feed(check, stamps, r_z)
    assert changes == []  # never left OK
    level, message, values = check.report(14.0)
    assert level is Level.OK and message.startswith("load balance ok")
    worst = max(abs(values[f"{c}_deviation [N]"]) for c in CORNERS)
    assert worst < check.params.warn_sigmas * check.sigma
    assert values["weight [N]"] == pytest.approx(MASS * G)


def test_a_biased_travel_sensor_is_named() -> None:
    stamps, r_z = _drive(8.0, bias={"rr": 0.002})
    check = _check()
    changes = _feed(check, stamps, r_z)
    assert changes and changes[0][1] is Level.ERROR
    assert changes[0][0] <= check.params.window + 0.5  # as soon as the window is full
    level, message, values = check.report(8.0)
    assert level is Level.ERROR
    assert message.startswith("rr reads +") and "rr's travel sensor" in message
    # eq 15: a bias b in L reads (1 + m_u/m_s) K_s b more, 459 N for 2 mm
    expected = (1.0 + 180.0 / 1221.7) * 200e3 * 0.002
    assert values["rr_deviation [N]"] == pytest.approx(expected, rel=0.3)
    assert values["sum_residual [N]"] == pytest.approx(expected, rel=0.35)
    assert max(abs(values[f"{c}_deviation [N]"]) for c in ("fl", "fr", "rl")) < 150.0


def test_a_negative_bias_reads_below() -> None:
    stamps, r_z = _drive(6.0, bias={"fl": -0.002})
    check = _check()
    _feed(check, stamps, r_z)
    level, message, _ = check.report(6.0)
    assert level is Level.ERROR and message.startswith("fl reads -") and "below its share" in message


def test_the_grade_is_a_known_term() -> None:
    grade = 0.3
    stamps, r_z = _constant([MASS * G * math.cos(grade) / 4] * 4, 6.0)
    on_grade = _check(**{"traction.grade": grade})
    assert _feed(on_grade, stamps, r_z) == []
    assert on_grade.report(6.0)[0] is Level.OK
    assert on_grade.weight == pytest.approx(MASS * G * math.cos(grade))
    flat = _check()  # the same loads judged as if on flat ground: every corner is light
    _feed(flat, stamps, r_z)
    level, message, values = flat.report(6.0)
    assert level is Level.ERROR and message.startswith("every corner reads below its share")
    assert values["sum_residual [N]"] == pytest.approx(-MASS * G * (1 - math.cos(grade)), rel=0.02)


def test_load_transfer_moves_load_without_changing_the_sum() -> None:
    a, h, wheelbase = 3.0, 0.9, 3.0
    transfer = MASS * a * h / wheelbase / 2  # per corner, front to rear
    share = MASS * G / 4
    stamps, r_z = _constant([share - transfer, share - transfer, share + transfer, share + transfer], 6.0)
    known = _check(**{"traction.longitudinal_acceleration": a, "balance.cg_height": h})
    assert _feed(known, stamps, r_z) == []
    unknown = _check(**{"traction.longitudinal_acceleration": a})  # no cg height: the transfer is not known
    _feed(unknown, stamps, r_z)
    level, message, values = unknown.report(6.0)
    assert level is Level.WARN  # load moved, the sum balances: not a wrong reading
    assert abs(values["sum_residual [N]"]) < 100.0
    found = re.match(r"(fl|fr|rl|rr) reads ([+-]\d+) N", message)
    assert found is not None
    assert abs(int(found[2])) == pytest.approx(transfer, abs=30.0)
    assert (found[1][0] == "r") == (int(found[2]) > 0)  # the rear reads more, the front less
    assert "the sum balances" in message and "load moved between corners" in message


def test_corners_of_their_own_masses_get_their_own_shares() -> None:
    static = [(m_s + 45.0) * G for m_s in (520.0, 520.0, 380.0, 380.0)]  # a heavy front axle
    geometry = geometry_from_static(static, G)
    assert geometry["balance.vehicle_mass"] == pytest.approx(2 * 565.0 + 2 * 425.0)
    assert geometry["balance.front_fraction"] == pytest.approx(565.0 / 990.0)
    assert geometry["balance.left_fraction"] == pytest.approx(0.5)
    params = BalanceParams(**{k.split(".")[1]: v for k, v in geometry.items()})
    assert expected_shares(geometry["balance.vehicle_mass"], G, TractionParams(), params) == pytest.approx(static)


def test_silent_corners_then_input_back() -> None:
    share = MASS * G / 4
    stamps, r_z = _constant([share] * 4, 5.0)
    check = _check()
    _feed(check, stamps, r_z)
    assert check.report(5.0)[0] is Level.OK
    later = _constant([share] * 4, 1.5)
    for k in range(later[0].size):  # rr falls silent
        for i in range(3):
            check.step(i, int(stamps[-1]) + 1_000_000 * (k + 1), float(later[1][i][k]), 5.0 + k / RATE)
    assert check.check_stale(6.5)
    level, message, _ = check.report(6.5)
    assert level is Level.ERROR and message.startswith("no normal_reaction from rr for 1.5")
    assert check.check_stale(8.0)  # now all are silent
    assert check.report(8.0)[0] is Level.STALE
    assert check.report(8.0)[1].startswith("no normal_reaction input for ")
    assert not check.check_stale(8.1)
    assert check.step(0, int(stamps[-1]) + 3_000_000_000, share, 8.2)  # back: publish at once
    assert check.report(8.2)[0] is Level.ERROR  # three corners still silent
    for i in range(1, 4):
        check.step(i, int(stamps[-1]) + 3_000_000_000, share, 8.2)
    assert check.report(8.2)[0] is Level.OK


def test_a_corner_never_heard_counts_from_the_first_input() -> None:
    check = _check()
    assert check.check_stale(5.0)
    assert check.report(5.0)[0] is Level.STALE  # nothing yet: STALE, not ERROR
    for t in (5.0, 6.0, 6.5):
        for i in range(3):
            check.step(i, round(t * 1e9), 13750.0, t)
    assert check.report(5.5)[0] is Level.OK  # rr has had 0.5 s since the drive began
    assert check.report(6.5)[0] is Level.ERROR
    assert check.report(6.5)[1].startswith("no normal_reaction from rr for 1.50 s")


def test_samples_held_up_in_transport_land_in_their_bins() -> None:
    share = MASS * G / 4
    stamps, r_z = _constant([share] * 4, 6.0)
    check = _check(**{"balance.reaction_sigma": 1.0})
    for k, stamp in enumerate(stamps.tolist()):  # rr arrives in 0.5 s bursts; the others at once
        for i in range(3):
            check.step(i, stamp, float(r_z[i][k]), k / RATE)
        if k % 500 == 499:
            for j in range(k - 499, k + 1):
                check.step(3, int(stamps[j]), float(r_z[3][j]), k / RATE)
    level, message, values = check.report(6.0)
    assert level is Level.OK and message.startswith("load balance ok")
    assert abs(values["rr_deviation [N]"]) < 10.0


def test_no_input_at_all_is_stale() -> None:
    check = _check()
    assert check.report(0.1)[0] is Level.OK  # not yet late
    assert not check.check_stale(0.9)
    assert check.check_stale(1.1)
    assert check.report(1.1)[0] is Level.STALE


def test_thresholds_are_checked() -> None:
    with pytest.raises(ParameterError, match=r"balance.error_sigmas must be >= balance.warn_sigmas"):
        BalanceParams(warn_sigmas=5.0, error_sigmas=4.0)
    with pytest.raises(ParameterError, match=r"balance.window must be in \[0.5, 600\]"):
        BalanceParams(window=0.1)


def test_sigma_from_the_observer_and_the_window() -> None:
    check = _check(**{"balance.motion_allowance": 0.0})
    # the default kalman's 192 N, averaged by a 4 s Hann window with a 5 ms correlation time
    assert check.sigma == pytest.approx(192.3 * math.sqrt(3 * 0.005 / 4.0), rel=0.01)
    assert _check(**{"balance.reaction_sigma": 100.0, "balance.motion_allowance": 0.0}).sigma == pytest.approx(
        100.0 * math.sqrt(3 * 0.005 / 4.0))


def test_the_end_of_a_drive_is_stale_not_a_fault() -> None:
    share = MASS * G / 4
    stamps, r_z = _constant([share] * 4, 5.0)
    check = _check()
    _feed(check, stamps, r_z)
    for i in range(3):  # rr stopped at 5.0 s, the others 50 ms later
        check.step(i, int(stamps[-1]) + 50_000_000, share, 5.05)
    levels = set()
    for k in range(1, 60):
        now = 5.0 + 0.05 * k
        check.check_stale(now)
        levels.add(check.report(now)[0])
    assert levels == {Level.OK, Level.STALE}


def test_a_gap_in_a_corner_holds_the_verdict_until_it_has_left_the_window() -> None:
    stamps, r_z = _drive(14.0, bias={"rr": 0.002})
    r_z[0][6000:6300] = np.nan  # fl: a 0.3 s dropout at 6 s
    check = _check()
    judged: list[float] = []  # when a new verdict came out
    last = None
    for k, stamp in enumerate(stamps.tolist()):
        for i in range(len(CORNERS)):
            value = float(r_z[i][k])
            if math.isfinite(value):
                check.step(i, stamp, value, k / RATE)
        if check.verdict is not None and check.verdict is not last:
            judged.append(k / RATE)
        last = check.verdict
    gap = [t for t in judged if 6.0 <= t < 10.3]  # windows that hold part of the gap are not judged
    assert gap == [] or max(gap) < 6.06
    assert max(judged) > 13.9  # judged again once the gap has left the window
    level, message, _ = check.report(14.0)
    assert level is Level.ERROR and message.startswith("rr reads +")  # held through the gap, named after it
