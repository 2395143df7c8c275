"""A ``/diagnostics`` publisher that keeps diagnostic_updater's contract.

* Status name ``"<node name>: <task>"`` (the bare node name, or the fully
  qualified one when ``diagnostic_updater.use_fqn`` is true, as in the C++
  updater); ``hardware_id`` is the corner.
* Levels OK, WARN, ERROR, STALE as one-byte values.
* Every task is published periodically (``diagnostic_updater.period``, default
  1 s) and, unlike the stock updater, at once whenever any task's level
  changes, which is what a vehicle stack acting on alarms needs.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from rz_ros.qos import DIAGNOSTICS_QOS
from rz_ros.topics import DIAGNOSTICS

__all__ = ["DiagnosticsPublisher", "StatusReport"]


def _value_text(value: float | int | str) -> str:
    return f"{value:.6g}" if isinstance(value, float) else str(value)


StatusReport = tuple[int, str, Mapping[str, float | int | str]]


class DiagnosticsPublisher:
    """Publishes the status of each task, asking ``report`` for it at publishing time.

    Args:
        node: The owning node (declares ``diagnostic_updater.period`` and ``diagnostic_updater.use_fqn``).
        hardware_id: Written into every status.
        report: Returns ``{task: (level, message, values)}``; called for every publication,
            so per-sample work never builds messages.
    """

    def __init__(self, node: Node, hardware_id: str, report: Callable[[], Mapping[str, StatusReport]]) -> None:
        self._node = node
        self._report = report
        self.hardware_id = hardware_id
        period = node.declare_parameter(
            "diagnostic_updater.period", 1.0,
            ParameterDescriptor(description="period of the /diagnostics publication [s]", read_only=True)).value
        use_fqn = node.declare_parameter(
            "diagnostic_updater.use_fqn", False,
            ParameterDescriptor(description="prefix status names with the fully qualified node name",
                                read_only=True)).value
        self.prefix = node.get_fully_qualified_name() if use_fqn else node.get_name()
        self._publisher = node.create_publisher(DiagnosticArray, DIAGNOSTICS, DIAGNOSTICS_QOS)
        self._timer = node.create_timer(float(period), self.publish)

    def publish(self) -> None:
        """Publish every task's current status now (call it at once when a level changes)."""
        msg = DiagnosticArray()
        msg.header.stamp = self._node.get_clock().now().to_msg()
        for task, (level, message, values) in self._report().items():
            msg.status.append(DiagnosticStatus(
                level=bytes([int(level)]), name=f"{self.prefix}: {task}", message=message,
                hardware_id=self.hardware_id,
                values=[KeyValue(key=k, value=_value_text(v)) for k, v in values.items()]))
        self._publisher.publish(msg)
