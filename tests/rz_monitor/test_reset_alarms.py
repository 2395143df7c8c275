"""alarm.latch on the live monitor: a bearing ERROR stays after R_z returns, until ~/reset_alarms is called."""

from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Callable

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from graph_helpers import ros_env
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from std_srvs.srv import Trigger

from rz_ros.qos import DIAGNOSTICS_QOS, SAMPLE_QOS

BEARING = "monitor: bearing capacity"


def test_a_latched_error_holds_until_the_reset_service() -> None:
    env = ros_env()
    monitor = subprocess.Popen(
        [sys.executable, "-m", "rz_monitor.monitor_node", "--ros-args", "-r", "__ns:=/fl",
         "-p", "alarm.latch:=true", "-p", "alarm.clear_hold:=0.05", "-p", "alarm.min_on_time:=0.0",
         "-p", "alarm.stale_timeout:=5.0", "-p", "diagnostic_updater.period:=0.1"], env=env)
    context = Context()
    rclpy.init(context=context, domain_id=int(env["ROS_DOMAIN_ID"]))
    levels: list[int] = []
    try:
        node = rclpy.create_node("latch_consumer", context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)

        def on_status(msg: DiagnosticArray) -> None:
            for s in msg.status:
                if s.hardware_id == "fl" and s.name == BEARING:
                    levels.append(s.level[0])

        node.create_subscription(DiagnosticArray, "/diagnostics", on_status, DIAGNOSTICS_QOS)
        reaction = node.create_publisher(WrenchStamped, "/fl/normal_reaction", SAMPLE_QOS)
        reset = node.create_client(Trigger, "/fl/monitor/reset_alarms")
        msg = WrenchStamped()
        k = 0

        def spin_until(done: Callable[[], bool], seconds: float) -> None:
            deadline = time.monotonic() + seconds
            while not done() and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.02)

        def feed(value: float, seconds: float) -> None:
            nonlocal k
            start = time.monotonic()
            for i in range(int(seconds * 1000)):
                msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * 1_000_000, 1_000_000_000)
                msg.wrench.force.z = value
                reaction.publish(msg)
                k += 1
                while time.monotonic() - start < (i + 1) / 1000.0:
                    executor.spin_once(timeout_sec=0.0005)

        spin_until(lambda: reaction.get_subscription_count() >= 1 and reset.service_is_ready(), 30.0)
        assert reaction.get_subscription_count() >= 1 and reset.service_is_ready(), "monitor did not come up"
        feed(13751.0, 0.3)
        feed(19000.0, 0.2)  # over W_s: ERROR
        feed(13751.0, 1.0)  # back to nominal: the latch holds
        spin_until(lambda: False, 0.5)
        assert 2 in levels, levels
        assert levels[-1] == 2, f"latched ERROR cleared without a reset: {levels}"
        future = reset.call_async(Trigger.Request())
        spin_until(future.done, 20.0)
        response = future.result()
        assert response is not None and response.success and response.message.startswith("released 1 ")
        feed(13751.0, 0.3)  # the condition has cleared: ERROR goes at the next sample
        spin_until(lambda: bool(levels) and levels[-1] == 0, 10.0)
        assert levels[-1] == 0, levels
    finally:
        monitor.terminate()
        monitor.wait(timeout=20)
        rclpy.try_shutdown(context=context)
