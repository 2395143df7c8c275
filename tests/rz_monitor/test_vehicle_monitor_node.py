"""The vehicle monitor as a real process, in lockstep: WheelLoads and WheelFriction in, one WheelMargins per
window out, taken by rclpy, equal to the library fed the same; a status per corner and boundary, and the
load balance, on /diagnostics."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from collections.abc import Iterable
from typing import Any

import numpy as np
import pytest
from graph_helpers import Diagnostics, Lockstep, Peer

from rz_model.config import scenario_to_parameters
from rz_model.physics.drive import drive
from rz_model.physics.scenario import Scenario
from rz_model.pipelines.vehicle_monitor import VehicleMonitor
from rz_model.pipelines.vehicle_observer import CornerState

pytestmark = pytest.mark.node

CORNERS = ["fl", "fr", "rl", "rr"]
COUNT = 1000
MS = 1_000_000
OK_BITS = int(CornerState.VALID | CornerState.IN_CONTACT | CornerState.HAS_SIGMA)


def _loads() -> np.ndarray:
    base = Scenario()
    return np.column_stack([drive(dataclasses.replace(base, terrain=dataclasses.replace(base.terrain, seed=50 + k)),
                                  COUNT / 1000).trajectory.normal_reaction[:COUNT] for k in range(4)])


LOADS = _loads()
SIGMA = np.array([140.0, 150.0, 160.0, 170.0])


def _stamp(k: int) -> tuple[int, int]:
    return divmod(10**12 + k * MS, 10**9)


def _state(k: int) -> np.ndarray:
    return np.array([int(CornerState.REFUSED) if c == 2 and 400 <= k < 500 else OK_BITS for c in range(4)],
                    dtype=np.uint8)


def _friction(k: int) -> np.ndarray:
    return np.array([0.3 + 0.01 * c + 0.05 * (k // 100 % 2) for c in range(4)])


DUPLICATE = 605  # this sample's stamp comes twice, the second time every corner refused (a repeated stamp)
REFUSED_ALL = np.full(4, int(CornerState.REFUSED), dtype=np.uint8)


def _oracle() -> list[Any]:
    vehicle = VehicleMonitor.from_parameters(scenario_to_parameters(Scenario()), CORNERS)
    out = []
    for k in range(COUNT):
        sec, nanosec = _stamp(k)
        if k % 10 == 0:
            vehicle.friction(sec, nanosec, _friction(k))
        for state in [_state(k), REFUSED_ALL][:1 + (k == DUPLICATE)]:
            window, _ = vehicle.step(sec, nanosec, LOADS[k], SIGMA, state, k / 1000)
            if window is not None:
                out.append(window)
    return out


def test_margins_per_window_equal_the_library_and_statuses_per_corner(peer: Peer) -> None:
    from rz_interfaces.msg import WheelFriction, WheelLoads, WheelMargins

    from rz_ros.qos import SAMPLE_QOS, WINDOW_QOS

    node = subprocess.Popen([sys.executable, "-m", "rz_monitor.vehicle_monitor_node", "--ros-args",
                             "-p", "lockstep.enabled:=true", "-p", "diagnostic_updater.period:=0.5"],
                            env=peer.env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    got: list[Any] = []
    try:
        peer.node.create_subscription(WheelMargins, "/vehicle/margins", got.append, WINDOW_QOS)
        diagnostics = Diagnostics(peer)
        loads = peer.node.create_publisher(WheelLoads, "/vehicle/normal_reaction", SAMPLE_QOS)
        friction = peer.node.create_publisher(WheelFriction, "/vehicle/peak_friction", WINDOW_QOS)
        step = Lockstep(peer, "/vehicle/observer/progress", "/vehicle/monitor")
        assert peer.spin_until(lambda: loads.get_subscription_count() > 0 and friction.get_subscription_count() > 0,
                               30.0), "no subscription"
        step.ready(0)

        def messages() -> Iterable[tuple[int, None]]:
            for k in range(COUNT):
                sec, nanosec = _stamp(k)
                if k % 10 == 0:
                    f = WheelFriction(corner=CORNERS, minimum=_friction(k).tolist(), mean=_friction(k).tolist(),
                                      maximum=_friction(k).tolist())
                    f.header.stamp.sec, f.header.stamp.nanosec = sec, nanosec
                    friction.publish(f)
                for state in [_state(k), REFUSED_ALL][:1 + (k == DUPLICATE)]:
                    msg = WheelLoads(corner=CORNERS, normal_reaction=LOADS[k].tolist(), sigma=SIGMA.tolist(),
                                     state=state.tolist())
                    msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
                    loads.publish(msg)
                yield 10**12 + k * MS, None

        step.feed(lambda _m: None, messages())
        # The drive's last samples wait for a friction window after them; the clock's tail releases them.
        step.advance(10**12 + COUNT * MS + 1_100_000_000)
        expected = _oracle()
        assert peer.spin_until(lambda: len(got) >= len(expected), 10.0), f"{len(got)} of {len(expected)} windows"
        assert peer.spin_until(lambda: {s.hardware_id for s in diagnostics.of("monitor: traction")} == set(CORNERS)
                               and diagnostics.of("monitor: load balance", "vehicle"), 10.0)
    finally:
        node.terminate()
        log, _ = node.communicate(timeout=30)
    assert "Traceback" not in log, log
    assert len(got) == len(expected) == COUNT // 20
    for msg, window in zip(got, expected, strict=True):
        assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (window.sec, window.nanosec)
        assert list(msg.corner) == CORNERS and list(msg.valid) == window.valid.tolist()
        assert [list(msg.bearing_margin), list(msg.traction_margin), list(msg.steering_margin)] == \
            window.margins.tolist()
        assert [list(msg.bearing_capacity), list(msg.traction_limit), list(msg.steering_limit)] == \
            window.limits.tolist()
    assert any(not w.valid[2] for w in expected)  # rl had no value for a while, and was marked so
    for name in ("monitor: bearing capacity", "monitor: traction", "monitor: steering"):
        assert {s.hardware_id for s in diagnostics.of(name)} == set(CORNERS), name
    mu = [s.values.get("mu_px [-]") for s in diagnostics.of("monitor: traction", "fr")]
    assert "0.36" in mu or "0.31" in mu, mu  # fr's own friction window reached its traction limit
