"""Every simulated corner in one message per stream and sample (``streams: vehicle``), as a vehicle publishes them.

* ``/joint_states`` (sensor_msgs/JointState, the sample rate): every corner's ``<corner>_suspension``
  joint, as ros2_control's joint_state_broadcaster would name it; position = L [m], effort = F_sd [N]
  (semi-active and active; empty when passive). Only the corners whose sensor took the sample.
* ``/vehicle/ground_truth/normal_reaction`` (rz_interfaces/WheelLoads, the sample rate): the true
  R_z of every corner, sigma 0, state VALID (and IN_CONTACT while R_z > 0).
* ``/vehicle/peak_friction`` (rz_interfaces/WheelFriction, ``friction_rate_hz``): min, mean and max
  mu_px of every corner over the window; published first among its sample's messages, as per corner.
* ``/vehicle/ground_truth/state`` (sensor_msgs/JointState, ``ground_truth_state_rate_hz``):
  ``<corner>_sprung``, ``<corner>_unsprung``, ``<corner>_ground`` of every corner, as per corner.

The corners' values come from :meth:`sim_publisher.corner_sim.CornerSim.sample_values`; this only
packs and publishes them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from rz_interfaces.msg import WheelFriction, WheelLoads
from sensor_msgs.msg import JointState

from rz_cdr.vehicle import JointStatesEncode, joint_states_encoder, wheel_friction_encoder, wheel_loads_encoder
from rz_model.pipelines.vehicle_observer import CornerState
from rz_ros import local_bus, topics
from rz_ros.qos import SAMPLE_QOS, WINDOW_QOS

__all__ = ["TOPICS", "SampleValues", "VehicleStreams", "state_encoder"]

#: The vehicle streams' topics and types.
TOPICS = {topics.JOINT_STATES: "sensor_msgs/msg/JointState",
          "/vehicle/ground_truth/normal_reaction": "rz_interfaces/msg/WheelLoads",
          "/vehicle/ground_truth/state": "sensor_msgs/msg/JointState",
          "/vehicle/peak_friction": "rz_interfaces/msg/WheelFriction"}
_TOUCHING = int(CornerState.VALID | CornerState.IN_CONTACT)
_FLYING = int(CornerState.VALID)


def state_encoder(corners: Sequence[str]) -> JointStatesEncode:
    """The ground-truth state's JointState of these corners: ``<corner>_sprung``, ``_unsprung``, ``_ground``."""
    return joint_states_encoder("", [f"{c}_{part}" for c in corners for part in ("sprung", "unsprung", "ground")],
                                True, True)


class SampleValues(NamedTuple):
    """One corner's values of one sample, as the vehicle's streams carry them."""

    reading: float | None  # measured L [m], None where the sensor takes no sample
    effort: float | None  # applied F_sd [N], None when passive
    truth: float  # true R_z [N]
    friction: tuple[float, float, float] | None  # (min, mean, max) mu_px of the window this sample closes
    state: tuple[tuple[float, float, float], ...] | None  # (position, velocity, effort) of the 3 state joints


class VehicleStreams:
    """Publishes every corner's sample together, on publishers of ``host``."""

    def __init__(self, host: Any, corners: Sequence[Any], with_effort: bool) -> None:
        self.corners = list(corners)
        names = [c.corner for c in self.corners]
        # Data publishers: in a composed process they serve its subscriptions directly (rz_ros.local_bus).
        self._travel = local_bus.wrap(host.create_publisher(JointState, topics.JOINT_STATES, SAMPLE_QOS))
        self._truth = local_bus.wrap(host.create_publisher(WheelLoads, "/vehicle/ground_truth/normal_reaction",
                                                           SAMPLE_QOS))
        self._state = local_bus.wrap(host.create_publisher(JointState, "/vehicle/ground_truth/state", WINDOW_QOS))
        self._friction = local_bus.wrap(host.create_publisher(WheelFriction, "/vehicle/peak_friction", WINDOW_QOS))
        self.publishers = [self._travel, self._truth, self._state, self._friction]
        self._with_effort = with_effort
        self._travel_names = [f"{c}_suspension" for c in names]
        self._encode_travel = joint_states_encoder("", self._travel_names, with_effort)
        self._encode_truth = wheel_loads_encoder("base_link", names)
        self._encode_friction = wheel_friction_encoder("base_link", names)
        self._encode_state = state_encoder(names)
        self._zeros = np.zeros(len(names))

    def publish(self, k: int) -> None:
        """Publish sample ``k`` of every corner."""
        values: list[SampleValues] = [c.sample_values(k) for c in self.corners]
        host = self.corners[0]
        sec, nanosec = divmod(host.start_ns + k * host.step_ns, 1_000_000_000)
        if values[0].friction is not None:
            rows = np.array([v.friction for v in values], dtype=float).T
            self._friction.publish(self._encode_friction(sec, nanosec, rows[0], rows[1], rows[2]))
        readings = [v.reading for v in values]
        if all(r is not None for r in readings):
            effort = [v.effort for v in values] if self._with_effort else None
            self._travel.publish(self._encode_travel(sec, nanosec, readings, effort))  # type: ignore[arg-type]
        elif any(r is not None for r in readings):  # sensors of different rates: the corners that have one
            self._travel.publish(self._some(sec, nanosec, values))
        truth = np.array([v.truth for v in values])
        state = np.where(truth > 0.0, _TOUCHING, _FLYING).astype(np.uint8)
        self._truth.publish(self._encode_truth(sec, nanosec, truth, self._zeros, state))
        if values[0].state is not None:
            have = [(c.corner, v.state) for c, v in zip(self.corners, values, strict=True) if v.state is not None]
            position = [x for _, p in have for x in p[0]]
            velocity = [x for _, p in have for x in p[1]]
            effort_ = [x for _, p in have for x in p[2]]
            encode = self._encode_state if len(have) == len(values) else state_encoder([c for c, _ in have])
            self._state.publish(encode(sec, nanosec, position, effort_, velocity))

    def _some(self, sec: int, nanosec: int, values: list[SampleValues]) -> JointState:
        picked = [(n, v) for n, v in zip(self._travel_names, values, strict=True) if v.reading is not None]
        msg = JointState(name=[n for n, _ in picked], position=[float(v.reading or 0.0) for _, v in picked],
                         effort=[float(v.effort or 0.0) for _, v in picked] if self._with_effort else [])
        msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
        return msg
