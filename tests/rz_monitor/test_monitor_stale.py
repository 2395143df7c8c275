"""The observer dies mid-drive: the monitor goes STALE within 0.5 s, and recovers when an observer returns."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from graph_helpers import ros_env
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from rz_ros.qos import DIAGNOSTICS_QOS

TASKS = ("monitor: bearing capacity", "monitor: traction", "monitor: steering")
STALE = 3


def _start(module: str, env: dict[str, str]) -> subprocess.Popen[bytes]:
    return subprocess.Popen([sys.executable, "-m", module, "--ros-args", "-r", "__ns:=/fl",
                             "-p", "suspension.mode:=active", "-p", "terrain.terrain_class:=C"], env=env)


def test_monitor_goes_stale_when_the_observer_dies_and_recovers() -> None:
    env = ros_env()
    processes = {name: _start(module, env) for name, module in
                 (("monitor", "rz_monitor.monitor_node"), ("observer", "rz_observer.observer_node"),
                  ("sim", "sim_publisher.corner_sim"))}
    context = Context()
    rclpy.init(context=context, domain_id=int(env["ROS_DOMAIN_ID"]))
    levels: dict[str, list[tuple[float, int]]] = {t: [] for t in TASKS}

    def on_status(msg: DiagnosticArray) -> None:
        for s in msg.status:
            if s.hardware_id == "fl" and s.name in levels:
                levels[s.name].append((time.monotonic(), s.level[0]))

    def wait_until(done, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while not done() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
        return bool(done())

    def all_live() -> bool:
        return all(seen and seen[-1][1] != STALE for seen in levels.values())

    try:
        node = rclpy.create_node("vehicle_stack", context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        node.create_subscription(DiagnosticArray, "/diagnostics", on_status, DIAGNOSTICS_QOS)
        assert wait_until(all_live, 40.0), f"the monitor never saw R_z: {levels}"
        wait_until(lambda: False, 1.0)  # a steady second
        killed = time.monotonic()
        processes["observer"].send_signal(signal.SIGKILL)
        assert wait_until(lambda: all(seen[-1][1] == STALE for seen in levels.values()), 30.0), levels
        stale_after = max(next(t for t, lv in seen if t >= killed and lv == STALE) for seen in levels.values()) - killed
        assert stale_after <= 0.5, f"STALE {stale_after:.3f} s after the observer died"
        processes["observer"] = _start("rz_observer.observer_node", env)
        restarted = time.monotonic()
        assert wait_until(all_live, 40.0), "the monitor did not recover when the observer returned"
        print(f"STALE {stale_after:.3f} s after SIGKILL; live again {time.monotonic() - restarted:.2f} s "
              "after the observer restarted")
    finally:
        for process in processes.values():
            process.terminate()
        for process in processes.values():
            process.wait(timeout=20)
        rclpy.try_shutdown(context=context)
