"""corner_sim: the corner model driven over a stochastic terrain, published as a live sensor.

One node per corner; the corners of a process are driven together by
:class:`sim_publisher.simulation.Simulation` (one start, one wake-up, one ``/clock`` and, in
lockstep, one gate), which calls :meth:`CornerSim.publish_sample` for each sample.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.impl.rcutils_logger import RcutilsLogger
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.publisher import Publisher
from sensor_msgs.msg import Imu, JointState

from rz_cdr.codec import encode_imu_accel_z, encode_vector3_stamped, joint_state_encoder, wrench_stamped_encoder
from rz_model.config import build_group, scenario_from_parameters
from rz_model.errors import ParameterError
from rz_model.parameters.conventions import height_from_paper
from rz_model.parameters.params import Range, SuspensionMode
from rz_model.physics.accelerometer import Accelerometer, AccelerometerParams
from rz_model.physics.dynamics import Trajectory
from rz_model.physics.plant import PlantParams
from rz_model.physics.scenario import corner_scenario, terrain_for
from rz_model.physics.sensor import SensorParams, TravelSensor
from rz_model.physics.stream import CornerStream
from rz_ros import topics
from rz_ros.lockstep import LockstepParams, declare_lockstep
from rz_ros.parameters import declare_dataclass, declare_scenario, declare_settings, read_parameters
from rz_ros.qos import SAMPLE_QOS, WINDOW_QOS
from rz_ros.spin import run_node
from rz_ros.stamps import set_stamp
from sim_publisher.simulation import Simulation
from sim_publisher.vehicle_streams import SampleValues

__all__ = ["CornerSim", "main"]

_BLOCK = 250  # samples simulated and serialized at a time: small enough not to stall the 1 kHz stream


class _Block(NamedTuple):
    """A simulated block, waiting to be published sample by sample."""

    first: int
    length: int
    trajectory: Trajectory
    height: np.ndarray
    measured: list[float | None]
    truth: list[float]
    effort: list[float] | list[None]
    friction: list[float]
    accel: list[float] | None


class CornerSim(Node):
    """Publishes L, the applied damper force and the ground truth of one corner."""

    def __init__(self, corner: str | None = None) -> None:
        super().__init__("corner_sim", namespace=f"/{corner}" if corner else None)
        # Through Node: mypy names an inherited method after the subclass, which rclpy's
        # untyped_calls_exclude does not cover; this is the same logger object.
        self.log: RcutilsLogger = Node.get_logger(self)
        # A running simulation cannot change its scenario, so every parameter is read-only.
        declare_scenario(self, read_only=True)
        declare_dataclass(self, SensorParams(), "sensor", read_only=True)
        declare_dataclass(self, PlantParams(), "plant", read_only=True)  # the true plant; the observer never sees it
        self.lockstep: LockstepParams = declare_lockstep(self)
        declare_settings(self, (
            ("corner", topics.corner_from_namespace(self.get_namespace()), "corner name: fl, fr, rl or rr", None),
            ("wheelbase", 3.0, "front-to-rear axle distance [m]; rear corners run on the front track",
             Range(0.0, 20.0)),
            ("real_time_factor", 1.0, "simulated seconds per wall second; 0 = as fast as possible (in lockstep: "
             "as fast as the consumers allow)", Range(0.0, 100.0)),
            ("publish_clock", False, "publish /clock with the sample time (always in lockstep)", None),
            ("duration", 0.0, "stop after this many simulated seconds; 0 = run until stopped", Range(0.0, 1e7)),
            ("publish_period", 0.01, "wall seconds between wake-ups; the due samples go out together",
             Range(0.0, 1.0, low_open=True)),
            ("ground_truth_state_rate_hz", 100.0, "rate of ground_truth/state [Hz]", Range(0.0, 1e5, low_open=True)),
            ("friction_rate_hz", 100.0, "rate of peak_friction, each carrying its window's min/mean/max [Hz]",
             Range(0.0, 1e5, low_open=True)),
            ("start_delay", 0.3, "wall seconds to wait after wait_for is met", Range(0.0, 60.0)),
            ("streams", "corner", "'corner': each corner's topics in its namespace; 'vehicle': every corner in one "
             "message per stream (/joint_states, /vehicle/ground_truth/*, /vehicle/peak_friction)", None),
        ), read_only=True)
        for name, doc in (("wait_for", "'topic:count' entries; start once each topic has that many subscribers"),
                          ("lockstep.consumers", "fully qualified names of the nodes the simulator waits for in "
                           "lockstep, upstream first (each publishes <name>/progress)")):
            self.declare_parameter(name, Parameter.Type.STRING_ARRAY,
                                   ParameterDescriptor(description=doc, read_only=True))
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
        self._travel_pub = self.create_publisher(JointState, topics.TRAVEL, SAMPLE_QOS) if per_corner else None
        self._truth_pub = (self.create_publisher(WrenchStamped, topics.TRUE_NORMAL_REACTION, SAMPLE_QOS)
                           if per_corner else None)
        self._state_pub = self.create_publisher(JointState, topics.TRUE_STATE, WINDOW_QOS) if per_corner else None
        self._friction_pub = self.create_publisher(Vector3Stamped, topics.FRICTION, WINDOW_QOS) if per_corner else None
        self._init_accelerometer()
        self._frame = f"{self.corner}_contact".encode()
        self._encode_travel = joint_state_encoder(b"", f"{self.corner}_suspension".encode())
        self._encode_truth = wrench_stamped_encoder(self._frame)
        self._state_names = [f"{self.corner}_sprung", f"{self.corner}_unsprung", f"{self.corner}_ground"]
        self._friction_window: list[float] = []
        # The first block now, before any sample is due: its simulation loads what it needs (scipy.signal, ~2 s)
        # while the graph is still starting, not in the middle of the first wake-ups.
        self._queue: _Block | None = self._prepare_block()
        self._queue_index = 0
        self.start_ns = 0
        self.step_ns = round(1e9 / rate)
        #: Set by the simulation: the drive is over and the node may go (run_node's end), and its exit status.
        self.finished = False
        self.exit_code = 0

    def _init_accelerometer(self) -> None:
        """The optional unsprung-mass accelerometer: sensor_msgs/Imu on unsprung/imu at the sample rate.

        Frame ``<corner>_unsprung`` (the wheel carrier, REP 103 axes, z up); only
        linear_acceleration.z is measured (specific force, +g at rest), the rest is marked unknown.
        """
        declare_dataclass(self, AccelerometerParams(), "accelerometer", read_only=True)
        params: AccelerometerParams = build_group(AccelerometerParams, "accelerometer", read_parameters(self))
        self._accelerometer = (Accelerometer(params, self.scenario.rate_hz, self.scenario.corner.gravity)
                               if params.enabled else None)
        self._imu_pub = self.create_publisher(Imu, topics.UNSPRUNG_IMU, SAMPLE_QOS) if params.enabled else None
        self._imu_frame = f"{self.corner}_unsprung".encode()

    def _stream(self, wheelbase: float) -> CornerStream:
        scenario, offset = corner_scenario(self.scenario, self.corner, wheelbase)
        return CornerStream(scenario, terrain_for(scenario), offset=offset, plant=self.plant)

    def ready(self) -> bool:
        """``wait_for`` is met: each listed topic has its count of subscribers."""
        own = {p.topic_name: p for p in (self._travel_pub, self._truth_pub, self._state_pub, self._friction_pub,
                                         self._imu_pub, *self.vehicle_publishers) if p is not None}
        for entry in self.wait_for:
            topic, _, count = entry.rpartition(":")
            name = self.resolve_topic_name(topic)
            # On our own topics, readers matched to our writer (the graph can list a subscription
            # before its reader is matched, and what is published meanwhile never reaches it);
            # on others' topics (an observer's output), the graph's count.
            found = own[name].get_subscription_count() if name in own else self.count_subscribers(name)
            if found < int(count):
                return False
        return True

    def publish_sample(self, k: int) -> None:
        """Publish everything sample ``k`` (the next one) publishes, stamped ``start_ns + k * step_ns``."""
        for publisher, message in self._sample_messages(self._next_block(k), self._queue_index):
            publisher.publish(message)
        self._queue_index += 1

    def sample_values(self, k: int) -> SampleValues:
        """Sample ``k``'s values, for a simulation that publishes every corner together (``streams: vehicle``).

        The accelerometer, if enabled, is still published here, on this corner's own topic.
        """
        b = self._next_block(k)
        i = self._queue_index
        self._queue_index += 1
        stamp_ns = self.start_ns + k * self.step_ns
        if b.accel is not None and self._imu_pub is not None and self._accelerometer is not None:
            sec, nanosec = divmod(stamp_ns, 1_000_000_000)
            self._imu_pub.publish(encode_imu_accel_z(sec, nanosec, self._imu_frame, b.accel[i],
                                                     self._accelerometer.variance))
        friction = None
        self._friction_window.append(b.friction[i])
        if (k + 1) % self._friction_every == 0:
            w = self._friction_window
            friction = (min(w), sum(w) / len(w), max(w))
            self._friction_window = []
        state = None
        if k % self._state_every == 0:
            up, t = height_from_paper, b.trajectory
            state = ((up(float(t.z_s[i])), up(float(t.z_u[i])), float(b.height[i])),
                     (up(float(t.v_s[i])), up(float(t.v_u[i])), up(float(t.zg_dot[i]))),
                     (up(float(t.a_s[i])), up(float(t.a_u[i])), 0.0))
        return SampleValues(b.measured[i], b.effort[i], b.truth[i], friction, state)

    def _next_block(self, k: int) -> _Block:
        if self._queue is None or self._queue_index >= self._queue.length:
            self._queue = self._prepare_block()
            self._queue_index = 0
        assert self._queue.first + self._queue_index == k, "samples are published in order"
        return self._queue

    def _prepare_block(self) -> _Block:
        """Simulate the next block; its messages are serialized one sample at a time, when due.

        Serializing a whole 250-sample block at once took about 1 ms: a stall that every corner of
        a process met on the same sample, since they share the stamp grid.
        """
        block = self.stream.next_block(_BLOCK)
        traj = block.trajectory
        # The sensor's samples only (every plant sample unless sensor.rate_hz is slower), stamped
        # with their own sample times.
        read_at, readings = self.sensor.sample(traj.travel, block.first_index)
        measured: list[float | None] = [None] * traj.travel.size
        for j, value in zip(read_at.tolist(), readings.tolist(), strict=True):
            measured[j] = value
        truth = traj.normal_reaction.tolist()
        effort = traj.damper_force.tolist() if self._with_effort else [None] * len(truth)
        accel = self._accelerometer.measure(traj.a_u).tolist() if self._accelerometer is not None else None
        return _Block(block.first_index, len(truth), traj, block.height, measured, truth, effort,
                      block.peak_friction.tolist(), accel)

    def _sample_messages(self, b: _Block, i: int) -> list[tuple[Publisher, object]]:
        """Everything sample ``i`` of block ``b`` publishes, serialized."""
        k = b.first + i
        stamp_ns = self.start_ns + k * self.step_ns
        sec, nanosec = divmod(stamp_ns, 1_000_000_000)
        assert self._truth_pub and self._travel_pub and self._state_pub and self._friction_pub, "streams: corner"
        # Sample-rate messages go out as serialized bytes: no message objects on the hot path.
        out: list[tuple[Publisher, object]] = [
            (self._truth_pub, self._encode_truth(sec, nanosec, b.truth[i]))]
        reading = b.measured[i]
        if reading is not None:
            out.insert(0, (self._travel_pub, self._encode_travel(sec, nanosec, reading, b.effort[i])))
        if b.accel is not None and self._imu_pub is not None and self._accelerometer is not None:
            # Before the travel sample, so an observer that fuses both has the pair when the travel arrives.
            out.insert(0, (self._imu_pub, encode_imu_accel_z(
                sec, nanosec, self._imu_frame, b.accel[i], self._accelerometer.variance)))
        if k % self._state_every == 0:
            out.append((self._state_pub, self._state_message(stamp_ns, b.trajectory, b.height, i)))
        self._friction_window.append(b.friction[i])
        if (k + 1) % self._friction_every == 0:
            w = self._friction_window
            # First of all: the monitor applies a window from the R_z of its stamp on, and that R_z comes a hop
            # later (through the observer), so in real time too the window is in before the R_z it precedes.
            out.insert(0, (self._friction_pub, encode_vector3_stamped(
                sec, nanosec, self._frame, min(w), sum(w) / len(w), max(w))))
            self._friction_window = []
        return out

    def _state_message(self, stamp_ns: int, traj: Trajectory, height: np.ndarray, i: int) -> JointState:
        up = height_from_paper  # REP 103: heights and their rates are the negated paper displacements
        msg = JointState(name=self._state_names)
        set_stamp(msg.header.stamp, stamp_ns)
        msg.position = [up(float(traj.z_s[i])), up(float(traj.z_u[i])), float(height[i])]
        msg.velocity = [up(float(traj.v_s[i])), up(float(traj.v_u[i])), up(float(traj.zg_dot[i]))]
        msg.effort = [up(float(traj.a_s[i])), up(float(traj.a_u[i])), 0.0]
        return msg


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run sim_publisher corner_sim``."""
    return run_node(Simulation(CornerSim).corner, args)


if __name__ == "__main__":
    raise SystemExit(main())
