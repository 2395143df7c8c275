"""observer: turns each suspension-travel sample into an R_z estimate (eq 15 or 19)."""

from __future__ import annotations

import math

from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState

from rz_ros.cdr import CdrError, decode_joint_state, encode_wrench_stamped
from rz_model.config import build_group
from rz_model.observer import EstimatorParams, NormalReactionObserver
from rz_model.params import CornerParams, Range, SuspensionMode
from rz_ros import topics
from rz_ros.parameters import (
    declare_dataclass,
    declare_scenario,
    declare_settings,
    read_parameters,
    watch_parameters,
)
from rz_ros.qos import SAMPLE_QOS
from rz_ros.spin import run_node


class Observer(Node):
    """Subscribes to the travel, publishes R_z with each sample's stamp once the estimate has settled."""

    def __init__(self, corner: str | None = None) -> None:
        super().__init__("observer", namespace=f"/{corner}" if corner else None)
        declare_scenario(self, groups=("corner", "suspension"))
        declare_dataclass(self, EstimatorParams(), "estimator")
        corner = topics.corner_from_namespace(self.get_namespace())
        declare_settings(self, (
            ("joint_name", f"{corner}_suspension", "JointState entry carrying the travel", None),
            ("frame_id", f"{corner}_contact", "frame of the published wrench (z up at the contact patch)", None),
            ("max_gap", 1.5, "a stamp step above this many sample intervals restarts the estimate",
             Range(1.0, 1e6, low_open=True)),
        ), read_only=True)
        self._configure(self._build(read_parameters(self)))
        self._publisher = self.create_publisher(WrenchStamped, topics.NORMAL_REACTION, SAMPLE_QOS)
        self._frame = str(self.get_parameter("frame_id").value).encode()
        self._joint = str(self.get_parameter("joint_name").value)
        self._max_gap = float(self.get_parameter("max_gap").value)
        # Raw in, raw out: decoding and encoding the fixed layouts ourselves is several times cheaper.
        self.create_subscription(JointState, topics.TRAVEL, self._on_travel, SAMPLE_QOS, raw=True)
        watch_parameters(self, self._build, self._configure)

    @staticmethod
    def _build(values: dict) -> NormalReactionObserver:
        return NormalReactionObserver(
            build_group(CornerParams, "corner", values), SuspensionMode.parse(values["suspension.mode"]),
            build_group(EstimatorParams, "estimator", values), float(values["rate_hz"]))

    def _configure(self, observer: NormalReactionObserver) -> None:
        self.observer = observer
        self._last_ns: int | None = None
        self._dt_ns = 1e9 / observer.rate_hz

    def _on_travel(self, data: bytes) -> None:
        try:
            sec, nanosec, names, position, _, effort = decode_joint_state(data)
        except CdrError:
            return
        if len(position) != 1 or (names and names[0] != self._joint):
            return
        travel = position[0]
        force = effort[0] if effort else 0.0
        stamp_ns = sec * 1_000_000_000 + nanosec
        if not (math.isfinite(travel) and math.isfinite(force)):
            return
        if self._last_ns is not None and stamp_ns - self._last_ns > self._max_gap * self._dt_ns:
            self.observer.reset()
        self._last_ns = stamp_ns
        r_z, trusted = self.observer.step(travel, force)
        if trusted and math.isfinite(r_z):
            self._publisher.publish(encode_wrench_stamped(sec, nanosec, self._frame, r_z))


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run rz_observer observer``."""
    return run_node(Observer, args)


if __name__ == "__main__":
    raise SystemExit(main())
