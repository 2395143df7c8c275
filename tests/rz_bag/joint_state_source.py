"""Test helper process: publish COUNT JointState messages at 1 kHz on each TOPIC.

Usage: ``python joint_state_source.py COUNT TOPIC [TOPIC ...]``. Publishers are reliable,
keep-last 1000. Publishing starts once every publisher has a matched subscription, and the
process exits only after every message has been acknowledged, so nothing is in flight.
Message ``i`` carries ``position == [i]`` and ``name == [topic]``.
"""

from __future__ import annotations

import sys
import time

import rclpy
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

PERIOD = 0.001


def main() -> int:
    count, topics = int(sys.argv[1]), sys.argv[2:]
    rclpy.init()
    node = Node("joint_state_source")
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    publishers = [node.create_publisher(JointState, topic, qos) for topic in topics]
    deadline = time.monotonic() + 30.0
    while any(p.get_subscription_count() < 1 for p in publishers):
        if time.monotonic() > deadline:
            print("no subscription matched within 30 s", file=sys.stderr)
            return 2
        time.sleep(0.02)
    start = time.perf_counter()
    for i in range(count):
        for topic, publisher in zip(topics, publishers, strict=True):
            publisher.publish(JointState(name=[topic], position=[float(i)]))
        time.sleep(max(0.0, start + (i + 1) * PERIOD - time.perf_counter()))
    elapsed = time.perf_counter() - start
    acked = all(p.wait_for_all_acked(Duration(seconds=10)) for p in publishers)
    print(f"published {count} per topic in {elapsed:.3f} s, acked={acked}", flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0 if acked else 3


if __name__ == "__main__":
    sys.exit(main())
