"""vehicle_monitor: every corner's margins and alarms, and the load balance, from one WheelLoads per sample.

The node decodes each ``normal_reaction`` (``rz_interfaces/msg/WheelLoads``, the vehicle observer's)
and each ``peak_friction`` window (``WheelFriction``) in its namespace (``/vehicle``) and hands them to
:class:`rz_model.pipelines.vehicle_monitor.VehicleMonitor`. Every ``margins_rate_hz`` window goes out as one
``margins`` (``WheelMargins``) for all corners. ``/diagnostics`` has one status per corner and
boundary, named as the per-corner monitor names them (``monitor: bearing capacity``,
``monitor: traction``, ``monitor: steering``, ``hardware_id`` = the corner; with
``diagnostic_updater.use_fqn`` the corner also leads the task, ``/vehicle/monitor: fl bearing capacity``, so
that no name repeats), and with the four corners fl, fr, rl, rr ``monitor: load balance``
(``hardware_id`` = vehicle).

Parameters: ``corners`` (the order of every output), the shared scenario groups, ``alarm.*``,
``balance.*``, ``estimator.*``, ``margins_rate_hz``, ``peak_friction_default``, and per corner
``<corner>.corner.*`` and ``<corner>.suspension.*``. Managed and in lockstep as
:mod:`rz_monitor.monitor_node`: it follows ``observer/progress`` and takes each sample once the
friction up to its stamp is in (:class:`rz_model.pipelines.stamp_join.StampJoin`).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from typing import Any

import numpy as np
from rz_interfaces.msg import WheelFriction, WheelLoads, WheelMargins

from rz_cdr.codec import CdrError
from rz_cdr.vehicle import WheelLoadsDecoder, decode_wheel_friction, wheel_margins_encoder
from rz_model.config import CORNER_OVERRIDES
from rz_model.estimation.observer import EstimatorParams
from rz_model.monitoring.alarms import AlarmParams
from rz_model.monitoring.load_balance import BalanceParams
from rz_model.parameters.params import Range
from rz_model.pipelines.monitor_pipeline import PEAK_FRICTION_RANGE
from rz_model.pipelines.stamp_join import Released, StampJoin
from rz_model.pipelines.vehicle_monitor import VehicleMonitor
from rz_monitor.reset_service import offer_reset_alarms
from rz_ros import topics
from rz_ros.diagnostics import StatusReport
from rz_ros.lifecycle import ManagedNode
from rz_ros.parameters import (
    declare_corner_overrides,
    declare_corners,
    declare_dataclass,
    declare_scenario,
    declare_settings,
)
from rz_ros.qos import SAMPLE_QOS, WINDOW_QOS
from rz_ros.spin import run_node
from rz_ros.timers import steady_timer

_NS = 1_000_000_000


class VehicleMonitorNode(ManagedNode[VehicleMonitor]):
    """Margins and alarms of every corner per sample, one WheelMargins per window for the whole vehicle."""

    def __init__(self, namespace: str | None = None) -> None:
        self._join: StampJoin | None = None
        # The samples the join holds, in arrival (= stamp) order, as StampJoin releases them.
        self._held: deque[tuple[np.ndarray, np.ndarray, np.ndarray]] = deque()
        self._friction_publishers = False
        super().__init__("monitor", namespace or "vehicle", upstream=("observer/progress",))
        self._corners = declare_corners(self, "the vehicle's corners, in the order of the WheelLoads taken and every "
                                        "output")
        self.diagnostics.corners = frozenset(self._corners)  # each corner's statuses: named apart with use_fqn
        declare_scenario(self, groups=("corner", "tire", "soil", "traction", "terrain", "suspension"))
        declare_corner_overrides(self, self._corners, CORNER_OVERRIDES)
        declare_dataclass(self, AlarmParams(), "alarm")
        declare_dataclass(self, BalanceParams(), "balance")
        declare_dataclass(self, EstimatorParams(), "estimator")
        declare_settings(self, (
            ("margins_rate_hz", 50.0, "rate of margins [Hz], at most rate_hz; each carries every corner's worst "
             "case since the previous one", Range(0.0, 1e5, low_open=True)),
            ("peak_friction_default", 0.0, "mu_px until peak_friction arrives; 0 = terrain.friction_mean if set, "
             "else the soil's Mohr-Coulomb value", PEAK_FRICTION_RANGE),
        ))
        declare_settings(self, (("frame_id", "base_link", "frame of the published WheelMargins", None),),
                         read_only=True)
        self._encode = wheel_margins_encoder(str(self.get_parameter("frame_id").value), self._corners)
        self._decode = WheelLoadsDecoder()
        offer_reset_alarms(self, lambda: self.configured, lambda: self.pipeline.release_latches())
        self.watch()

    def build(self, values: Mapping[str, Any]) -> VehicleMonitor:
        return VehicleMonitor.from_parameters(values, self._corners, self.now())

    def on_configured(self) -> None:
        self._margins_pub = self.create_data_publisher(WheelMargins, topics.MARGINS, WINDOW_QOS)

    def on_activated(self) -> None:
        self._join = StampJoin() if self.lockstep.enabled else None
        self._held.clear()
        self.while_active(self.create_subscription(WheelLoads, topics.NORMAL_REACTION, self._on_loads, SAMPLE_QOS,
                                                   raw=True), required=True)
        self._friction_sub = self.create_subscription(WheelFriction, topics.FRICTION, self._on_friction, WINDOW_QOS,
                                                      raw=True)
        self.while_active(self._friction_sub)
        self._friction_publishers = self._friction_sub.get_publisher_count() > 0
        self.while_active(steady_timer(self, 0.02, self._check_stale))

    def _expect_friction(self) -> bool:
        assert self._join is not None
        return self._join.friction_ns is not None and self._friction_publishers

    def _on_friction(self, data: bytes) -> None:
        try:
            sec, nanosec, corners, minimum, _, _ = decode_wheel_friction(data)
        except CdrError:
            return
        if corners != self._corners:
            return  # another vehicle's, or a corner order this node was not configured for
        self.pipeline.friction(sec, nanosec, minimum)
        if self._join is not None:
            self._take(self._join.friction(sec * _NS + nanosec, False, self._expect_friction()))

    def _on_loads(self, data: bytes) -> None:
        try:
            sec, nanosec, corners, r_z, sigma, state = self._decode(data)
        except CdrError:
            return
        if corners != self._corners:
            return
        stamp = sec * _NS + nanosec
        self._held.append((r_z, sigma, state))
        if self._join is None:
            self._take([Released(stamp, 0.0)])
        else:
            self._take(self._join.step(stamp, 0.0, False, self._expect_friction()))

    def _take(self, released: list[Released]) -> None:
        for stamp_ns, _ in released:
            sec, nanosec = divmod(stamp_ns, _NS)
            window, changed = self.pipeline.step(sec, nanosec, *self._held.popleft(), self.now())
            if window is not None:
                self._margins_pub.publish(self._encode(sec, nanosec, window.valid, window.margins, window.limits))
            if changed:
                self.diagnostics.publish()

    def on_clock(self, now: float) -> None:
        if self._join is not None:
            self._friction_publishers = self._friction_sub.get_publisher_count() > 0
            self._take(self._join.clock(round(now * _NS), False, self._expect_friction()))
        self._check_stale()

    def _check_stale(self) -> None:
        if self.pipeline.check_stale(self.now()):
            self.diagnostics.publish()

    def report(self) -> dict[tuple[str, str], StatusReport]:
        return dict(self.pipeline.report(self.now()))


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run rz_monitor vehicle_monitor``."""
    return run_node(lambda _corner: VehicleMonitorNode(), args)


if __name__ == "__main__":
    raise SystemExit(main())
