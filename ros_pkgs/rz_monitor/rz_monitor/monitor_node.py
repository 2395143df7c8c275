"""monitor: compares each R_z sample with its live boundaries and raises margin alarms on /diagnostics."""

from __future__ import annotations

import math
import time
from pathlib import Path

from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from rclpy.node import Node

from rz_cdr.codec import CdrError, decode_vector3_stamped, decode_wrench_z, encode_vector3_stamped
from rz_model.alarms import BOUNDARIES, AlarmParams, Level, describe
from rz_model.boundaries import BoundaryTable
from rz_model.config import build_group, scenario_from_parameters
from rz_model.errors import ParameterError
from rz_model.params import Range
from rz_model.monitor import MarginMonitor, MonitorSample, WorstCase
from rz_model.scenario import Scenario, static_peak_friction
from rz_ros import topics
from rz_ros.diagnostics import DiagnosticsPublisher, StatusReport
from rz_ros.parameters import (
    declare_dataclass,
    declare_scenario,
    declare_settings,
    read_parameters,
    watch_parameters,
)
from rz_ros.qos import SAMPLE_QOS, WINDOW_QOS
from rz_ros.spin import run_node

TASKS = {"bearing": "bearing capacity", "traction": "traction", "steering": "steering"}


def _reference_warn(path: str, scenario: Scenario) -> dict[str, float]:
    from rz_model.reference_db import reference_warn_fractions

    return reference_warn_fractions(path, scenario)


class Monitor(Node):
    """Margins to W_s, R_z^min and 0.2 R_z,s per sample; worst case per window; alarms with their levels."""

    def __init__(self, corner: str | None = None) -> None:
        super().__init__("monitor", namespace=f"/{corner}" if corner else None)
        declare_scenario(self, groups=("corner", "tire", "soil", "traction", "terrain", "suspension"))
        declare_dataclass(self, AlarmParams(), "alarm")
        declare_settings(self, (
            ("margins_rate_hz", 50.0, "rate of margins and limits [Hz], at most rate_hz; each carries the worst "
             "case since the previous one", Range(0.0, 1e5, low_open=True)),
            ("peak_friction_default", 0.0, "mu_px until peak_friction arrives; 0 = the soil's Mohr-Coulomb value",
             Range(0.0, 3.0)),
            ("reference_db", "", "reference-value database (rz sweep); if set, the WARN margins come from its "
             "1-99 % R_z band for this soil, speed and mode", None),
        ))
        self.corner = topics.corner_from_namespace(self.get_namespace())
        self._friction_seen = False
        self._configure(self._build(read_parameters(self)))
        self._window = WorstCase()
        self._last: MonitorSample | None = None
        self._last_input = time.monotonic()
        self._stale = True  # no input yet
        self._margins_pub = self.create_publisher(Vector3Stamped, topics.MARGINS, WINDOW_QOS)
        self._limits_pub = self.create_publisher(Vector3Stamped, topics.LIMITS, WINDOW_QOS)
        self._frame = f"{self.corner}_contact".encode()
        self.diagnostics = DiagnosticsPublisher(self, self.corner, self._report)
        self.create_subscription(WrenchStamped, topics.NORMAL_REACTION, self._on_reaction, SAMPLE_QOS, raw=True)
        self.create_subscription(Vector3Stamped, topics.FRICTION, self._on_friction, WINDOW_QOS, raw=True)
        # 0.2 s + one 20 ms tick leaves room for a one-off ~0.3 s DDS stall within the 0.5 s promise.
        self.create_timer(0.02, self._check_stale)
        watch_parameters(self, self._build, self._configure)

    def _build(self, values: dict) -> tuple[MarginMonitor, float, int]:
        scenario = scenario_from_parameters(values)
        table = BoundaryTable(scenario.corner, scenario.tire, scenario.soil, scenario.traction)
        if values.get("reference_db"):
            values = {**values, **_reference_warn(str(values["reference_db"]), scenario)}
        monitor = MarginMonitor(table, build_group(AlarmParams, "alarm", values), scenario.rate_hz)
        mu = float(values["peak_friction_default"]) or static_peak_friction(scenario)
        margins_rate = float(values["margins_rate_hz"])
        if not 0.0 < margins_rate <= scenario.rate_hz:
            raise ParameterError("margins_rate_hz", margins_rate, f"in (0, rate_hz = {scenario.rate_hz:g}]")
        return monitor, mu, max(1, int(round(scenario.rate_hz / margins_rate)))

    def _configure(self, built: tuple[MarginMonitor, float, int]) -> None:
        self.monitor, default_mu, self._every = built
        if not self._friction_seen:  # a live mu_px survives a parameter change
            self._mu = default_mu

    def _on_friction(self, data: bytes) -> None:
        try:
            _, _, mu_min, _, _ = decode_vector3_stamped(data)
        except CdrError:
            return
        if math.isfinite(mu_min) and mu_min > 0.0:
            self._mu = mu_min  # the window's minimum: the conservative choice
            self._friction_seen = True

    def _on_reaction(self, data: bytes) -> None:
        try:
            sec, nanosec, r_z = decode_wrench_z(data)
        except CdrError:
            return
        if not math.isfinite(r_z):
            return
        self._last_input = time.monotonic()
        before = self._last.levels if self._last is not None else None
        sample = self.monitor.step(r_z, self._mu)
        self._last = sample
        self._window.add(sample)
        if self._window.count >= self._every:
            margins, limits = self._window.take()
            self._margins_pub.publish(encode_vector3_stamped(sec, nanosec, self._frame, *margins))
            self._limits_pub.publish(encode_vector3_stamped(sec, nanosec, self._frame, *limits))
        if self._stale or sample.levels != before:
            self._stale = False
            self.diagnostics.publish()

    def _check_stale(self) -> None:
        idle = time.monotonic() - self._last_input
        if not self._stale and idle > self.monitor.alarm_params.stale_timeout:
            self._stale = True
            for alarm in self.monitor.alarms.values():  # levels restart from OK when input returns
                alarm.reset()
            self.diagnostics.publish()

    def _report(self) -> dict[str, StatusReport]:
        out: dict[str, StatusReport] = {}
        s = self._last
        for i, boundary in enumerate(BOUNDARIES):
            if self._stale or s is None:
                idle = time.monotonic() - self._last_input
                out[TASKS[boundary]] = (Level.STALE, f"no normal_reaction input for {idle:.2f} s", {})
                continue
            out[TASKS[boundary]] = (s.levels[i], describe(boundary, s.levels[i]), {
                "R_z": s.normal_reaction, "W_s": s.bearing_capacity, "R_z_min": s.minimum_reaction,
                "steering_limit": s.steering_limit, "mu_px": s.peak_friction,
                "bearing_margin": s.margins[0], "traction_margin": s.margins[1], "steering_margin": s.margins[2]})
        return out


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run rz_monitor monitor``."""
    return run_node(Monitor, args)


if __name__ == "__main__":
    raise SystemExit(main())
