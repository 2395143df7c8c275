"""A ``/diagnostics`` publisher that keeps diagnostic_updater's contract.

* Status name ``"<node name>: <task>"`` (the bare node name, or the fully
  qualified one when ``diagnostic_updater.use_fqn`` is true, as in the C++
  updater); ``hardware_id`` is the corner. A vehicle-level node reports the same task for
  every corner (its :attr:`DiagnosticsPublisher.corners`): the bare names repeat, as the
  per-corner nodes' do, and with ``use_fqn`` each corner's task also gets its corner in front
  (``/vehicle/monitor: fl bearing capacity``, whatever the number of corners), so that every
  name on the graph is unique, as a consumer keyed on the name alone (diagnostic_aggregator)
  needs; a task of the vehicle itself (the load balance) keeps its name.
* Levels OK, WARN, ERROR, STALE as one-byte values.
* Every task is published periodically (``diagnostic_updater.period``, default
  1 s) and, unlike the stock updater, at once whenever any task's level
  changes, which is what a vehicle stack acting on alarms needs.
* Every value is a bare number (PlotJuggler and Foxglove plot only those) under a key
  ``"<quantity> [<unit>]"``: ``R_z [N]``, ``mu_px [-]``, ``accepted [count]``. What is text
  (a bag's directory, a reason) goes in the message.
* A managed node's publisher runs only while the node is active; on deactivate it
  publishes every task once as STALE, "inactive", then nothing until activated again.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from rclpy.timer import Timer

from rz_ros.parameters import declare_value
from rz_ros.qos import DIAGNOSTICS_QOS
from rz_ros.timers import steady_timer
from rz_ros.topics import DIAGNOSTICS

__all__ = ["DiagnosticsPublisher", "Reports", "StatusReport"]


def _value_text(key: str, value: float | int) -> str:
    """A bare number: ``%.6g`` for a float, decimal for an int."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"diagnostic value {key!r} must be a number, got {value!r}")
    return f"{value:.6g}" if isinstance(value, float) else str(value)


def _key_values(values: Mapping[str, float | int]) -> list[KeyValue]:
    """The values as KeyValues; a non-finite float is left out (never publish NaN or inf)."""
    return [KeyValue(key=k, value=_value_text(k, v)) for k, v in values.items()
            if not (isinstance(v, float) and not math.isfinite(v))]


StatusReport = tuple[int, str, Mapping[str, float | int]]
#: ``{task: report}``, or ``{(task, hardware_id): report}`` for a node that reports on several corners.
Reports = Mapping[str, StatusReport] | Mapping[tuple[str, str], StatusReport]


class DiagnosticsPublisher:
    """Publishes the status of each task, asking ``report`` for it at publishing time.

    Args:
        node: The owning node (declares ``diagnostic_updater.period`` and ``diagnostic_updater.use_fqn``).
        hardware_id: Written into every status.
        report: Returns ``{task: (level, message, values)}``; called for every publication,
            so per-sample work never builds messages. A task given as ``(task, hardware_id)``
            is published with that hardware_id (one status per corner of a vehicle-level node).
        periodic: Start the periodic publication now (a plain node); a managed node passes
            False and calls :meth:`start` on activate.
    """

    def __init__(self, node: Node, hardware_id: str, report: Callable[[], Reports],
                 periodic: bool = True) -> None:
        self._node = node
        self._report = report
        self.hardware_id = hardware_id
        period = declare_value(node, "diagnostic_updater.period", 1.0, "period of the /diagnostics publication [s]")
        use_fqn = declare_value(node, "diagnostic_updater.use_fqn", False,
                                "prefix status names with the fully qualified node name")
        self.prefix = node.get_fully_qualified_name() if use_fqn else node.get_name()
        self._use_fqn = bool(use_fqn)
        #: The corners a vehicle-level node reports on, as the hardware_ids of its ``(task, hardware_id)``
        #: tasks; with ``use_fqn`` their tasks are named ``"<corner> <task>"`` (module docstring).
        self.corners: frozenset[str] = frozenset()
        self._period = float(period)
        self._publisher = node.create_publisher(DiagnosticArray, DIAGNOSTICS, DIAGNOSTICS_QOS)
        if periodic:
            self.start()

    def start(self) -> Timer:
        """Publish every period from now on; returns the timer (a managed node destroys it on deactivate)."""
        return steady_timer(self._node, self._period, self.publish)

    def publish(self) -> None:
        """Publish every task's current status now (call it at once when a level changes)."""
        self._send({task: (int(level), message, values) for task, (level, message, values) in self._report().items()})

    def publish_inactive(self) -> None:
        """Publish every task once as STALE, "inactive" (a managed node leaving the active state)."""
        self._send({task: (int.from_bytes(DiagnosticStatus.STALE), "inactive (lifecycle)", {})
                    for task in self._report()})

    def names(self, tasks: Iterable[str | tuple[str, str]]) -> list[tuple[str, str]]:
        """(status name, hardware_id) of each task, in order (module docstring)."""
        pairs = [(task, self.hardware_id) if isinstance(task, str) else task for task in tasks]
        return [(f"{self.prefix}: {hw} {name}" if self._use_fqn and hw in self.corners else f"{self.prefix}: {name}",
                 hw) for name, hw in pairs]

    def _send(self, statuses: Mapping[str | tuple[str, str], StatusReport]) -> None:
        msg = DiagnosticArray()
        msg.header.stamp = self._node.get_clock().now().to_msg()
        for (name, hardware_id), (level, message, values) in zip(self.names(statuses), statuses.values(),
                                                                 strict=True):
            msg.status.append(DiagnosticStatus(
                level=bytes([level]), name=name, message=message,
                hardware_id=hardware_id,
                values=_key_values(values)))
        self._publisher.publish(msg)
