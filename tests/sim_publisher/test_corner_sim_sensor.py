"""corner_sim's plant and travel sensor per corner: a bias, a heavier body and a sensor slower than the plant
on one corner only.

The parameter file has the shape ``rz graph`` writes: a ``/**`` section for every node and a
``/<corner>/corner_sim`` section with that corner's simulator-only overrides.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import rclpy
from geometry_msgs.msg import WrenchStamped
from graph_helpers import ros_env, rz
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState

from rz_model.coupling import static_normal_reaction
from rz_model.param_yaml import dump_parameter_yaml
from rz_model.params import CornerParams
from rz_model.plant import PlantParams

BIAS = 0.002
SECONDS = 2.0


def _stamp(msg: JointState) -> int:
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def test_bias_on_one_corner_and_a_500_hz_sensor(tmp_path: Path) -> None:
    params = tmp_path / "params.yaml"
    params.write_text(dump_parameter_yaml({
        "/**": {"ros__parameters": {"sensor": {"noise_std": 0.0}, "terrain": {"terrain_class": "E"},
                                    "duration": SECONDS, "real_time_factor": 1.0}},
        "/fr/corner_sim": {"ros__parameters": {"sensor": {"bias": BIAS, "rate_hz": 500.0},
                                               "plant": {"sprung_mass_scale": 1.2}}},
    }), encoding="utf-8")
    env = ros_env()
    context = Context()
    rclpy.init(context=context, domain_id=int(env["ROS_DOMAIN_ID"]))
    travel: dict[str, dict[int, float]] = {"fl": {}, "fr": {}}
    truth: dict[str, dict[int, float]] = {"fl": {}, "fr": {}}
    reaction: dict[str, list[float]] = {"fl": [], "fr": []}
    try:
        node = rclpy.create_node("listener", context=context)
        for c in ("fl", "fr"):
            node.create_subscription(JointState, f"/{c}/suspension/travel",
                                     lambda m, c=c: travel[c].__setitem__(_stamp(m), m.position[0]),
                                     QoSProfile(depth=10_000))
            # L = z_s - z_u in paper coordinates = unsprung height - sprung height (z up)
            node.create_subscription(JointState, f"/{c}/ground_truth/state",
                                     lambda m, c=c: truth[c].__setitem__(_stamp(m), m.position[1] - m.position[0]),
                                     QoSProfile(depth=1000))
            node.create_subscription(WrenchStamped, f"/{c}/ground_truth/normal_reaction",
                                     lambda m, c=c: reaction[c].append(m.wrench.force.z), QoSProfile(depth=10_000))
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        sim = subprocess.Popen(
            [sys.executable, "-m", "sim_publisher.corner_sim", "--corners", "fl,fr", "--ros-args",
             "--params-file", str(params), "-p",
             'wait_for:=["suspension/travel:1", "ground_truth/state:1"]'], env=env)
        deadline = time.monotonic() + 60.0
        while (len(travel["fl"]) < 2000 or len(travel["fr"]) < 1000 or len(truth["fr"]) < 200
               or min(len(r) for r in reaction.values()) < 2000) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
        assert sim.wait(timeout=30) == 0
    finally:
        rclpy.try_shutdown(context=context)
    assert len(travel["fl"]) == 2000
    assert len(travel["fr"]) == 1000  # 500 Hz for 2 s
    fl, fr = sorted(travel["fl"]), sorted(travel["fr"])
    assert set(np.diff(fl)) == {1_000_000} and set(np.diff(fr)) == {2_000_000}  # the sensor's own sample times
    for corner, expected in (("fl", 0.0), ("fr", BIAS)):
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
