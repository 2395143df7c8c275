"""monitor: compares each R_z sample with its live boundaries and raises margin alarms on /diagnostics.

The node decodes each R_z, its 1-sigma and each peak-friction message and hands them to
:class:`rz_model.pipelines.monitor_pipeline.MonitorPipeline`, which gives the windows to publish and
says when the diagnostics must go out.

A managed node (:mod:`rz_ros.lifecycle`): configure builds the pipeline and the publishers,
activate subscribes; with ``autostart`` (the default) it starts active. In lockstep it follows
its observer's progress (``observer/progress``) and judges the silence of R_z on it, and takes
each R_z only once its sigma and the friction up to its stamp are in
(:class:`rz_model.pipelines.stamp_join.StampJoin`), so that the machine's load cannot reorder the join.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from geometry_msgs.msg import Vector3Stamped, WrenchStamped

from rz_cdr.codec import CdrError, decode_vector3_stamped, decode_wrench_z, encode_vector3_stamped
from rz_model.config import scenario_from_parameters
from rz_model.monitoring.alarms import AlarmParams
from rz_model.parameters.params import Range
from rz_model.physics.scenario import Scenario
from rz_model.pipelines.monitor_pipeline import PEAK_FRICTION_RANGE, MonitorPipeline
from rz_model.pipelines.stamp_join import Released, StampJoin
from rz_model.reference.reference_db import reference_warn_fractions
from rz_monitor.reset_service import offer_reset_alarms
from rz_ros import topics
from rz_ros.diagnostics import StatusReport
from rz_ros.lifecycle import ManagedNode
from rz_ros.parameters import declare_dataclass, declare_scenario, declare_settings
from rz_ros.qos import SAMPLE_QOS, WINDOW_QOS
from rz_ros.spin import run_node
from rz_ros.timers import steady_timer

_NS = 1_000_000_000


def _reference_warn(path: str, scenario: Scenario) -> dict[str, float]:
    """The WARN fractions from a reference database (the node's one call into it, in :meth:`Monitor._build`)."""
    return reference_warn_fractions(path, scenario)


class Monitor(ManagedNode[MonitorPipeline]):
    """Margins to W_s, R_z^min and 0.2 R_z,s per sample; worst case per window; alarms with their levels."""

    def __init__(self, corner: str | None = None) -> None:
        self._join: StampJoin | None = None  # lockstep: the inputs in stamp order (set on activate)
        self._side_publishers = (False, False)  # whether the sigma and the friction topic have a publisher
        super().__init__("monitor", corner, upstream=("observer/progress",))
        declare_scenario(self, groups=("corner", "tire", "soil", "traction", "terrain", "suspension"))
        declare_dataclass(self, AlarmParams(), "alarm")
        declare_settings(self, (
            ("margins_rate_hz", 50.0, "rate of margins and limits [Hz], at most rate_hz; each carries the worst "
             "case since the previous one", Range(0.0, 1e5, low_open=True)),
            ("peak_friction_default", 0.0, "mu_px until peak_friction arrives; 0 = terrain.friction_mean if set, "
             "else the soil's Mohr-Coulomb value", PEAK_FRICTION_RANGE),
            ("reference_db", "", "reference-value database (rz sweep); if set, the WARN margins come from its "
             "1-99 % R_z band for this soil, speed and mode", None),
        ))
        self._frame = f"{self.corner}_contact".encode()
        offer_reset_alarms(self, lambda: self.configured, lambda: self.pipeline.release_latches())
        self.watch()  # a runtime change carries a live mu_px, the window and the silence over

    def build(self, values: Mapping[str, Any]) -> MonitorPipeline:
        if values.get("reference_db"):
            values = {**values, **_reference_warn(str(values["reference_db"]), scenario_from_parameters(values))}
        return MonitorPipeline.from_parameters(values, self.now())

    def on_configured(self) -> None:
        self._margins_pub = self.create_data_publisher(Vector3Stamped, topics.MARGINS, WINDOW_QOS)
        self._limits_pub = self.create_data_publisher(Vector3Stamped, topics.LIMITS, WINDOW_QOS)

    def on_activated(self) -> None:
        self._join = StampJoin() if self.lockstep.enabled else None
        # The sigma first: with both ready in one wait, the executor serves them in creation order, so the
        # sigma (published just before its R_z) is held when the R_z it belongs to is joined by stamp.
        self._sigma_sub = self.create_subscription(
            WrenchStamped, topics.NORMAL_REACTION_SIGMA, self._on_sigma, SAMPLE_QOS, raw=True)
        self.while_active(self._sigma_sub)
        self.while_active(self.create_subscription(
            WrenchStamped, topics.NORMAL_REACTION, self._on_reaction, SAMPLE_QOS, raw=True), required=True)
        self._friction_sub = self.create_subscription(
            Vector3Stamped, topics.FRICTION, self._on_friction, WINDOW_QOS, raw=True)
        self.while_active(self._friction_sub)
        self._count_publishers()
        # 0.2 s + one 20 ms tick leaves room for a one-off ~0.3 s DDS stall within the 0.5 s promise.
        self.while_active(steady_timer(self, 0.02, self._check_stale))

    def _on_friction(self, data: bytes) -> None:
        try:
            sec, nanosec, mu_min, _, _ = decode_vector3_stamped(data)
        except CdrError:
            return
        self.pipeline.friction(sec, nanosec, mu_min)
        if self._join is not None:
            self._take(self._join.friction(sec * _NS + nanosec, *self._expected()))

    def _on_sigma(self, data: bytes) -> None:
        try:
            sec, nanosec, sigma = decode_wrench_z(data)
        except CdrError:
            return
        self.pipeline.sigma_sample(sec, nanosec, sigma)
        if self._join is not None:
            self._take(self._join.sigma(sec * _NS + nanosec, *self._expected()))

    def _on_reaction(self, data: bytes) -> None:
        try:
            sec, nanosec, r_z = decode_wrench_z(data)
        except CdrError:
            return
        if self._join is None:
            self._take([Released(sec * _NS + nanosec, r_z)])
        else:
            self._take(self._join.step(sec * _NS + nanosec, r_z, *self._expected()))

    def _expected(self) -> tuple[bool, bool]:
        """Whether to wait for a sigma and a friction window: each once it has begun and while it has a publisher
        (counted on each clock step, not per message)."""
        assert self._join is not None
        sigma, friction = self._side_publishers
        return self._join.sigma_seen and sigma, self._join.friction_ns is not None and friction

    def _count_publishers(self) -> None:
        sigma, friction = self._sigma_sub.get_publisher_count(), self._friction_sub.get_publisher_count()
        self._side_publishers = (sigma > 0, friction > 0)

    def _take(self, samples: list[Released]) -> None:
        for stamp_ns, r_z in samples:
            sec, nanosec = divmod(stamp_ns, _NS)
            window, changed = self.pipeline.step(sec, nanosec, r_z, self.now())
            if window is not None:
                self._margins_pub.publish(encode_vector3_stamped(sec, nanosec, self._frame, *window.margins))
                self._limits_pub.publish(encode_vector3_stamped(sec, nanosec, self._frame, *window.limits))
            if changed:  # at the sample that changed a level: its values go out with it
                self.diagnostics.publish()

    def on_clock(self, now: float) -> None:
        if self._join is not None:
            self._count_publishers()
            self._take(self._join.clock(round(now * _NS), *self._expected()))
        self._check_stale()

    def _check_stale(self) -> None:
        if self.pipeline.check_stale(self.now()):
            self.diagnostics.publish()

    def report(self) -> dict[str, StatusReport]:
        return dict(self.pipeline.report(self.now()))


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run rz_monitor monitor``."""
    return run_node(Monitor, args)


if __name__ == "__main__":
    raise SystemExit(main())
