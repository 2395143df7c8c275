"""vehicle_observer: every corner's R_z from one JointState per sample, as one WheelLoads per sample.

The node decodes each JointState of ``travel_topic`` (``/joint_states``, as ros2_control's
joint_state_broadcaster publishes it: every joint of the vehicle, in its own order) and hands it
to :class:`rz_model.pipelines.vehicle_observer.VehicleObserver`, which finds each corner's joint by name and
steps that corner's observer. Every sample with a valid stamp goes out on ``normal_reaction``
(``rz_interfaces/msg/WheelLoads``, in the node's namespace, ``/vehicle`` by default): each corner's
R_z, 1-sigma and state bits, at the sample's stamp; a corner without an estimate has its VALID bit
clear and zeros. ``/diagnostics`` has one "observer: travel input" status per corner
(``hardware_id`` = the corner), as the per-corner observers publish it (with ``diagnostic_updater.use_fqn``
the corner also leads the task, ``/vehicle/observer: fl travel input``, so that no name repeats).

Parameters: ``corners``, ``joint_names`` (default ``<corner>_suspension``), ``travel_topic`` and
``frame_id``; the shared ``corner.*``, ``suspension.*``, ``estimator.*``, ``input.*`` and
``rate_hz``; and per corner ``<corner>.corner.*`` and ``<corner>.suspension.*``, which replace the
shared value where given (front and rear masses, an active rear axle). Managed and in lockstep as
:mod:`rz_observer.observer_node`.

With ``fusion.enabled`` (read-only) it also subscribes to each corner's unsprung accelerometer,
``/<corner>/unsprung/imu`` (sensor_msgs/Imu, as the simulator publishes it; remap it to the vehicle's own),
and with ``identification.enabled`` to each corner's body accelerometer, ``/<corner>/body/imu``. Each corner
pairs its samples by stamp and fuses or identifies as the per-corner observer does, so a WheelLoads goes
out once every corner's sample of its stamp is paired or has waited its ``hold``; "observer: accelerometer
input" and "observer: suspension identification" are on ``/diagnostics`` per corner.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from typing import Any

from rclpy.exceptions import InvalidTopicNameException
from rclpy.validate_topic_name import validate_topic_name
from rz_interfaces.msg import WheelLoads
from sensor_msgs.msg import Imu, JointState

from rz_cdr.codec import CdrError, JointStateDecoder
from rz_cdr.vehicle import wheel_loads_encoder
from rz_model.config import CORNER_OVERRIDES
from rz_model.errors import ParameterError
from rz_model.estimation.fusion import FusionParams
from rz_model.estimation.identification import IdentificationParams
from rz_model.estimation.input_guard import InputLimits
from rz_model.estimation.observer import EstimatorParams
from rz_model.pipelines.vehicle_observer import VehicleEstimate, VehicleObserver
from rz_ros import topics
from rz_ros.diagnostics import StatusReport
from rz_ros.imu_input import imu_callback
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
        self.diagnostics.corners = frozenset(self._corners)  # each corner's statuses: named apart with use_fqn
        declare_value(self, "joint_names", [f"{c}_suspension" for c in self._corners],
                      "each corner's JointState entry, in the order of corners; empty: <corner>_suspension")
        declare_scenario(self, groups=("corner", "suspension"))
        declare_corner_overrides(self, self._corners, CORNER_OVERRIDES)
        declare_dataclass(self, EstimatorParams(), "estimator")
        declare_dataclass(self, InputLimits(), "input")
        declare_dataclass(self, FusionParams(), "fusion", read_only=True)  # its subscriptions are made once
        declare_dataclass(self, IdentificationParams(), "identification", read_only=True)  # alike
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
        self._levels: dict[tuple[str, str], int] = {}  # the accelerometer statuses' last levels
        self.watch()

    def build(self, values: Mapping[str, Any]) -> VehicleObserver:
        joints = [str(j) for j in values["joint_names"] or []] or [f"{c}_suspension" for c in self._corners]
        return VehicleObserver.from_parameters(values, self._corners, joints)

    def on_configured(self) -> None:
        self._publisher = self.create_data_publisher(WheelLoads, topics.NORMAL_REACTION, SAMPLE_QOS)

    def on_activated(self) -> None:
        for c, (corner, pipeline) in enumerate(zip(self._corners, self.pipeline.pipelines, strict=True)):
            # First, so that a wake-up takes the accelerometers before the travel. The callbacks look the
            # pipeline up when they run: a parameter change replaces it.
            if pipeline.fusion is not None:
                on_imu = imu_callback(functools.partial(self._imu, c), functools.partial(self._imu_malformed, c),
                                      self._publish, self.now)
                self.while_active(self.create_subscription(Imu, f"/{corner}/{topics.UNSPRUNG_IMU}", on_imu,
                                                           SAMPLE_QOS, raw=True))
            if pipeline.identification is not None:
                on_body = imu_callback(functools.partial(self._body_imu, c),
                                       functools.partial(self._body_malformed, c), self._publish, self.now)
                self.while_active(self.create_subscription(Imu, f"/{corner}/{topics.BODY_IMU}", on_body,
                                                           SAMPLE_QOS, raw=True))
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
            self._publish(vehicle.travel(sec, nanosec, names, position, effort, now))
        self._poll(now, poll=False)

    def _imu(self, corner: int, sec: int, nanosec: int, accel_z: float, now: float) -> list[VehicleEstimate]:
        return self.pipeline.imu(corner, sec, nanosec, accel_z, now)

    def _body_imu(self, corner: int, sec: int, nanosec: int, accel_z: float, now: float) -> list[VehicleEstimate]:
        return self.pipeline.body_imu(corner, sec, nanosec, accel_z, now)

    def _imu_malformed(self, corner: int) -> None:
        self.pipeline.pipelines[corner].imu_malformed()

    def _body_malformed(self, corner: int) -> None:
        self.pipeline.pipelines[corner].body_imu_malformed()

    def _publish(self, rows: list[VehicleEstimate]) -> None:
        for row in rows:
            self._publisher.publish(self._encode(*divmod(row.stamp_ns, 1_000_000_000), row.r_z, row.sigma, row.state))

    def on_clock(self, now: float) -> None:
        self._poll(now)

    def _poll(self, now: float | None = None, poll: bool = True) -> None:
        now = self.now() if now is None else now
        # Every corner is asked (each keeps its own record of what it last reported).
        asked = [p.status_due(now, poll) for p in self.pipeline.pipelines]
        due = any(asked)
        if poll:
            for key, (level, _, _) in self._accelerometers(now).items():
                due = due or level != self._levels.get(key)
                self._levels[key] = level
        if due:
            self.diagnostics.publish()

    def _accelerometers(self, now: float) -> dict[tuple[str, str], StatusReport]:
        out: dict[tuple[str, str], StatusReport] = {}
        for c, p in zip(self._corners, self.pipeline.pipelines, strict=True):
            if p.fusion is not None:
                out["accelerometer input", c] = p.accelerometer_status(now)
            if p.identification is not None:
                out["suspension identification", c] = p.identification_status(now)
        return out

    def report(self) -> dict[tuple[str, str], StatusReport]:
        now = self.now()
        return {**{("travel input", c): p.status(now) for c, p in zip(self._corners, self.pipeline.pipelines,
                                                                       strict=True)},
                **self._accelerometers(now)}


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run rz_observer vehicle_observer``."""
    return run_node(lambda _corner: VehicleObserverNode(), args)


if __name__ == "__main__":
    raise SystemExit(main())
