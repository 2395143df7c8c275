"""Helpers for tests that run real ROS processes: isolated domains and the rz command."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ros_domains import MAX_DOMAIN, DomainLease, lease_domain

_RUN_DOMAIN = int(os.environ["ROS_DOMAIN_ID"])
_leases: list[DomainLease] = []
_next = _RUN_DOMAIN % MAX_DOMAIN + 1


def ros_env() -> dict[str, str]:
    """Environment for a child process: a fresh ROS domain no other run holds, localhost-only discovery.

    Domains count up from the run's own; each stays leased until :func:`release_domains`.
    """
    global _next
    lease = lease_domain(_next)
    _leases.append(lease)
    _next = lease.domain % MAX_DOMAIN + 1
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(lease.domain)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONUNBUFFERED"] = "1"
    return env


def release_domains() -> None:
    """Free every domain :func:`ros_env` has handed out (call once their processes have ended)."""
    global _next
    _next = _RUN_DOMAIN % MAX_DOMAIN + 1
    while _leases:
        _leases.pop().release()


def rz(*args: str, env: dict[str, str] | None = None, timeout: float = 180.0) -> subprocess.CompletedProcess[str]:
    """Run the rz command and return its completed process."""
    return subprocess.run([str(Path(sys.executable).parent / "rz"), *args], env=env or ros_env(),
                          capture_output=True, text=True, timeout=timeout)


def wait_for_status(env: dict[str, str], name: str, done: Callable[[dict[str, str]], bool],
                    timeout: float = 60.0) -> dict[str, str] | None:
    """Listen to /diagnostics in ``env``'s domain until status ``name`` has values that satisfy ``done``.

    Returns those values (key -> value), or None if none did within ``timeout`` seconds.
    """
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    from rz_ros.qos import DIAGNOSTICS_QOS

    found: list[dict[str, str]] = []

    def on_status(msg: DiagnosticArray) -> None:
        for status in msg.status:
            values = {kv.key: kv.value for kv in status.values}
            if status.name == name and done(values):
                found.append(values)

    context = Context()
    rclpy.init(context=context, domain_id=int(env["ROS_DOMAIN_ID"]))
    try:
        node = rclpy.create_node("status_watch", context=context)
        node.create_subscription(DiagnosticArray, "/diagnostics", on_status, DIAGNOSTICS_QOS)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        deadline = time.monotonic() + timeout
        while not found and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
    finally:
        rclpy.try_shutdown(context=context)
    return found[0] if found else None


class Collector:
    """A node in its own context and domain that keeps (wall time, message) per topic, at any rate.

    Subscriptions take the serialized bytes on the EventsExecutor (what the live nodes do); the
    messages are deserialized by rclpy only when :attr:`received` is read. A listener that
    deserialized each message in a Python ``spin_once`` loop fell more than a publisher's
    1000-sample history behind on a busy machine, and lost messages that had been published.
    """

    def __init__(self, env: dict[str, str], topics: dict[str, tuple[type, Any]], name: str = "collector") -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.experimental.events_executor import EventsExecutor

        self.context = Context()
        rclpy.init(context=self.context, domain_id=int(env["ROS_DOMAIN_ID"]))
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = EventsExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._types = {t: cls for t, (cls, _) in topics.items()}
        self.raw: dict[str, list[tuple[float, bytes]]] = {t: [] for t in topics}
        self.subscriptions = {t: self.node.create_subscription(cls, t, self._keeper(t), qos, raw=True)
                              for t, (cls, qos) in topics.items()}

    def _keeper(self, topic: str) -> Callable[[bytes], None]:
        keep = self.raw[topic].append
        clock = time.monotonic
        return lambda data: keep((clock(), data))

    def count(self, topic: str) -> int:
        """Messages received on ``topic`` so far (cheap: nothing is decoded)."""
        return len(self.raw[topic])

    @property
    def received(self) -> dict[str, list[tuple[float, Any]]]:
        """Per topic, (wall time, message) in arrival order."""
        from rclpy.serialization import deserialize_message

        return {t: [(at, deserialize_message(data, self._types[t])) for at, data in kept]
                for t, kept in self.raw.items()}

    def spin_until(self, done: Callable[[], bool], timeout: float) -> bool:
        """Spin until ``done()`` or ``timeout`` seconds; return ``done()``."""
        from rclpy.task import Future

        deadline = time.monotonic() + timeout
        never = Future()
        while not done() and time.monotonic() < deadline:
            self.executor.spin_until_future_complete(never, timeout_sec=0.05)
        return done()

    def spin_for(self, seconds: float) -> None:
        self.spin_until(lambda: False, seconds)

    def close(self) -> None:
        import rclpy

        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
