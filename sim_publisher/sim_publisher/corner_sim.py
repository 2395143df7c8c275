"""corner_sim: the corner model driven over a stochastic terrain, published as a live sensor."""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.impl.rcutils_logger import RcutilsLogger
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.publisher import Publisher
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

from rz_cdr.codec import encode_imu_accel_z, encode_vector3_stamped, joint_state_encoder, wrench_stamped_encoder
from rz_model.accelerometer import Accelerometer, AccelerometerParams
from rz_model.config import scenario_from_parameters
from rz_model.conventions import height_from_paper
from rz_model.dynamics import Trajectory
from rz_model.params import Range, SuspensionMode
from rz_model.plant import PlantParams
from rz_model.scenario import corner_scenario, terrain_for
from rz_model.sensor import SensorParams, TravelSensor
from rz_model.stream import CornerStream
from rz_ros import topics
from rz_ros.parameters import declare_dataclass, declare_scenario, declare_settings, read_parameters
from rz_ros.qos import CLOCK_QOS, SAMPLE_QOS, WINDOW_QOS
from rz_ros.spin import run_node
from rz_ros.stamps import set_stamp
from rz_ros.timers import steady_timer

_LINGER = 0.3  # wall seconds between the last sample and the node's exit
_BLOCK = 250  # samples simulated and serialized at a time: small enough not to stall the 1 kHz stream
# At most this many samples per corner per wake-up. A late wake-up catches up in bursts that stay
# well inside the sample topics' depth (1000, rz_ros.qos): a reader served in the same thread
# (rz graph --layout composed) takes nothing until the burst has been published, and a deeper
# burst would overwrite its own start in that reader's keep-last history.
_MAX_BURST = 200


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


@dataclass
class _StartGate:
    """The common start, and the common wake-up, of the corners one process hosts."""

    nodes: list[CornerSim] = field(default_factory=list)
    wall: float | None = None
    ns: int = 0

    def tick(self) -> None:
        """One wake-up releases every corner's due samples: one timer callback, not one per corner."""
        for node in self.nodes:
            node._tick()


_START = _StartGate()


class CornerSim(Node):
    """Publishes L, the applied damper force and the ground truth of one corner."""

    def __init__(self, corner: str | None = None) -> None:
        super().__init__("corner_sim", namespace=f"/{corner}" if corner else None)
        # Through Node: mypy names an inherited method after the subclass, which rclpy's
        # untyped_calls_exclude does not cover; this is the same logger object.
        self._log: RcutilsLogger = Node.get_logger(self)
        # A running simulation cannot change its scenario, so every parameter is read-only.
        declare_scenario(self, read_only=True)
        declare_dataclass(self, SensorParams(), "sensor", read_only=True)
        declare_dataclass(self, PlantParams(), "plant", read_only=True)  # the true plant; the observer never sees it
        declare_settings(self, (
            ("corner", topics.corner_from_namespace(self.get_namespace()), "corner name: fl, fr, rl or rr", None),
            ("wheelbase", 3.0, "front-to-rear axle distance [m]; rear corners run on the front track",
             Range(0.0, 20.0)),
            ("real_time_factor", 1.0, "simulated seconds per wall second; 0 = as fast as possible",
             Range(0.0, 100.0)),
            ("publish_clock", False, "publish /clock with the sample time", None),
            ("duration", 0.0, "stop after this many simulated seconds; 0 = run until stopped", Range(0.0, 1e7)),
            ("publish_period", 0.01, "wall seconds between wake-ups; the due samples go out together",
             Range(0.0, 1.0, low_open=True)),
            ("ground_truth_state_rate_hz", 100.0, "rate of ground_truth/state [Hz]", Range(0.0, 1e5, low_open=True)),
            ("friction_rate_hz", 100.0, "rate of peak_friction, each carrying its window's min/mean/max [Hz]",
             Range(0.0, 1e5, low_open=True)),
            ("start_delay", 0.3, "wall seconds to wait after wait_for is met", Range(0.0, 60.0)),
        ), read_only=True)
        self.declare_parameter("wait_for", Parameter.Type.STRING_ARRAY, ParameterDescriptor(
            description="'topic:count' entries; start once each topic has that many subscribers", read_only=True))
        values = read_parameters(self)
        self.scenario = scenario_from_parameters(values)
        sensor = {f.name: values[f"sensor.{f.name}"] for f in dataclasses.fields(SensorParams)}
        self.sensor = TravelSensor(SensorParams(**sensor), self.scenario.rate_hz)
        self.plant = PlantParams(**{f.name: values[f"plant.{f.name}"] for f in dataclasses.fields(PlantParams)})
        self.corner = str(values["corner"])
        self._wait_for = [str(w) for w in (values["wait_for"] or [])]
        self._rtf = float(values["real_time_factor"])
        self._period = float(values["publish_period"])
        self._total = round(float(values["duration"]) * self.scenario.rate_hz) or None
        self._start_delay = float(values["start_delay"])
        self._publish_clock = bool(values["publish_clock"])
        self.stream = self._stream(float(values["wheelbase"]))
        rate = self.scenario.rate_hz
        self._dt_ns = round(1e9 / rate)
        self._state_every = max(1, round(rate / float(values["ground_truth_state_rate_hz"])))
        self._friction_every = max(1, round(rate / float(values["friction_rate_hz"])))
        self._with_effort = self.scenario.suspension.mode is not SuspensionMode.PASSIVE

        self._travel_pub = self.create_publisher(JointState, topics.TRAVEL, SAMPLE_QOS)
        self._truth_pub = self.create_publisher(WrenchStamped, topics.TRUE_NORMAL_REACTION, SAMPLE_QOS)
        self._state_pub = self.create_publisher(JointState, topics.TRUE_STATE, WINDOW_QOS)
        self._friction_pub = self.create_publisher(Vector3Stamped, topics.FRICTION, WINDOW_QOS)
        self._clock_pub = self.create_publisher(Clock, topics.CLOCK, CLOCK_QOS) if self._publish_clock else None
        self._init_accelerometer()
        self._joint = f"{self.corner}_suspension".encode()
        self._frame = f"{self.corner}_contact".encode()
        self._encode_travel = joint_state_encoder(b"", self._joint)
        self._encode_truth = wrench_stamped_encoder(self._frame)
        self._state_names = [f"{self.corner}_sprung", f"{self.corner}_unsprung", f"{self.corner}_ground"]
        self._friction_window: list[float] = []
        self._queue: _Block | None = None
        self._queue_index = 0
        self._sent = 0
        self._matched_at: float | None = None
        self._start_wall: float | None = None
        self._start_ns = 0
        self.finished = False
        self._done_at: float | None = None
        _START.nodes.append(self)
        if len(_START.nodes) == 1:  # the process's first corner carries the wake-up of them all
            steady_timer(self, self._period, _START.tick)

    def _init_accelerometer(self) -> None:
        """The optional unsprung-mass accelerometer: sensor_msgs/Imu on unsprung/imu at the sample rate.

        Frame ``<corner>_unsprung`` (the wheel carrier, REP 103 axes, z up); only
        linear_acceleration.z is measured (specific force, +g at rest), the rest is marked unknown.
        """
        declare_dataclass(self, AccelerometerParams(), "accelerometer", read_only=True)
        fields = ("enabled", "noise_density", "bias", "seed")
        values = {k: self.get_parameter(f"accelerometer.{k}").value for k in fields}
        params = AccelerometerParams(**values)
        self._accelerometer = (Accelerometer(params, self.scenario.rate_hz, self.scenario.corner.gravity)
                               if params.enabled else None)
        self._imu_pub = self.create_publisher(Imu, topics.UNSPRUNG_IMU, SAMPLE_QOS) if params.enabled else None
        self._imu_frame = f"{self.corner}_unsprung".encode()

    def _stream(self, wheelbase: float) -> CornerStream:
        scenario, offset = corner_scenario(self.scenario, self.corner, wheelbase)
        return CornerStream(scenario, terrain_for(scenario), offset=offset, plant=self.plant)

    def _ready(self) -> bool:
        own = {p.topic_name: p for p in (self._travel_pub, self._truth_pub, self._state_pub, self._friction_pub,
                                         self._imu_pub) if p is not None}
        for entry in self._wait_for:
            topic, _, count = entry.rpartition(":")
            name = self.resolve_topic_name(topic)
            # On our own topics, readers matched to our writer (the graph can list a subscription
            # before its reader is matched, and what is published meanwhile never reaches it);
            # on others' topics (an observer's output), the graph's count.
            found = own[name].get_subscription_count() if name in own else self.count_subscribers(name)
            if found < int(count):
                return False
        if self._matched_at is None:
            self._matched_at = time.monotonic()
        return time.monotonic() - self._matched_at >= (self._start_delay if self._wait_for else 0.0)

    def _tick(self) -> None:
        if self._done_at is not None:
            # Linger a moment so the last best-effort /clock and the writers' last samples leave
            # before the process does.
            self.finished = time.monotonic() - self._done_at >= _LINGER
            return
        if self._start_wall is None:
            self._ready_now = self._ready()
            # Corners hosted in one process start together, so their stamps share one grid.
            if not all(getattr(n, "_ready_now", False) for n in _START.nodes):
                return
            if _START.wall is None:
                _START.wall, _START.ns = time.monotonic(), time.time_ns()
            self._start_wall, self._start_ns = _START.wall, _START.ns
            self._log.info(f"publishing {self.corner} at {self.scenario.rate_hz:g} Hz")
        if self._rtf > 0.0:
            due = int((time.monotonic() - self._start_wall) * self._rtf * self.scenario.rate_hz) + 1
        else:
            due = self._sent + _MAX_BURST
        if self._total is not None:
            due = min(due, self._total)
        for _ in range(min(due - self._sent, _MAX_BURST)):
            self._publish_sample()
        if self._clock_pub is not None and self._sent:
            clock = Clock()
            set_stamp(clock.clock, self._start_ns + (self._sent - 1) * self._dt_ns)
            self._clock_pub.publish(clock)
        if self._total is not None and self._sent >= self._total:
            self._log.info(f"published {self._sent} samples; done")
            self._done_at = time.monotonic()

    def _publish_sample(self) -> None:
        if self._queue is None or self._queue_index >= self._queue.length:
            self._queue = self._prepare_block()
            self._queue_index = 0
        for publisher, message in self._sample_messages(self._queue, self._queue_index):
            publisher.publish(message)
        self._queue_index += 1
        self._sent += 1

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
        stamp_ns = self._start_ns + k * self._dt_ns
        sec, nanosec = divmod(stamp_ns, 1_000_000_000)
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
            out.append((self._friction_pub, encode_vector3_stamped(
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
    return run_node(CornerSim, args)


if __name__ == "__main__":
    raise SystemExit(main())
