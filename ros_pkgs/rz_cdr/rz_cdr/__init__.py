"""Plain CDR for the graph's fixed-layout messages, in pure struct code (no rclpy, no message packages).

* :mod:`rz_cdr.codec`: encoders and decoders of ``sensor_msgs/msg/JointState``,
  ``geometry_msgs/msg/WrenchStamped`` and ``geometry_msgs/msg/Vector3Stamped``, and the byte
  layouts the bulk bag decoder (:mod:`rz_bag.columns`) reads columns from.

The live nodes and the offline bag reader use the same codec; this package sits beside
:mod:`rz_model` at the bottom of the dependency order, below :mod:`rz_ros`.
"""

from __future__ import annotations

__all__: list[str] = []
