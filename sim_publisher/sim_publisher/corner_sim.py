"""corner_sim: the corner model driven over a stochastic terrain, published as a live sensor."""

from __future__ import annotations

import dataclasses
import time

import numpy as np
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from rz_ros.cdr import encode_joint_state, encode_wrench_stamped
from rz_model.config import scenario_from_parameters
from rz_model.params import SuspensionMode
from rz_model.scenario import terrain_for
from rz_model.sensor import SensorParams, TravelSensor
from rz_model.stream import Block, CornerStream
from rz_ros import topics
from rz_ros.parameters import declare_dataclass, declare_scenario, read_parameters
from rz_ros.qos import CLOCK_QOS, SAMPLE_QOS, WINDOW_QOS
from rz_ros.spin import run_node
from rz_ros.stamps import set_stamp

_BLOCK = 1000  # samples simulated at a time


class CornerSim(Node):
    """Publishes L, the applied damper force and the ground truth of one corner."""

    def __init__(self, corner: str | None = None) -> None:
        super().__init__("corner_sim", namespace=f"/{corner}" if corner else None)
        declare_scenario(self)
        declare_dataclass(self, SensorParams(), "sensor")
        for name, value, text in (
            ("corner", topics.corner_from_namespace(self.get_namespace()), "corner name: fl, fr, rl or rr"),
            ("wheelbase", 3.0, "front-to-rear axle distance [m]; rear corners run on the front track"),
            ("real_time_factor", 1.0, "simulated seconds per wall second; 0 = as fast as possible"),
            ("publish_clock", False, "publish /clock with the sample time"),
            ("duration", 0.0, "stop after this many simulated seconds; 0 = run until stopped"),
            ("publish_period", 0.01, "wall seconds between wake-ups; the due samples go out together"),
            ("ground_truth_state_rate_hz", 100.0, "rate of ground_truth/state [Hz]"),
            ("friction_rate_hz", 100.0, "rate of peak_friction, each carrying its window's min/mean/max [Hz]"),
            ("start_delay", 0.3, "wall seconds to wait after wait_for is met"),
        ):
            self.declare_parameter(name, value, ParameterDescriptor(description=text))
        self.declare_parameter("wait_for", Parameter.Type.STRING_ARRAY, ParameterDescriptor(
            description="'topic:count' entries; start once each topic has that many subscribers"))
        values = read_parameters(self)
        self.scenario = scenario_from_parameters(values)
        self.sensor = TravelSensor(SensorParams(**{k: values[f"sensor.{k}"] for k in ("noise_std", "resolution", "seed")}))
        self.corner = str(values["corner"])
        self._wait_for = [str(w) for w in (values["wait_for"] or [])]
        self._rtf = float(values["real_time_factor"])
        self._period = float(values["publish_period"])
        self._total = int(round(float(values["duration"]) * self.scenario.rate_hz)) or None
        self._start_delay = float(values["start_delay"])
        self._publish_clock = bool(values["publish_clock"])
        self.stream = self._stream(float(values["wheelbase"]))
        rate = self.scenario.rate_hz
        self._dt_ns = int(round(1e9 / rate))
        self._state_every = max(1, int(round(rate / float(values["ground_truth_state_rate_hz"]))))
        self._friction_every = max(1, int(round(rate / float(values["friction_rate_hz"]))))
        self._with_effort = self.scenario.suspension.mode is not SuspensionMode.PASSIVE

        self._travel_pub = self.create_publisher(JointState, topics.TRAVEL, SAMPLE_QOS)
        self._truth_pub = self.create_publisher(WrenchStamped, topics.TRUE_NORMAL_REACTION, SAMPLE_QOS)
        self._state_pub = self.create_publisher(JointState, topics.TRUE_STATE, WINDOW_QOS)
        self._friction_pub = self.create_publisher(Vector3Stamped, topics.FRICTION, WINDOW_QOS)
        self._clock_pub = self.create_publisher(Clock, topics.CLOCK, CLOCK_QOS) if self._publish_clock else None
        self._joint = f"{self.corner}_suspension".encode()
        self._frame = f"{self.corner}_contact".encode()
        self._state = JointState(name=[f"{self.corner}_sprung", f"{self.corner}_unsprung", f"{self.corner}_ground"])
        self._friction = Vector3Stamped()
        self._friction.header.frame_id = f"{self.corner}_contact"
        self._friction_window: list[float] = []
        self._block: Block | None = None
        self._sent = 0
        self._matched_at: float | None = None
        self._start_wall: float | None = None
        self._start_ns = 0
        self.finished = False
        self.create_timer(self._period, self._tick)

    def _stream(self, wheelbase: float) -> CornerStream:
        # Left and right wheels run on their own tracks; a rear wheel follows its front wheel.
        side = 1 if self.corner.endswith("r") else 0
        terrain = dataclasses.replace(self.scenario.terrain, seed=self.scenario.terrain.seed + side)
        profile = terrain_for(dataclasses.replace(self.scenario, terrain=terrain))
        return CornerStream(self.scenario, profile, offset=-wheelbase if self.corner.startswith("r") else 0.0)

    def _ready(self) -> bool:
        for entry in self._wait_for:
            topic, _, count = entry.rpartition(":")
            if self.count_subscribers(self.resolve_topic_name(topic)) < int(count):
                return False
        if self._matched_at is None:
            self._matched_at = time.monotonic()
        return time.monotonic() - self._matched_at >= (self._start_delay if self._wait_for else 0.0)

    def _tick(self) -> None:
        if self.finished:
            return
        if self._start_wall is None:
            if not self._ready():
                return
            self._start_wall = time.monotonic()
            self._start_ns = self.get_clock().now().nanoseconds
            self.get_logger().info(f"publishing {self.corner} at {self.scenario.rate_hz:g} Hz")
        if self._rtf > 0.0:
            due = int((time.monotonic() - self._start_wall) * self._rtf * self.scenario.rate_hz) + 1
        else:
            due = self._sent + 200
        if self._total is not None:
            due = min(due, self._total)
        for _ in range(min(due - self._sent, 2000)):
            self._publish_sample()
        if self._clock_pub is not None and self._sent:
            clock = Clock()
            set_stamp(clock.clock, self._start_ns + (self._sent - 1) * self._dt_ns)
            self._clock_pub.publish(clock)
        if self._total is not None and self._sent >= self._total:
            self.get_logger().info(f"published {self._sent} samples; done")
            self.finished = True

    def _publish_sample(self) -> None:
        block = self._block
        if block is None or self._sent >= block.first_index + block.height.size:
            block = self._block = self.stream.next_block(_BLOCK)
            self._measured = self.sensor.measure(block.trajectory.travel).tolist()
            self._lists = {name: getattr(block.trajectory, name).tolist() for name in (
                "normal_reaction", "damper_force", "z_s", "z_u", "v_s", "v_u", "a_s", "a_u", "zg_dot")}
            self._height = block.height.tolist()
            self._mu = block.peak_friction.tolist()
        i = self._sent - block.first_index
        stamp_ns = self._start_ns + self._sent * self._dt_ns
        lists = self._lists
        sec, nanosec = divmod(stamp_ns, 1_000_000_000)
        effort = lists["damper_force"][i] if self._with_effort else None
        # Sample-rate messages go out as serialized bytes: no message objects on the hot path.
        self._travel_pub.publish(encode_joint_state(sec, nanosec, b"", self._joint, self._measured[i], effort))
        self._truth_pub.publish(encode_wrench_stamped(sec, nanosec, self._frame, lists["normal_reaction"][i]))
        self._friction_window.append(self._mu[i])
        if self._sent % self._state_every == 0:
            # REP 103 (z up): heights and their rates are the negated paper displacements.
            set_stamp(self._state.header.stamp, stamp_ns)
            self._state.position = [-lists["z_s"][i], -lists["z_u"][i], self._height[i]]
            self._state.velocity = [-lists["v_s"][i], -lists["v_u"][i], -lists["zg_dot"][i]]
            self._state.effort = [-lists["a_s"][i], -lists["a_u"][i], 0.0]
            self._state_pub.publish(self._state)
        if (self._sent + 1) % self._friction_every == 0:
            window = self._friction_window
            set_stamp(self._friction.header.stamp, stamp_ns)
            v = self._friction.vector
            v.x, v.y, v.z = min(window), float(np.mean(window)), max(window)
            self._friction_pub.publish(self._friction)
            self._friction_window = []
        self._sent += 1


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run sim_publisher corner_sim``."""
    return run_node(CornerSim, args)


if __name__ == "__main__":
    raise SystemExit(main())
