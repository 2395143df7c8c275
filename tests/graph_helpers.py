"""Helpers for tests that run real ROS processes: isolated domains, the rz command, and the test's own node.

* :func:`ros_env` gives a child process a ROS domain of its own (localhost discovery).
* :class:`Peer` is the test's own node, in its own context on that domain, spun on the
  EventsExecutor (what the live nodes use): :meth:`Peer.spin_until` is the one way a test waits.
  It keeps the messages of the topics it is asked to (:meth:`Peer.keep`) as serialized bytes,
  deserialized only when read, so it never falls behind a 1 kHz topic.
* :class:`Diagnostics` is the one ``/diagnostics`` listener: statuses as they arrived, and the
  level transitions per status name and hardware id.
* :class:`Lockstep` drives a node under test through lockstep (docs/commands.md "Lockstep"): the test plays
  its upstream, publishes a stretch of input and the upstream progress, and waits until the node
  answers with its own, so that nothing the test sends can be lost and the node's clock is the
  one the test sets.

The ``peer`` fixture (``tests/conftest.py``) gives a test a :class:`Peer` in a fresh domain.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any, NamedTuple

from ros_domains import MAX_DOMAIN, DomainLease, lease_domain

_RUN_DOMAIN = int(os.environ["ROS_DOMAIN_ID"])
_leases: list[DomainLease] = []
_next = _RUN_DOMAIN % MAX_DOMAIN + 1
NS = 1_000_000_000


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


RZ = str(Path(sys.executable).parent / "rz")


def rz(*args: str, env: dict[str, str] | None = None, timeout: float = 180.0) -> subprocess.CompletedProcess[str]:
    """Run the rz command and return its completed process."""
    return subprocess.run([RZ, *args], env=env or ros_env(), capture_output=True, text=True, timeout=timeout)


#: ``rz graph --layout composed``: every role in one process, about half the CPU of one process per role. For
#: the drives whose layout is not what the test is about (tests/rz_bringup/test_graph.py runs both).
COMPOSED = ("--layout", "composed")


def lockstep_graph(*args: str, env: dict[str, str] | None = None,
                   timeout: float = 600.0) -> subprocess.CompletedProcess[str]:
    """``rz graph --lockstep --real-time-factor 0 --quiet ARGS``: a drive that loses nothing, as fast as it can."""
    return rz("graph", "--lockstep", "--real-time-factor", "0", "--quiet", *args, env=env, timeout=timeout)


def node_process(module: str, env: dict[str, str], *ros_args: str, namespace: str = "/fl",
                 lockstep: bool = False) -> subprocess.Popen[bytes]:
    """``python -m MODULE --ros-args -r __ns:=NAMESPACE [-p lockstep.enabled:=true] ROS_ARGS``, in ``env``'s domain."""
    extra = ["-p", "lockstep.enabled:=true"] if lockstep else []
    return subprocess.Popen([sys.executable, "-m", module, "--ros-args", "-r", f"__ns:={namespace}", *extra,
                             *ros_args], env=env)


def stamp_ns(stamp: Any) -> int:
    """A ``builtin_interfaces/Time`` in nanoseconds."""
    return int(stamp.sec) * NS + int(stamp.nanosec)


class Peer:
    """The test's own node, in its own context on ``env``'s domain, spun on the EventsExecutor.

    Args:
        env: The environment whose ``ROS_DOMAIN_ID`` the node joins (children started with it meet it).
        name: The node's name.
    """

    def __init__(self, env: dict[str, str], name: str = "test_peer") -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.experimental.events_executor import EventsExecutor
        from rclpy.task import Future

        self.env = env
        self.context = Context()
        rclpy.init(context=self.context, domain_id=int(env["ROS_DOMAIN_ID"]))
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = EventsExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._never = Future()
        self._types: dict[str, type] = {}
        self.raw: dict[str, list[tuple[float, bytes]]] = {}

    def keep(self, topic: str, msg_type: type, qos: Any) -> None:
        """Keep every message of ``topic``, with its arrival time (cheap: deserialized only when read)."""
        self._types[topic] = msg_type
        kept = self.raw.setdefault(topic, [])
        keep, clock = kept.append, time.monotonic
        self.node.create_subscription(msg_type, topic, lambda data: keep((clock(), data)), qos, raw=True)

    def count(self, topic: str) -> int:
        """Messages kept on ``topic`` so far."""
        return len(self.raw[topic])

    def messages(self, topic: str) -> list[Any]:
        """The messages kept on ``topic``, deserialized, in arrival order."""
        from rclpy.serialization import deserialize_message

        return [deserialize_message(data, self._types[topic]) for _, data in self.raw[topic]]

    @property
    def received(self) -> dict[str, list[tuple[float, Any]]]:
        """Per kept topic, (arrival time, message) in arrival order."""
        from rclpy.serialization import deserialize_message

        return {t: [(at, deserialize_message(data, self._types[t])) for at, data in kept]
                for t, kept in self.raw.items()}

    def spin_until(self, done: Callable[[], object], timeout: float) -> bool:
        """Spin until ``done()`` is true or ``timeout`` seconds have passed; return whether it is true."""
        deadline = time.monotonic() + timeout
        while not done() and (left := deadline - time.monotonic()) > 0:
            self.executor.spin_until_future_complete(self._never, timeout_sec=min(0.02, left))
        return bool(done())

    def spin_for(self, seconds: float) -> None:
        """Spin for ``seconds``."""
        self.spin_until(lambda: False, seconds)

    def call(self, client: Any, request: Any, timeout: float = 30.0, attempts: int = 1) -> Any:
        """Call a service once it is ready; the response, or None if none came in ``attempts`` of ``timeout`` s.

        A service can drop a response while DDS has not yet matched its response writer with this
        client ("failed to send response (timeout)"); a request that is safe to repeat may be sent
        ``attempts`` times.
        """
        assert self.spin_until(client.service_is_ready, 60.0), f"{client.srv_name} never came up"
        for _ in range(attempts):
            future = client.call_async(request)
            self.executor.spin_until_future_complete(future, timeout_sec=timeout)
            if future.done():
                return future.result()
            client.remove_pending_request(future)
        return None

    def follow(self, upstream: list[str]) -> None:
        """Take part in lockstep as a consumer: answer on ``/<name>/progress`` once the upstream's data is taken.

        The simulator then never runs further ahead of this node than the lockstep window (list
        ``/<name>`` in its ``lockstep.consumers``).
        """
        from rz_ros.lockstep import Follower

        self._follower = Follower(self.node, upstream, lambda: True, lambda _now: None)

    def close(self) -> None:
        import rclpy

        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


class Status(NamedTuple):
    """One status of a ``/diagnostics`` message, as it arrived."""

    at: float  # arrival time (monotonic) [s]
    stamp_ns: int  # the message's header stamp
    name: str
    hardware_id: str
    level: int
    message: str
    values: dict[str, str]


class Diagnostics:
    """The ``/diagnostics`` listener of a :class:`Peer` (every status, in arrival order), or a bag's, with
    :meth:`recorded`."""

    def __init__(self, peer: Peer | None) -> None:
        from diagnostic_msgs.msg import DiagnosticArray

        from rz_ros.qos import DIAGNOSTICS_QOS

        self.statuses: list[Status] = []
        if peer is not None:
            peer.node.create_subscription(DiagnosticArray, "/diagnostics", self._on, DIAGNOSTICS_QOS)

    @classmethod
    def recorded(cls, messages: Iterable[tuple[float, Any]]) -> Diagnostics:
        """The statuses of recorded ``/diagnostics`` messages: (log time [s], message) in log-time order."""
        out = cls(None)
        for at, msg in messages:
            out._on(msg, at)
        return out

    def _on(self, msg: Any, at: float | None = None) -> None:
        at, stamp = time.monotonic() if at is None else at, stamp_ns(msg.header.stamp)
        self.statuses.extend(Status(at, stamp, s.name, s.hardware_id, s.level if isinstance(s.level, int)
                                    else s.level[0], s.message, {kv.key: kv.value for kv in s.values})
                             for s in msg.status)

    def of(self, name: str, hardware_id: str | None = None) -> list[Status]:
        """The statuses named ``name`` (of ``hardware_id``, if given)."""
        return [s for s in self.statuses if s.name == name and hardware_id in (None, s.hardware_id)]

    def last(self, name: str, hardware_id: str | None = None) -> Status | None:
        """The latest status named ``name``, or None."""
        found = self.of(name, hardware_id)
        return found[-1] if found else None

    def levels(self, name: str, hardware_id: str | None = None) -> list[int]:
        """The levels ``name`` went through: each change once, in order."""
        out: list[int] = []
        for s in self.of(name, hardware_id):
            if not out or out[-1] != s.level:
                out.append(s.level)
        return out

    def transitions(self, name: str, hardware_id: str | None = None) -> list[Status]:
        """The statuses at which ``name`` changed level (the first one included)."""
        out: list[Status] = []
        for s in self.of(name, hardware_id):
            if not out or out[-1].level != s.level:
                out.append(s)
        return out


class Lockstep:
    """Drive a node under test through lockstep: the test plays its upstream.

    Args:
        peer: The test's node.
        upstream: The progress topic(s) the node follows (``/clock`` for an observer,
            ``/fl/observer/progress`` for a monitor, the four observers' for the load balance).
        consumer: The node's fully qualified name; it answers on ``<consumer>/progress``.
    """

    def __init__(self, peer: Peer, upstream: str | list[str], consumer: str) -> None:
        from rosgraph_msgs.msg import Clock

        from rz_ros.lockstep import PROGRESS_QOS

        self.peer = peer
        self._msg = Clock()
        self.publishers = [peer.node.create_publisher(Clock, topic, PROGRESS_QOS)
                           for topic in ([upstream] if isinstance(upstream, str) else upstream)]
        self.answered: int | None = None
        peer.node.create_subscription(Clock, f"{consumer}/progress", self._on, PROGRESS_QOS)

    def _publish(self, clock_ns: int) -> None:
        self._msg.clock.sec, self._msg.clock.nanosec = divmod(clock_ns, NS)
        for publisher in self.publishers:
            publisher.publish(self._msg)

    def _on(self, msg: Any) -> None:
        self.answered = stamp_ns(msg.clock)

    def advance(self, clock_ns: int, timeout: float = 60.0) -> None:
        """Publish the upstream progress ``clock_ns`` and wait until the node has caught up with it."""
        self._publish(clock_ns)
        assert self.peer.spin_until(lambda: self.answered is not None and self.answered >= clock_ns, timeout), \
            f"no lockstep progress to {clock_ns} ns within {timeout} s (last {self.answered})"

    def ready(self, clock_ns: int, timeout: float = 60.0) -> None:
        """Ask until the node answers ``clock_ns`` (it answers the first once its inputs are matched)."""
        deadline = time.monotonic() + timeout
        while self.answered is None and time.monotonic() < deadline:
            self._publish(clock_ns)
            self.peer.spin_for(0.05)
        assert self.answered is not None and self.answered >= clock_ns, f"no lockstep answer within {timeout} s"

    def feed(self, publish: Callable[[object], None], messages: Iterable[tuple[int, object]], every: int = 50,
             timeout: float = 60.0) -> None:
        """Publish ``(clock_ns, message)`` pairs, advancing the clock to the last one's every ``every`` messages."""
        last: int | None = None
        for i, (clock_ns, message) in enumerate(messages, 1):
            publish(message)
            last = clock_ns
            if i % every == 0:
                self.advance(clock_ns, timeout)
        if last is not None:
            self.advance(last, timeout)


def wait_for_status(env: dict[str, str], name: str, done: Callable[[dict[str, str]], bool],
                    timeout: float = 60.0) -> dict[str, str] | None:
    """Listen to /diagnostics in ``env``'s domain until status ``name`` has values that satisfy ``done``.

    Returns those values (key -> value), or None if none did within ``timeout`` seconds.
    """
    peer = Peer(env, "status_watch")
    try:
        diagnostics = Diagnostics(peer)
        matching = lambda: next((s.values for s in diagnostics.of(name) if done(s.values)), None)  # noqa: E731
        peer.spin_until(matching, timeout)
        return matching()
    finally:
        peer.close()
