"""Minimal rclpy nodes for the latency floor, and the probe that measures the graph the same way.

``python -m bench.latency_nodes ROLE --ros-args -p ...`` with ROLE:

* ``source``: publishes a JointState of ``joints`` joints (default 1; 4 is the size of a 4-corner
  ``/joint_states``) on ``/raw/travel`` at ``rate_hz``, paced as
  ``corner_sim`` paces its samples (a wake-up every ``publish_period``, the due samples
  stamped on the grid t0 + k / rate_hz), for ``duration`` seconds;
* ``relay``: republishes each ``/raw/travel`` sample as a WrenchStamped on ``/raw/relayed``,
  raw bytes in and out, as the observer does (less its arithmetic);
* ``sink``: subscribes to ``topics`` (``name:pkg/msg/Type`` entries) and stores, per message,
  its header stamp and its receipt time [ns]; on shutdown it writes them to ``output`` (.npz).

All run on the EventsExecutor through :func:`rz_ros.spin.run_node`, with the graph's
sample QoS, so the graph's figures and these are measured alike.
"""

from __future__ import annotations

import struct
import sys
import time
from array import array
from functools import partial

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from sensor_msgs.msg import JointState

from rz_bag.endpoints import message_class
from rz_cdr.codec import decode_joint_state, encode_wrench_stamped
from rz_cdr.vehicle import joint_states_encoder
from rz_ros.qos import SAMPLE_QOS
from rz_ros.spin import run_node

_STAMP = struct.Struct("<iI")  # header.stamp right after the 4-byte CDR encapsulation


class Source(Node):
    """The sensor: samples on a stamp grid, released in due batches like corner_sim."""

    def __init__(self) -> None:
        super().__init__("latency_source")
        self.rate = float(self.declare_parameter("rate_hz", 1000.0).value)
        self.period = float(self.declare_parameter("publish_period", 0.001).value)
        self.total = int(float(self.declare_parameter("duration", 10.0).value) * self.rate)
        self.subscribers = int(self.declare_parameter("wait_subscribers", 1).value)
        joints = int(self.declare_parameter("joints", 1).value)
        encode = joint_states_encoder("", [f"joint_{i}" for i in range(joints)], True)
        self.encode = lambda sec, nanosec, x: encode(sec, nanosec, [x] * joints, [0.0] * joints)
        self.publisher = self.create_publisher(JointState, "/raw/travel", SAMPLE_QOS)
        self.sent = 0
        self.start: float | None = None
        self.finished = False
        self.create_timer(self.period, self._tick)

    def _tick(self) -> None:
        if self.start is None:
            if self.publisher.get_subscription_count() < self.subscribers:
                return
            self.start, self.start_ns = time.monotonic() + 0.5, time.time_ns() + 500_000_000
        due = min(int((time.monotonic() - self.start) * self.rate) + 1, self.total)
        while self.sent < due:
            sec, nanosec = divmod(self.start_ns + int(self.sent * 1e9 / self.rate), 1_000_000_000)
            self.publisher.publish(self.encode(sec, nanosec, 0.001 * (self.sent % 7)))
            self.sent += 1
        if self.sent >= self.total:
            self.finished = True


class Relay(Node):
    """One hop more: decode the travel, publish a wrench with the same stamp.

    It subscribes to the travel only once its own output has a subscriber, so a source that waits
    for the relay as a subscriber knows the second hop is connected too (on a loaded machine the
    sink's discovery of the relay can take longer than a short run).
    """

    def __init__(self) -> None:
        super().__init__("latency_relay")
        self.publisher = self.create_publisher(WrenchStamped, "/raw/relayed", SAMPLE_QOS)
        self._connect = self.create_timer(0.05, self._when_heard)

    def _when_heard(self) -> None:
        if self.publisher.get_subscription_count() >= 1:
            self._connect.cancel()
            self.create_subscription(JointState, "/raw/travel", self._on, SAMPLE_QOS, raw=True)

    def _on(self, data: bytes) -> None:
        sec, nanosec, _, position, _, _ = decode_joint_state(data)
        self.publisher.publish(encode_wrench_stamped(sec, nanosec, b"", position[0] * 1e4))


class Sink(Node):
    """Receipt time minus header stamp, per message of each topic."""

    def __init__(self) -> None:
        super().__init__("latency_sink")
        entries = self.declare_parameter(
            "topics", ["/raw/travel:sensor_msgs/msg/JointState"],
            ParameterDescriptor(description="name:pkg/msg/Type entries")).value
        self.output = str(self.declare_parameter("output", "latency.npz").value)
        self.stamps_ns: dict[str, array] = {}
        self.received_ns: dict[str, array] = {}
        for entry in entries:
            topic, _, type_name = entry.partition(":")
            self.stamps_ns[topic], self.received_ns[topic] = array("q"), array("q")
            self.create_subscription(message_class(type_name), topic, partial(self._on, topic), SAMPLE_QOS, raw=True)

    def _on(self, topic: str, data: bytes) -> None:
        now = time.time_ns()
        sec, nanosec = _STAMP.unpack_from(data, 4)
        self.stamps_ns[topic].append(sec * 1_000_000_000 + nanosec)
        self.received_ns[topic].append(now)

    def close(self) -> None:
        """Write the header stamps [ns] and receipt times [ns] per topic."""
        arrays = {}
        for i, topic in enumerate(self.stamps_ns):
            arrays[f"topic{i}"] = np.array(topic)
            arrays[f"stamp{i}"] = np.frombuffer(self.stamps_ns[topic], dtype=np.int64)
            arrays[f"received{i}"] = np.frombuffer(self.received_ns[topic], dtype=np.int64)
        np.savez(self.output, **arrays)


def load_receipts(path: str) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """{topic: (header stamp [ns], receipt time [ns])} from a sink's output file."""
    with np.load(path) as data:
        n = sum(1 for k in data.files if k.startswith("topic"))
        return {str(data[f"topic{i}"]): (data[f"stamp{i}"], data[f"received{i}"]) for i in range(n)}


def load_delays(path: str) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """{topic: (delay [s], receipt time [s since epoch])} from a sink's output file."""
    return {t: ((received - stamp) / 1e9, received / 1e9) for t, (stamp, received) in load_receipts(path).items()}


ROLES = {"source": Source, "relay": Relay, "sink": Sink}

if __name__ == "__main__":
    role = sys.argv[1] if len(sys.argv) > 1 else ""
    if role not in ROLES:
        raise SystemExit(f"usage: latency_nodes.py {{{','.join(ROLES)}}} [--ros-args ...]")
    raise SystemExit(run_node(lambda _corner: ROLES[role](), [sys.argv[0], *sys.argv[2:]]))
