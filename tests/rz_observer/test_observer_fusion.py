"""The observer node fusing corner_sim's unsprung accelerometer, live; and falling back when it is missing."""

from __future__ import annotations

import math
import subprocess
import sys
import time

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from graph_helpers import ros_env
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile

from rz_model.coupling import static_normal_reaction
from rz_model.params import CornerParams
from rz_ros.qos import DIAGNOSTICS_QOS

R_ZS = static_normal_reaction(CornerParams())
STATUS = "observer: accelerometer input"
SECONDS = 8.0


def _drive(accelerometer: bool) -> tuple[dict[int, float], dict[int, float], list[tuple[int, str, dict[str, str]]]]:
    """corner_sim (class D, passive, real time) and an observer with fusion.enabled; what came out."""
    env = ros_env()
    context = Context()
    rclpy.init(context=context, domain_id=int(env["ROS_DOMAIN_ID"]))
    estimates: dict[int, float] = {}
    truth: dict[int, float] = {}
    statuses: list[tuple[int, str, dict[str, str]]] = []

    def stamp(msg: WrenchStamped) -> int:
        return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec

    def on_status(msg: DiagnosticArray) -> None:
        statuses.extend((s.level[0], s.message, {kv.key: kv.value for kv in s.values})
                        for s in msg.status if s.name == STATUS and s.hardware_id == "fl")

    procs: list[subprocess.Popen[bytes]] = []
    try:
        node = rclpy.create_node("fusion_listener", context=context)
        deep = QoSProfile(depth=20_000)
        node.create_subscription(WrenchStamped, "/fl/normal_reaction",
                                 lambda m: estimates.__setitem__(stamp(m), m.wrench.force.z), deep)
        node.create_subscription(WrenchStamped, "/fl/ground_truth/normal_reaction",
                                 lambda m: truth.__setitem__(stamp(m), m.wrench.force.z), deep)
        node.create_subscription(DiagnosticArray, "/diagnostics", on_status, DIAGNOSTICS_QOS)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "rz_observer.observer_node", "--ros-args", "-r", "__ns:=/fl",
             "-p", "fusion.enabled:=true", "-p", "diagnostic_updater.period:=0.2"], env=env))
        wait = ['"suspension/travel:1"', '"normal_reaction:1"'] + (['"unsprung/imu:1"'] if accelerometer else [])
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "sim_publisher.corner_sim", "--ros-args", "-r", "__ns:=/fl",
             "-p", "terrain.terrain_class:=D", "-p", f"duration:={SECONDS}", "-p", "real_time_factor:=1.0",
             "-p", f"accelerometer.enabled:={'true' if accelerometer else 'false'}",
             "-p", f"wait_for:=[{', '.join(wait)}]"], env=env))
        deadline = time.monotonic() + 90.0
        while len(truth) < SECONDS * 1000 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
        end = time.monotonic() + 2.0  # the observer's last estimates and a status or two
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
        assert procs[1].wait(timeout=30) == 0
        assert procs[0].poll() is None  # the observer is still running
    finally:
        for p in procs:
            if p.poll() is None:
                p.terminate()
                p.wait(timeout=20)
        rclpy.try_shutdown(context=context)
    return estimates, truth, statuses


def _rms_after(estimates: dict[int, float], truth: dict[int, float], skip_s: float) -> tuple[float, int]:
    start = min(truth) + round(skip_s * 1e9)
    common = sorted(s for s in estimates if s in truth and s >= start)
    err = np.array([estimates[s] - truth[s] for s in common])
    return float(np.sqrt(np.mean(err**2))), len(common)


@pytest.mark.xdist_group("graph")
def test_live_fused_estimate() -> None:
    estimates, truth, statuses = _drive(accelerometer=True)
    assert all(math.isfinite(v) for v in estimates.values())
    rms, count = _rms_after(estimates, truth, 3.0)  # the bias is learnt in the first 1.5 s
    print(f"live fused R_z RMS {rms:.1f} N = {100 * rms / R_ZS:.3f} % of R_z,s over {count} samples")
    assert count >= 4000
    assert rms < 0.005 * R_ZS  # fused: about 0.1 % of R_z,s; the travel alone gives about 1.3 %
    print("last status", statuses[-1])
    assert any(level == 0 and message == "fusing the accelerometer" for level, message, _ in statuses)


@pytest.mark.xdist_group("graph")
def test_without_the_accelerometer_the_travel_alone_and_a_warning() -> None:
    estimates, truth, statuses = _drive(accelerometer=False)
    assert all(math.isfinite(v) for v in estimates.values())
    rms, count = _rms_after(estimates, truth, 1.0)
    print(f"live travel-alone R_z RMS {rms:.1f} N = {100 * rms / R_ZS:.3f} % of R_z,s over {count} samples")
    assert count >= 5000  # still estimating, every sample
    assert rms < 0.04 * R_ZS
    assert any(level == 1 and "estimating from the travel alone" in message for level, message, _ in statuses)
