"""corner_sim: the corner model driven over a stochastic terrain, published as a live sensor.

One node per corner; the corners of a process are driven together by
:class:`sim_publisher.simulation.Simulation` (one start, one wake-up, one ``/clock`` and, in
lockstep, one gate), which calls :meth:`CornerSim.publish_sample` for each sample.
"""

from __future__ import annotations

from typing import Any

from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from rclpy.impl.rcutils_logger import RcutilsLogger
from rclpy.node import Node
from rclpy.publisher import Publisher
from sensor_msgs.msg import Imu, JointState

from rz_cdr.codec import encode_imu_accel_z, encode_vector3_stamped, joint_state_encoder, wrench_stamped_encoder
from rz_model.config import build_group, scenario_from_parameters
from rz_model.errors import ParameterError
from rz_model.parameters.params import SuspensionMode
from rz_model.physics.accelerometer import Accelerometer, AccelerometerParams, BodyAccelerometerParams
from rz_model.physics.plant import PlantParams
from rz_model.physics.scenario import corner_scenario, terrain_for
from rz_model.physics.sensor import SensorParams, TravelSensor
from rz_model.physics.stream import CornerStream
from rz_ros import local_bus, topics
from rz_ros.lockstep import LockstepParams
from rz_ros.parameters import declare_dataclass, read_parameters
from rz_ros.qos import SAMPLE_QOS, WINDOW_QOS
from rz_ros.spin import run_node
from sim_publisher.corner_samples import CornerSamples
from sim_publisher.settings import declare_simulator
from sim_publisher.simulation import Simulation
from sim_publisher.vehicle_streams import SampleValues, state_encoder

__all__ = ["CornerSim", "main"]

class CornerSim(Node):
    """Publishes L, the applied damper force and the ground truth of one corner."""

    def __init__(self, corner: str | None = None) -> None:
        super().__init__("corner_sim", namespace=f"/{corner}" if corner else None)
        # Through Node: mypy names an inherited method after the subclass, which rclpy's
        # untyped_calls_exclude does not cover; this is the same logger object.
        self.log: RcutilsLogger = Node.get_logger(self)
        self.lockstep: LockstepParams = declare_simulator(self)
        values = read_parameters(self)
        self.values = values
        self.scenario = scenario_from_parameters(values)
        self.plant: PlantParams = build_group(PlantParams, "plant", values)
        self.sensor = TravelSensor(build_group(SensorParams, "sensor", values), self.scenario.rate_hz,
                                   self.plant.travel_offset(self.scenario.corner))
        self.corner = str(values["corner"])
        self.streams = str(values["streams"])
        if self.streams not in ("corner", "vehicle"):
            raise ParameterError("streams", self.streams, "'corner' or 'vehicle'")
        self.wait_for = [str(w) for w in (values["wait_for"] or [])]
        self.stream = self._stream(float(values["wheelbase"]))
        rate = self.scenario.rate_hz
        self._state_every = max(1, round(rate / float(values["ground_truth_state_rate_hz"])))
        self._friction_every = max(1, round(rate / float(values["friction_rate_hz"])))
        self._with_effort = self.scenario.suspension.mode is not SuspensionMode.PASSIVE
        self.with_effort = self._with_effort
        #: With ``streams: vehicle``, the simulation's publishers of every corner's streams (set by it).
        self.vehicle_publishers: list[Publisher] = []

        per_corner = self.streams == "corner"  # else the simulation publishes every corner's samples together
        # Data publishers: in a composed process they serve its subscriptions directly (rz_ros.local_bus).
        self._travel_pub = self._data_publisher(JointState, topics.TRAVEL, SAMPLE_QOS) if per_corner else None
        self._truth_pub = (self._data_publisher(WrenchStamped, topics.TRUE_NORMAL_REACTION, SAMPLE_QOS)
                           if per_corner else None)
        self._state_pub = self._data_publisher(JointState, topics.TRUE_STATE, WINDOW_QOS) if per_corner else None
        self._friction_pub = self._data_publisher(Vector3Stamped, topics.FRICTION, WINDOW_QOS) if per_corner else None
        self._init_accelerometer()
        self._frame = f"{self.corner}_contact".encode()
        self._encode_travel = joint_state_encoder(b"", f"{self.corner}_suspension".encode())
        self._encode_truth = wrench_stamped_encoder(self._frame)
        self._encode_state = state_encoder([self.corner])
        self.samples = CornerSamples(self.stream, self.sensor, self._accelerometer, self._with_effort,
                                     self._state_every, self._friction_every, self._body_accelerometer)
        self.start_ns = 0
        self.step_ns = round(1e9 / rate)
        #: Set by the simulation: the drive is over and the node may go (run_node's end), and its exit status.
        self.finished = False
        self.exit_code = 0

    def _init_accelerometer(self) -> None:
        """The optional accelerometers, sensor_msgs/Imu at the sample rate: the unsprung mass' on unsprung/imu
        (frame ``<corner>_unsprung``, the wheel carrier) and the body's on body/imu (``<corner>_body``, the
        sprung side above the corner).

        REP 103 axes, z up; only linear_acceleration.z is measured (specific force, +g at rest), the rest
        is marked unknown.
        """
        declare_dataclass(self, AccelerometerParams(), "accelerometer", read_only=True)
        declare_dataclass(self, BodyAccelerometerParams(), "body_accelerometer", read_only=True)
        values = read_parameters(self)
        params: AccelerometerParams = build_group(AccelerometerParams, "accelerometer", values)
        body: BodyAccelerometerParams = build_group(BodyAccelerometerParams, "body_accelerometer", values)
        rate, gravity = self.scenario.rate_hz, self.scenario.corner.gravity
        self._accelerometer = Accelerometer(params, rate, gravity) if params.enabled else None
        self._body_accelerometer = Accelerometer(body, rate, gravity) if body.enabled else None
        self._imu_pub = self._data_publisher(Imu, topics.UNSPRUNG_IMU, SAMPLE_QOS) if params.enabled else None
        self._body_pub = self._data_publisher(Imu, topics.BODY_IMU, SAMPLE_QOS) if body.enabled else None
        self._imu_frame = f"{self.corner}_unsprung".encode()
        self._body_frame = f"{self.corner}_body".encode()

    def _data_publisher(self, msg_type: Any, topic: str, qos: Any) -> Any:
        return local_bus.wrap(self.create_publisher(msg_type, topic, qos))

    def _stream(self, wheelbase: float) -> CornerStream:
        scenario, offset = corner_scenario(self.scenario, self.corner, wheelbase)
        return CornerStream(scenario, terrain_for(scenario), offset=offset, plant=self.plant)

    def ready(self) -> bool:
        """``wait_for`` is met: each listed topic has its count of subscribers."""
        own = {p.topic_name: p for p in (self._travel_pub, self._truth_pub, self._state_pub, self._friction_pub,
                                         self._imu_pub, self._body_pub, *self.vehicle_publishers) if p is not None}
        for entry in self.wait_for:
            topic, _, count = entry.rpartition(":")
            name = self.resolve_topic_name(topic)
            # On our own topics, readers matched to our writer (the graph can list a subscription
            # before its reader is matched, and what is published meanwhile never reaches it);
            # on others' topics (an observer's output), the graph's count.
            found = own[name].get_subscription_count() if name in own else local_bus.count_subscribers(self, name)
            if found < int(count):
                return False
        return True

    def publish_sample(self, k: int) -> None:
        """Publish everything sample ``k`` (the next one) publishes, stamped ``start_ns + k * step_ns``."""
        sample = self.samples.next(k)
        stamp_ns = self.start_ns + k * self.step_ns
        sec, nanosec = divmod(stamp_ns, 1_000_000_000)
        assert self._truth_pub and self._travel_pub and self._state_pub and self._friction_pub, "streams: corner"
        # Sample-rate messages go out as serialized bytes: no message objects on the hot path. The friction
        # window goes first: the monitor applies it from the R_z of its stamp on, and that R_z comes a hop later
        # (through the observer). The accelerometer goes before the travel, so a fusing observer has the pair.
        if sample.friction is not None:
            self._friction_pub.publish(encode_vector3_stamped(sec, nanosec, self._frame, *sample.friction))
        self._publish_imu(sec, nanosec, sample.accel, sample.body_accel)
        if sample.reading is not None:
            self._travel_pub.publish(self._encode_travel(sec, nanosec, sample.reading, sample.effort))
        self._truth_pub.publish(self._encode_truth(sec, nanosec, sample.truth))
        if sample.state is not None:
            position, velocity, effort = sample.state
            self._state_pub.publish(self._encode_state(sec, nanosec, position, effort, velocity))

    def sample_values(self, k: int) -> SampleValues:
        """Sample ``k``'s values, for a simulation that publishes every corner together (``streams: vehicle``).

        The accelerometers, if enabled, are still published here, on this corner's own topics.
        """
        sample = self.samples.next(k)
        self._publish_imu(*divmod(self.start_ns + k * self.step_ns, 1_000_000_000), sample.accel, sample.body_accel)
        return SampleValues(sample.reading, sample.effort, sample.truth, sample.friction, sample.state)

    def _publish_imu(self, sec: int, nanosec: int, accel: float | None, body: float | None) -> None:
        if accel is not None and self._imu_pub is not None and self._accelerometer is not None:
            variance = self._accelerometer.variance
            self._imu_pub.publish(encode_imu_accel_z(sec, nanosec, self._imu_frame, accel, variance))
        if body is not None and self._body_pub is not None and self._body_accelerometer is not None:
            variance = self._body_accelerometer.variance
            self._body_pub.publish(encode_imu_accel_z(sec, nanosec, self._body_frame, body, variance))


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run sim_publisher corner_sim``."""
    return run_node(Simulation(CornerSim).corner, args)


if __name__ == "__main__":
    raise SystemExit(main())
