"""QoS of every topic, chosen once.

* Sample-rate topics (travel, R_z, ground truth): reliable, volatile, keep last
  1000.  Reliable because a lost sample is a hole in R_z; depth 1000 (1 s at
  1 kHz) because one-off DDS stalls of about 0.3 s happen here, and the writer's
  history must hold what the reader has not yet acknowledged.
* Window topics (margins, limits, peak friction, ground-truth state): reliable,
  keep last 100.
* ``/diagnostics``: reliable, keep last 100.  diagnostic_updater uses depth 1;
  a deeper queue keeps a burst of level changes from overwriting one another,
  and depth does not affect matching.
* ``/clock``: best effort, keep last 1, like rclcpp's ClockQoS.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = ["CLOCK_QOS", "DIAGNOSTICS_QOS", "SAMPLE_QOS", "WINDOW_QOS"]

SAMPLE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
WINDOW_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
DIAGNOSTICS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.VOLATILE)
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE)
