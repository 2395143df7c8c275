"""Alarm correctness: a scripted R_z crosses each boundary; a /diagnostics consumer sees the right transitions."""

from __future__ import annotations

import subprocess
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from graph_helpers import ros_env
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from rz_model.alarms import AlarmParams
from rz_model.boundaries import BoundaryTable
from rz_model.monitor import MarginMonitor
from rz_model.monitor_pipeline import reaction_sigma
from rz_model.params import CornerParams, SoilParams, TireParams, TractionParams
from rz_model.scenario import Scenario
from rz_ros.qos import DIAGNOSTICS_QOS, SAMPLE_QOS, WINDOW_QOS

# (R_z [N], mu_px, seconds): nominal, near and over W_s, traction lost on low friction,
# near and under the steering limit, back to nominal.
SCRIPT = [(13751.0, 0.27, 0.3), (16600.0, 0.27, 0.3), (19000.0, 0.27, 0.3), (13751.0, 0.27, 0.3),
          (13751.0, 0.03, 0.3), (13751.0, 0.27, 0.3), (3100.0, 0.27, 0.3), (2000.0, 0.27, 0.3),
          (13751.0, 0.27, 0.3)]
TASKS = {"monitor: bearing capacity": 0, "monitor: traction": 1, "monitor: steering": 2}
# STALE only when input stops, not in a delivery stall of this loaded test process (the 0.2 s
# default is exercised by test_monitor_stale.py); the transitions are the subject here.
STALE_TIMEOUT = 2.0
# Short delays, and no look-ahead: the script's steps are unphysical (a 5 kN step in 1 ms predicts a crossing of
# every boundary); the predictive WARN and the default delays are tested in tests/rz_model/test_alarm_policy.py.


class VehicleStack:
    """Consumes /diagnostics the way a vehicle stack would: level changes per (name, hardware_id)."""

    def __init__(self, node: rclpy.node.Node, hardware_id: str) -> None:
        self.hardware_id = hardware_id
        self.levels: dict[str, list[int]] = {name: [] for name in TASKS}
        self.messages: dict[str, list[str]] = {name: [] for name in TASKS}
        node.create_subscription(DiagnosticArray, "/diagnostics", self._on, DIAGNOSTICS_QOS)

    def _on(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.hardware_id != self.hardware_id or status.name not in self.levels:
                continue
            level = status.level[0]  # a one-byte bytes value in rclpy
            seen = self.levels[status.name]
            if not seen or seen[-1] != level:
                seen.append(level)
                self.messages[status.name].append(status.message)


def _expected() -> dict[str, list[int]]:
    table = BoundaryTable(CornerParams(), TireParams(), SoilParams(), TractionParams())
    r_z, mu = [], []
    for value, friction, seconds in SCRIPT:
        n = int(seconds * 1000)
        r_z += [value] * n
        mu += [friction] * n
    params = AlarmParams(clear_hold=0.05, min_on_time=0.05, lead_time=0.0)
    run = MarginMonitor(table, params, 1000.0, reaction_sigma(Scenario(), params)).run(r_z, mu)
    out = {}
    for name, i in TASKS.items():
        levels = run[("bearing", "traction", "steering")[i] + "_level"].tolist()
        out[name] = [3] + [lv for k, lv in enumerate(levels) if k == 0 or lv != levels[k - 1]] + [3]
    return out


def test_scripted_crossings_give_the_expected_transitions() -> None:
    env = ros_env()
    monitor = subprocess.Popen(
        [sys.executable, "-m", "rz_monitor.monitor_node", "--ros-args", "-r", "__ns:=/fl",
         "-p", "alarm.clear_hold:=0.05", "-p", "alarm.min_on_time:=0.05", "-p", "alarm.lead_time:=0.0",
         "-p", f"alarm.stale_timeout:={STALE_TIMEOUT}",
         "-p", "diagnostic_updater.period:=0.2"], env=env)
    context = Context()
    rclpy.init(context=context, domain_id=int(env["ROS_DOMAIN_ID"]))
    try:
        node = rclpy.create_node("scripted_vehicle", context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        stack = VehicleStack(node, "fl")
        reaction = node.create_publisher(WrenchStamped, "/fl/normal_reaction", SAMPLE_QOS)
        friction = node.create_publisher(Vector3Stamped, "/fl/peak_friction", WINDOW_QOS)
        deadline = time.monotonic() + 20.0
        while (reaction.get_subscription_count() < 1 or friction.get_subscription_count() < 1
               or not any(stack.levels.values())) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        assert reaction.get_subscription_count() >= 1, "monitor did not subscribe"
        msg, mu_msg = WrenchStamped(), Vector3Stamped()
        k = 0
        start = time.monotonic()
        for value, mu, seconds in SCRIPT:
            for _ in range(int(seconds * 1000)):
                msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * 1_000_000, 1_000_000_000)
                if k % 10 == 0:
                    mu_msg.header.stamp = msg.header.stamp
                    mu_msg.vector.x = mu_msg.vector.y = mu_msg.vector.z = mu
                    friction.publish(mu_msg)
                msg.wrench.force.z = value
                reaction.publish(msg)
                k += 1
                while time.monotonic() - start < k / 1000.0:
                    executor.spin_once(timeout_sec=0.0005)
        end = time.monotonic() + 30.0  # input stops: every task goes STALE
        while time.monotonic() < end and not all(seen and seen[-1] == 3 for seen in stack.levels.values()):
            executor.spin_once(timeout_sec=0.05)
    finally:
        monitor.terminate()
        monitor.wait(timeout=20)
        rclpy.try_shutdown(context=context)
    expected = _expected()
    assert stack.levels == expected
    assert expected["monitor: bearing capacity"][1:5] == [0, 1, 2, 0]
    assert 2 in expected["monitor: traction"] and expected["monitor: steering"][1:5] == [0, 1, 2, 0]
    assert any(m.startswith("bearing capacity exceeded") for m in stack.messages["monitor: bearing capacity"])
    # the traction status names where mu_px comes from: here the peak_friction topic
    assert "traction lost: R_z below R_z^min; mu_px from the peak_friction topic" in stack.messages["monitor: traction"]
    assert any(m.startswith("no normal_reaction input") for m in stack.messages["monitor: steering"])
