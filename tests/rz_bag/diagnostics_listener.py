"""Test helper process: print every /diagnostics status for SECONDS, one JSON line each.

Usage: ``python diagnostics_listener.py SECONDS``. Each line: ``{"t": wall time, "name", "level", "message"}``.
"""

from __future__ import annotations

import json
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy


def main() -> int:
    seconds = float(sys.argv[1])
    rclpy.init()
    node = Node("diagnostics_listener")

    def show(msg: DiagnosticArray) -> None:
        for s in msg.status:
            print(json.dumps({"t": time.time(), "name": s.name, "level": s.level[0] if isinstance(s.level, bytes)
                              else int(s.level), "message": s.message}), flush=True)

    node.create_subscription(DiagnosticArray, "/diagnostics", show,
                             QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.1)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
