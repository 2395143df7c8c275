"""load_balance: the vehicle-level sensor check over the four corners' R_z, on /diagnostics.

The node decodes each corner's ``/<c>/normal_reaction`` and hands the sample to
:class:`rz_model.monitoring.load_balance.LoadBalance`, which keeps the windows, judges them and says
when the diagnostics must go out.  Its status is ``vehicle: load balance`` (the node is named
``vehicle``, in the root namespace), ``hardware_id`` ``vehicle``.

A managed node (:mod:`rz_ros.lifecycle`), like the monitor: configure builds the check,
activate subscribes; with ``autostart`` (the default) it starts active. In lockstep it follows
the four observers' progress (``/<corner>/observer/progress``) and judges silence on it.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from typing import Any

from geometry_msgs.msg import WrenchStamped

from rz_cdr.codec import CdrError, decode_wrench_z
from rz_model.errors import ParameterError
from rz_model.estimation.observer import EstimatorParams
from rz_model.monitoring.load_balance import CORNERS, TASK, BalanceParams, LoadBalance
from rz_ros import topics
from rz_ros.diagnostics import StatusReport
from rz_ros.lifecycle import ManagedNode
from rz_ros.parameters import declare_dataclass, declare_scenario, declare_settings
from rz_ros.qos import SAMPLE_QOS
from rz_ros.spin import run_node
from rz_ros.timers import steady_timer

_NS = 1_000_000_000


class VehicleLoadBalance(ManagedNode[LoadBalance]):
    """The sum of the corners' R_z against the vehicle's weight; the corner whose reading drifts, named."""

    def __init__(self, corner: str | None = None) -> None:
        super().__init__("vehicle", None, upstream=[f"/{c}/observer/progress" for c in CORNERS])
        self.corner = "vehicle"
        self.diagnostics.hardware_id = "vehicle"
        declare_scenario(self, groups=("corner", "traction", "suspension"))
        declare_dataclass(self, EstimatorParams(), "estimator")
        declare_dataclass(self, BalanceParams(), "balance")
        declare_settings(self, (
            ("corners", list(CORNERS), "namespaces of the front-left, front-right, rear-left and rear-right "
             "corners, in that order", None),
        ), read_only=True)
        self.watch()

    def build(self, values: Mapping[str, Any]) -> LoadBalance:
        corners = values.get("corners")
        if not (isinstance(corners, list) and len(corners) == len(CORNERS) and len(set(corners)) == len(corners)
                and all(isinstance(c, str) and c and c.replace("_", "a").isalnum() and not c[0].isdigit()
                        for c in corners)):
            raise ParameterError("corners", corners, "4 distinct namespace names: front-left, front-right, "
                                 "rear-left, rear-right")
        return LoadBalance.from_parameters(values, self.now())

    def on_activated(self) -> None:
        corners = [str(c) for c in self.get_parameter("corners").value]
        for index, corner in enumerate(corners):
            self.while_active(self.create_subscription(
                WrenchStamped, f"/{corner}/{topics.NORMAL_REACTION}",
                functools.partial(self._on_reaction, index), SAMPLE_QOS, raw=True), required=True)
        self.while_active(steady_timer(self, 0.05, self._check_stale))

    def _on_reaction(self, corner: int, data: bytes) -> None:
        try:
            sec, nanosec, r_z = decode_wrench_z(data)
        except CdrError:
            return
        if self.pipeline.step(corner, sec * _NS + nanosec, r_z, self.now()):
            self.diagnostics.publish()

    def on_clock(self, now: float) -> None:
        self._check_stale()

    def _check_stale(self) -> None:
        if self.pipeline.check_stale(self.now()):
            self.diagnostics.publish()

    def report(self) -> dict[str, StatusReport]:
        return {TASK: self.pipeline.report(self.now())}


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run rz_monitor load_balance``."""
    return run_node(VehicleLoadBalance, args)


if __name__ == "__main__":
    raise SystemExit(main())
