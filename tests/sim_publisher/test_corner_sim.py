"""corner_sim alone: defaults, faster than real time with /clock."""

from __future__ import annotations

import itertools
import subprocess
import sys
import time

import rclpy
from graph_helpers import ros_env
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from rz_ros.qos import CLOCK_QOS


def test_faster_than_real_time_publishes_clock() -> None:
    env = ros_env()
    context = Context()
    rclpy.init(context=context, domain_id=int(env["ROS_DOMAIN_ID"]))
    stamps: list[int] = []
    clock: list[int] = []
    try:
        node = rclpy.create_node("listener", context=context)
        node.create_subscription(JointState, "/fl/suspension/travel",
                                 lambda m: stamps.append(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec),
                                 QoSProfile(depth=10_000))  # deeper than the drive: this listener may lag at 4 kHz
        node.create_subscription(Clock, "/clock", lambda m: clock.append(m.clock.sec * 10**9 + m.clock.nanosec),
                                 CLOCK_QOS)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        sim = subprocess.Popen(
            [sys.executable, "-m", "sim_publisher.corner_sim", "--ros-args", "-r", "__ns:=/fl",
             "-p", "real_time_factor:=4.0", "-p", "publish_clock:=true", "-p", "duration:=4.0",
             "-p", 'wait_for:=["suspension/travel:1"]'], env=env)
        deadline = time.monotonic() + 40.0
        first = None
        while len(stamps) < 4000 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
            if first is None and stamps:
                first = time.monotonic()
        wall = time.monotonic() - first
        assert sim.wait(timeout=20) == 0
    finally:
        rclpy.try_shutdown(context=context)
    assert len(stamps) == 4000
    assert all(b - a == 1_000_000 for a, b in itertools.pairwise(stamps))
    print(f"4 simulated s at real_time_factor 4 in {wall:.2f} s wall")
    # 4 simulated seconds at 4x take about 1 s: faster than real time (4 s) even on a loaded
    # machine, and not faster than twice the factor asks.
    assert 0.5 < wall < 4.0
    assert clock and clock[-1] == stamps[-1] and clock == sorted(clock)
