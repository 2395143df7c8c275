"""corner_sim's plant and travel sensor per corner: a bias, a heavier body and a sensor slower than the plant
on one corner only.

The parameter file has the shape ``rz graph`` writes: a ``/**`` section for every node and a
``/<corner>/corner_sim`` section with that corner's simulator-only overrides. The simulator runs in
lockstep with the test's node as its consumer: nothing it publishes can be lost.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from geometry_msgs.msg import WrenchStamped
from graph_helpers import Peer, rz
from sensor_msgs.msg import JointState

from rz_model.parameters.param_yaml import dump_parameter_yaml
from rz_model.parameters.params import CornerParams
from rz_model.physics.coupling import static_normal_reaction
from rz_model.physics.plant import PlantParams
from rz_ros.qos import SAMPLE_QOS, WINDOW_QOS

pytestmark = pytest.mark.node

BIAS = 0.002
SECONDS = 2.0


def _stamp(msg: JointState) -> int:
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def test_bias_on_one_corner_and_a_500_hz_sensor(tmp_path: Path, peer: Peer) -> None:
    params = tmp_path / "params.yaml"
    params.write_text(dump_parameter_yaml({
        "/**": {"ros__parameters": {"sensor": {"noise_std": 0.0}, "terrain": {"terrain_class": "E"},
                                    "duration": SECONDS, "real_time_factor": 0.0,
                                    "lockstep": {"enabled": True, "consumers": ["/test_peer"]}}},
        "/fr/corner_sim": {"ros__parameters": {"sensor": {"bias": BIAS, "rate_hz": 500.0},
                                               "plant": {"sprung_mass_scale": 1.2}}},
    }), encoding="utf-8")
    for c in ("fl", "fr"):
        peer.keep(f"/{c}/suspension/travel", JointState, SAMPLE_QOS)
        peer.keep(f"/{c}/ground_truth/state", JointState, WINDOW_QOS)
        peer.keep(f"/{c}/ground_truth/normal_reaction", WrenchStamped, SAMPLE_QOS)
    peer.follow(["/clock"])
    sim = subprocess.Popen(
        [sys.executable, "-m", "sim_publisher.corner_sim", "--corners", "fl,fr", "--ros-args",
         "--params-file", str(params), "-p", 'wait_for:=["suspension/travel:1", "ground_truth/state:1"]'],
        env=peer.env)
    peer.spin_until(lambda: sim.poll() is not None, 60.0)
    assert sim.wait(timeout=30) == 0
    travel = {c: {_stamp(m): m.position[0] for m in peer.messages(f"/{c}/suspension/travel")} for c in ("fl", "fr")}
    # L = z_s - z_u in paper coordinates = unsprung height - sprung height (z up)
    truth = {c: {_stamp(m): m.position[1] - m.position[0] for m in peer.messages(f"/{c}/ground_truth/state")}
             for c in ("fl", "fr")}
    reaction = {c: [m.wrench.force.z for m in peer.messages(f"/{c}/ground_truth/normal_reaction")]
                for c in ("fl", "fr")}
    assert len(travel["fl"]) == 2000
    assert len(travel["fr"]) == 1000  # 500 Hz for 2 s
    fl, fr = sorted(travel["fl"]), sorted(travel["fr"])
    assert set(np.diff(fl)) == {1_000_000} and set(np.diff(fr)) == {2_000_000}  # the sensor's own sample times
    # fr's 20 % more body shows as compression beyond the nominal-load zero (plant.travel_zero), plus its bias
    payload = PlantParams(sprung_mass_scale=1.2).travel_offset(CornerParams())
    assert payload == pytest.approx(0.2 * 1221.7 * 9.81 / 200e3)
    for corner, expected in (("fl", 0.0), ("fr", BIAS + payload)):
        common = sorted(set(travel[corner]) & set(truth[corner]))
        assert len(common) >= 150
        offset = np.array([travel[corner][t] - truth[corner][t] for t in common])
        assert np.allclose(offset, expected, rtol=0, atol=1e-12), (corner, offset[:5])
    # the heavier body is the fr simulator's alone: its true static load is (1.2 m_s + m_u) g
    heavier = static_normal_reaction(PlantParams(sprung_mass_scale=1.2).true_corner(CornerParams()))
    for corner, static in (("fl", static_normal_reaction(CornerParams())), ("fr", heavier)):
        assert len(reaction[corner]) == 2000
        assert abs(np.mean(reaction[corner]) - static) < 0.03 * static, corner


def test_rz_graph_refuses_a_per_corner_key_the_observer_reads(tmp_path: Path) -> None:
    params = tmp_path / "params.yaml"
    params.write_text("/**:\n  ros__parameters: {}\n/fl/corner_sim:\n  ros__parameters:\n"
                      "    corner: {sprung_mass: 1300.0}\n", encoding="utf-8")
    done = rz("graph", "--duration", "1", "--bag", str(tmp_path / "bag"), "--params", str(params))
    assert done.returncode != 0
    assert "/fl/corner_sim: corner.sprung_mass must be a simulator-only parameter: sensor.*, plant.*" in done.stderr
