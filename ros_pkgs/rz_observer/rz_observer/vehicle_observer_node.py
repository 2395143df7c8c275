"""vehicle_observer: every corner's R_z from one JointState per sample, as one WheelLoads per sample.

The node decodes each JointState of ``travel_topic`` (``/joint_states``, as ros2_control's
joint_state_broadcaster publishes it: every joint of the vehicle, in its own order) and hands it
to :class:`rz_model.pipelines.vehicle_observer.VehicleObserver`, which finds each corner's joint by name and
steps that corner's observer. Every sample with a valid stamp goes out on ``normal_reaction``
(``rz_interfaces/msg/WheelLoads``, in the node's namespace, ``/vehicle`` by default): each corner's
R_z, 1-sigma and state bits, at the sample's stamp; a corner without an estimate has its VALID bit
clear and zeros. ``/diagnostics`` has one "observer: travel input" status per corner
(``hardware_id`` = the corner), as the per-corner observers publish it.

Parameters: ``corners``, ``joint_names`` (default ``<corner>_suspension``), ``travel_topic`` and
``frame_id``; the shared ``corner.*``, ``suspension.*``, ``estimator.*``, ``input.*`` and
``rate_hz``; and per corner ``<corner>.corner.*`` and ``<corner>.suspension.*``, which replace the
shared value where given (front and rear masses, an active rear axle). Accelerometer fusion is the
per-corner observer's only. Managed and in lockstep as :mod:`rz_observer.observer_node`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from rclpy.exceptions import InvalidTopicNameException
from rclpy.validate_topic_name import validate_topic_name
from rz_interfaces.msg import WheelLoads
from sensor_msgs.msg import JointState

from rz_cdr.codec import CdrError, JointStateDecoder
from rz_cdr.vehicle import wheel_loads_encoder
from rz_model.config import CORNER_OVERRIDES
from rz_model.errors import ParameterError
from rz_model.estimation.input_guard import InputLimits
from rz_model.estimation.observer import EstimatorParams
from rz_model.pipelines.vehicle_observer import VehicleObserver
from rz_ros import topics
from rz_ros.diagnostics import StatusReport
from rz_ros.lifecycle import ManagedNode
from rz_ros.parameters import (
    declare_corner_overrides,
    declare_corners,
    declare_dataclass,
    declare_scenario,
    declare_settings,
    declare_value,
)
from rz_ros.qos import SAMPLE_QOS
from rz_ros.spin import run_node
from rz_ros.timers import steady_timer


class VehicleObserverNode(ManagedNode[VehicleObserver]):
    """Subscribes to one JointState topic for all corners, publishes one WheelLoads per sample."""

    def __init__(self, namespace: str | None = None) -> None:
        super().__init__("observer", namespace or "vehicle")
        self._corners = declare_corners(self, "the vehicle's corners, in the order of every output")
        declare_value(self, "joint_names", [f"{c}_suspension" for c in self._corners],
                      "each corner's JointState entry, in the order of corners; empty: <corner>_suspension")
        declare_scenario(self, groups=("corner", "suspension"))
        declare_corner_overrides(self, self._corners, CORNER_OVERRIDES)
        declare_dataclass(self, EstimatorParams(), "estimator")
        declare_dataclass(self, InputLimits(), "input")
        declare_settings(self, (
            ("travel_topic", topics.JOINT_STATES, "JointState topic carrying every corner's travel (and damper force)",
             None),
            ("frame_id", "base_link", "frame of the published WheelLoads (each corner's: <corner>_contact)", None),
        ), read_only=True)
        self._travel_topic = str(self.get_parameter("travel_topic").value)
        try:
            validate_topic_name(self._travel_topic)
        except InvalidTopicNameException:
            raise ParameterError("travel_topic", self._travel_topic, "a ROS topic name") from None
        self._encode = wheel_loads_encoder(str(self.get_parameter("frame_id").value), self._corners)
        self._decode = JointStateDecoder()
        self.watch()

    def build(self, values: Mapping[str, Any]) -> VehicleObserver:
        joints = [str(j) for j in values["joint_names"] or []] or [f"{c}_suspension" for c in self._corners]
        return VehicleObserver.from_parameters(values, self._corners, joints)

    def on_configured(self) -> None:
        self._publisher = self.create_data_publisher(WheelLoads, topics.NORMAL_REACTION, SAMPLE_QOS)

    def on_activated(self) -> None:
        self.while_active(self.create_subscription(JointState, self._travel_topic, self._on_travel, SAMPLE_QOS,
                                                   raw=True), required=True)
        self.while_active(steady_timer(self, 0.25, self._poll))  # staleness and the end of a fault's hold

    def _on_travel(self, data: bytes) -> None:
        now = self.now()
        vehicle = self.pipeline
        try:
            sec, nanosec, names, position, _, effort = self._decode(data)
        except CdrError as err:
            vehicle.malformed(str(err), now)
        else:
            estimate = vehicle.step(sec, nanosec, names, position, effort, now)
            if estimate is not None:
                self._publisher.publish(self._encode(sec, nanosec, estimate.r_z, estimate.sigma, estimate.state))
        self._poll(now, poll=False)

    def on_clock(self, now: float) -> None:
        self._poll(now)

    def _poll(self, now: float | None = None, poll: bool = True) -> None:
        now = self.now() if now is None else now
        # Every corner is asked (each keeps its own record of what it last reported).
        due = [p.status_due(now, poll) for p in self.pipeline.pipelines]
        if any(due):
            self.diagnostics.publish()

    def report(self) -> dict[tuple[str, str], StatusReport]:
        now = self.now()
        return {("travel input", c): p.status(now) for c, p in zip(self._corners, self.pipeline.pipelines,
                                                                     strict=True)}


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run rz_observer vehicle_observer``."""
    return run_node(lambda _corner: VehicleObserverNode(), args)


if __name__ == "__main__":
    raise SystemExit(main())
