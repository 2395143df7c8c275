"""A wheel in the air has lost traction and steering: in the library's monitor and in ``rz analyze`` alike.

A class H drive (passive, unilateral contact) lifts the wheel off for long stretches.  The
bag is written with the project's BagWriter; ``rz analyze`` (the CLI, a separate process)
reruns the observer and monitor over it.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from cli_here import rz_here

from rz_bag.metadata import TopicInfo
from rz_bag.writer import BagWriter
from rz_cdr.codec import encode_joint_state, encode_wrench_stamped
from rz_model.levels import Level
from rz_model.monitoring.alarms import AlarmParams
from rz_model.parameters.params import CornerParams, TractionParams
from rz_model.physics.coupling import static_normal_reaction
from rz_model.physics.drive import drive
from rz_model.physics.scenario import Scenario
from rz_model.physics.sensor import SensorParams, TravelSensor
from rz_model.physics.terrain import TerrainParams
from rz_model.pipelines.monitor_pipeline import MonitorPipeline

pytestmark = pytest.mark.offline

SECONDS = 8.0
T0_NS = 1_700_000_000 * 1_000_000_000
R_ZS = static_normal_reaction(CornerParams())
SCENARIO = Scenario(terrain=TerrainParams(terrain_class="H", length=200.0))


def _flights(in_contact: np.ndarray, min_samples: int) -> list[tuple[int, int]]:
    edges = np.flatnonzero(np.diff(np.concatenate([[1], in_contact.astype(int), [1]])))
    return [(a, b) for a, b in zip(edges[::2], edges[1::2], strict=True) if b - a >= min_samples]


def test_flight_crosses_the_traction_and_steering_limits_in_the_library() -> None:
    traj = drive(SCENARIO, SECONDS).trajectory
    flying = ~traj.in_contact
    assert flying.mean() > 0.05
    stamps = T0_NS + np.arange(traj.z_s.size) * 1_000_000
    run = MonitorPipeline(SCENARIO, AlarmParams(), SCENARIO.rate_hz).run(stamps, traj.normal_reaction)
    # Both limits scale with the static load in use, which follows the R_z estimates' forgotten mean (rz_model/
    # static_load.py): in flight (R_z = 0) the steering margin is -0.2 of it and the traction margin -0.05 of it.
    static = -run["steering_margin"][flying] / 0.2
    fresh = MonitorPipeline(SCENARIO, AlarmParams(), SCENARIO.rate_hz).static_load
    assert fresh is not None
    _, sigma = fresh.run_force(traj.normal_reaction - R_ZS)  # the 1-sigma the static load claims at each sample
    # No payload: the nominal, to what the estimate itself claims (class H moves the vehicle's vertical momentum
    # by metres per second over a drive of seconds, so the mean of R_z wanders by a few % of R_z,s)
    assert np.all(np.abs(static - R_ZS) <= 3.0 * np.asarray(sigma)[flying])
    assert np.allclose(static, R_ZS, rtol=0.12)  # and never far: the first estimates (1.5 s) err by up to 11 %
    assert np.allclose(run["traction_margin"][flying], -TractionParams().contact_load_fraction * static)
    for a, b in _flights(traj.in_contact, 50):  # a flight long enough to pass the on-delay: ERROR
        for boundary in ("traction", "steering"):
            assert run[f"{boundary}_level"][a + 10:b].min() == Level.ERROR, (boundary, a, b)
    without = MonitorPipeline(SCENARIO, AlarmParams(), SCENARIO.rate_hz)
    without.monitor.table.contact_load = 0.0  # the old definition, for contrast: flight is exactly on the limit
    assert np.all(without.monitor.run(traj.normal_reaction[flying], np.full(flying.sum(), 0.27))
                  ["traction_margin"] == 0.0)


def test_rz_analyze_counts_flight_as_lost_traction(tmp_path: Path) -> None:
    traj = drive(SCENARIO, SECONDS).trajectory
    travel = TravelSensor(SensorParams(noise_std=5e-5, seed=3)).measure(traj.travel).tolist()
    bag = tmp_path / "lift_off"
    with BagWriter(bag) as writer:
        channel = writer.add_topic(TopicInfo("/fl/suspension/travel", "sensor_msgs/msg/JointState"))
        truth = writer.add_topic(TopicInfo("/fl/ground_truth/normal_reaction", "geometry_msgs/msg/WrenchStamped"))
        for k, (value, force) in enumerate(zip(travel, traj.normal_reaction.tolist(), strict=True)):
            sec, nanosec = divmod(T0_NS + k * 1_000_000, 1_000_000_000)
            writer.write(channel, T0_NS + k * 1_000_000, encode_joint_state(sec, nanosec, b"", b"fl_suspension",
                                                                            value, None))
            writer.write(truth, T0_NS + k * 1_000_000 + 1000, encode_wrench_stamped(sec, nanosec, b"fl_contact",
                                                                                   force))
    (bag / "params.yaml").write_text("/**:\n  ros__parameters:\n    terrain:\n      terrain_class: H\n"
                                     "      length: 200.0\n")
    out = tmp_path / "analysis.json"
    done = rz_here("analyze", str(bag), "--json", str(out))
    assert done.returncode == 0, done.stdout + done.stderr
    corner = json.loads(out.read_text())["corners"]["fl"]
    flying = ~traj.in_contact
    flight_s = float(flying.sum()) / SCENARIO.rate_hz
    print(f"in flight {flight_s:.2f} s of {SECONDS:g} s; traction beyond {corner['excursions']['traction']}, "
          f"ERROR samples {corner['alarm_samples']['traction']['ERROR']}; "
          f"detection {corner['detection']['traction']}")
    # the estimate is not the truth (the observer helper's part), so compare loosely: most of the flight
    # is beyond the traction limit and raises ERROR
    assert corner["excursions"]["traction"]["time_s"] >= 0.5 * flight_s
    assert corner["excursions"]["steering"]["time_s"] >= 0.5 * flight_s
    assert corner["alarm_samples"]["traction"]["ERROR"] >= 0.5 * flying.sum()
    assert corner["detection"]["traction"]["true_crossings"] >= len(_flights(traj.in_contact, 50))
