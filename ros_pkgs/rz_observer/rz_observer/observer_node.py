"""observer: turns each suspension-travel sample into an R_z estimate (eq 15 or 19).

Samples are judged by :class:`rz_model.input_guard.TravelInputGuard` first: a refused sample
is never estimated from, a dropout or rate change restarts the estimate, and only settled,
plausible estimates go out. What was wrong is on ``/diagnostics`` as "observer: travel input".
"""

from __future__ import annotations

import time

from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState

from rz_cdr.codec import CdrError, decode_joint_state, encode_wrench_stamped
from rz_model.alarms import Level
from rz_model.config import build_group
from rz_model.input_guard import Fault, InputHealth, InputLimits, TravelInputGuard, Verdict, select_joint
from rz_model.observer import EstimatorParams, NormalReactionObserver
from rz_model.params import CornerParams, SuspensionMode
from rz_ros import topics
from rz_ros.diagnostics import DiagnosticsPublisher, StatusReport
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
        declare_dataclass(self, InputLimits(), "input")
        corner = topics.corner_from_namespace(self.get_namespace())
        declare_settings(self, (
            ("joint_name", f"{corner}_suspension", "JointState entry carrying the travel", None),
            ("frame_id", f"{corner}_contact", "frame of the published wrench (z up at the contact patch)", None),
        ), read_only=True)
        self._frame = str(self.get_parameter("frame_id").value).encode()
        self._joint = str(self.get_parameter("joint_name").value)
        self._configure(self._build(read_parameters(self)))
        self._publisher = self.create_publisher(WrenchStamped, topics.NORMAL_REACTION, SAMPLE_QOS)
        self._level, self._fault, self._published_at = Level.STALE, None, 0.0
        self.diagnostics = DiagnosticsPublisher(self, corner, self._report)
        # Raw in, raw out: decoding and encoding the fixed layouts ourselves is several times cheaper.
        self.create_subscription(JointState, topics.TRAVEL, self._on_travel, SAMPLE_QOS, raw=True)
        self.create_timer(0.25, self._check_level)  # staleness and the end of a fault's hold
        watch_parameters(self, self._build, self._configure)

    @staticmethod
    def _build(values: dict) -> tuple[NormalReactionObserver, InputLimits]:
        observer = NormalReactionObserver(
            build_group(CornerParams, "corner", values), SuspensionMode.parse(values["suspension.mode"]),
            build_group(EstimatorParams, "estimator", values), float(values["rate_hz"]))
        return observer, build_group(InputLimits, "input", values)

    def _configure(self, built: tuple[NormalReactionObserver, InputLimits]) -> None:
        self.observer, limits = built
        previous = getattr(self, "guard", None)
        self.guard = TravelInputGuard(limits, self.observer.rate_hz)
        if previous is not None and previous.rate_hz == self.guard.rate_hz:
            self.guard.continue_from(previous)  # the stamp checks go on across a parameter change
        self._needs_force = self.observer.mode is not SuspensionMode.PASSIVE
        if not hasattr(self, "health"):
            self.health = InputHealth(limits)
        self.health.limits = limits  # a reconfiguration keeps the record

    def _on_travel(self, data: bytes) -> None:
        now = time.monotonic()
        try:
            sec, nanosec, names, position, _, effort = decode_joint_state(data)
        except CdrError as err:
            return self._refuse(Verdict(False, False, Fault.MALFORMED, str(err)), now)
        if nanosec >= 1_000_000_000:
            return self._refuse(Verdict(False, False, Fault.MALFORMED, f"stamp nanosec {nanosec} >= 1e9"), now)
        picked = select_joint(names, position, effort, self._joint, self._needs_force)
        if isinstance(picked, Verdict):
            return self._refuse(picked, now)
        verdict = self.guard.check(sec * 1_000_000_000 + nanosec, *picked)
        if not verdict.use:
            return self._refuse(verdict, now)
        self.health.accept(now)
        if verdict.restart:
            self.observer.reset()
            self._refuse(verdict, now)
        r_z, trusted = self.observer.step(*picked)
        if not trusted:
            return None
        plausible = self.guard.check_estimate(r_z, self.observer.static_reaction)
        if plausible.fault is not None:
            self.observer.reset()
            return self._refuse(plausible, now)
        self._publisher.publish(encode_wrench_stamped(sec, nanosec, self._frame, r_z))
        self.health.published += 1
        if self._level is not Level.OK:
            self._check_level()
        return None

    def _refuse(self, verdict: Verdict, now: float) -> None:
        self.health.fault(verdict, now)
        self._check_level()

    def _check_level(self) -> None:
        """Publish at once (at most 20 times a second) when the level or the kind of fault changes."""
        now = time.monotonic()
        level = self.health.level(now, self._settling())
        fault = self.health.last_fault[0] if self.health.last_fault is not None else None
        if (level is not self._level or fault is not self._fault) and now - self._published_at >= 0.05:
            self._level, self._fault, self._published_at = level, fault, now
            self.diagnostics.publish()

    def _settling(self) -> bool:
        return self.observer.samples_since_reset <= self.observer.settle_samples

    def _report(self) -> dict[str, StatusReport]:
        level, message = self.health.status(time.monotonic(), self._settling())
        return {"travel input": (level, message, {**self.health.values(), "off-grid stamps": self.guard.jitter})}


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run rz_observer observer``."""
    return run_node(Observer, args)


if __name__ == "__main__":
    raise SystemExit(main())
