"""The load_balance node against stand-in observers: a corner reading 1 kN high is named, a silent one is ERROR.

The stand-in publishes each corner's ``normal_reaction`` from this process (rclpy's own messages).
"""

from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Callable

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from graph_helpers import ros_env
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from rz_ros.qos import DIAGNOSTICS_QOS, SAMPLE_QOS

NAME = "vehicle: load balance"
SHARE = (1221.7 + 180.0) * 9.81
RATE = 200.0  # the check bins by stamp, whatever the rate


def test_a_high_corner_is_named_and_a_silent_one_is_an_error() -> None:
    env = ros_env()
    node_process = subprocess.Popen([sys.executable, "-m", "rz_monitor.load_balance_node", "--ros-args",
                                     "-p", "balance.window:=2.0"], env=env)
    context = Context()
    rclpy.init(context=context, domain_id=int(env["ROS_DOMAIN_ID"]))
    seen: list[tuple[int, str, str, dict[str, str]]] = []
    offsets = {"fl": 0.0, "fr": 0.0, "rl": 0.0, "rr": 1000.0}
    live = set(offsets)
    rng = np.random.default_rng(0)
    k = [0]
    try:
        node = rclpy.create_node("stand_in_observers", context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        pubs = {c: node.create_publisher(WrenchStamped, f"/{c}/normal_reaction", SAMPLE_QOS) for c in offsets}
        node.create_subscription(DiagnosticArray, "/diagnostics", lambda msg: seen.extend(
            (s.level[0], s.hardware_id, s.message, {kv.key: kv.value for kv in s.values})
            for s in msg.status if s.name == NAME), DIAGNOSTICS_QOS)
        start_ns = time.time_ns()

        def publish() -> None:  # the samples due since the last call, on a 200 Hz stamp grid
            due = int((time.time_ns() - start_ns) * RATE / 1e9)
            while k[0] < due:
                stamp = start_ns + round(k[0] * 1e9 / RATE)
                for corner in live:
                    msg = WrenchStamped()
                    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
                    msg.wrench.force.z = SHARE + offsets[corner] + float(rng.normal(0.0, 100.0))
                    pubs[corner].publish(msg)
                k[0] += 1

        node.create_timer(0.02, publish)

        def wait_until(done: Callable[[], bool], timeout: float) -> bool:
            deadline = time.monotonic() + timeout
            while not done() and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.01)
            return done()

        assert wait_until(lambda: any(m.startswith("rr reads +") for _, _, m, _ in seen), 60.0), seen[-5:]
        level, hardware, message, values = next(s for s in seen if s[2].startswith("rr reads +"))
        assert level == 2 and hardware == "vehicle" and "rr's travel sensor or parameters" in message
        assert abs(float(values["rr_deviation [N]"]) - 1000.0) < 60.0
        assert abs(float(values["sum_residual [N]"]) - 1000.0) < 120.0
        assert all(s[0] in (0, 3) for s in seen if not s[2].startswith("rr "))  # nothing but rr was ever flagged
        live.discard("rr")
        count = len(seen)
        assert wait_until(lambda: any(m.startswith("no normal_reaction from rr") for _, _, m, _ in seen[count:]),
                          30.0), seen[-5:]
        assert next(s for s in seen[count:] if s[2].startswith("no normal_reaction from rr"))[0] == 2
        live.clear()
        count = len(seen)
        assert wait_until(lambda: any(s[0] == 3 for s in seen[count:]), 30.0)  # all silent: STALE
    finally:
        node_process.terminate()
        node_process.wait(timeout=20)
        rclpy.try_shutdown(context=context)
