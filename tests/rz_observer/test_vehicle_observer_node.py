"""The vehicle observer as a real process, in lockstep: one /joint_states in (extra joints, any order), one
WheelLoads out per sample, taken and decoded by rclpy, equal to the library fed the same messages.

Corners differ (the rear ones heavier, set by per-corner overrides); fr's joint goes missing for a
while and rl's travel is NaN for a while, and the others go on.
"""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from collections.abc import Iterable
from typing import Any

import numpy as np
import pytest
from graph_helpers import Diagnostics, Lockstep, Peer, ros_env

from rz_model.estimation.input_guard import InputLimits
from rz_model.estimation.observer import EstimatorParams
from rz_model.parameters.params import CornerParams
from rz_model.physics.drive import drive
from rz_model.physics.scenario import Scenario
from rz_model.physics.sensor import SensorParams, TravelSensor
from rz_model.pipelines.observer_pipeline import ObserverPipeline
from rz_model.pipelines.vehicle_observer import CornerState, VehicleObserver

pytestmark = pytest.mark.node

CORNERS = ["fl", "fr", "rl", "rr"]
COUNT = 1200
MS = 1_000_000
REAR_MASS = 1527.125  # the rear corners' sprung mass [kg], set per corner


def _corner(c: str) -> CornerParams:
    return CornerParams(sprung_mass=REAR_MASS) if c.startswith("r") else CornerParams()


def _travel() -> dict[str, np.ndarray]:
    out = {}
    for k, c in enumerate(CORNERS):
        base = Scenario()
        scenario = Scenario(corner=_corner(c), terrain=dataclasses.replace(base.terrain, seed=30 + k))
        travel = drive(scenario, COUNT / 1000).trajectory.travel
        out[c] = TravelSensor(SensorParams(noise_std=5e-5, seed=k)).measure(travel)
    return out


TRAVEL = _travel()


def _message(k: int) -> tuple[list[str], list[float]]:
    joints = [(f"{c}_suspension", math.nan if c == "rl" and 600 <= k < 700 else float(TRAVEL[c][k]))
              for c in CORNERS if not (c == "fr" and 300 <= k < 350)]
    joints += [("steering_joint", 0.25), ("fl_wheel_joint", 0.01 * k), ("rr_wheel_joint", -0.01 * k)]
    order = np.random.default_rng(k // 200).permutation(len(joints))  # a new order every 200 samples
    return [joints[i][0] for i in order], [joints[i][1] for i in order]


def _stamp(k: int) -> tuple[int, int]:
    return divmod(100 * 10**9 + k * MS, 10**9)


def _oracle() -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    vehicle = VehicleObserver(CORNERS, [ObserverPipeline(_corner(c), "passive", EstimatorParams(), 1000.0,
                                                         InputLimits(), f"{c}_suspension") for c in CORNERS])
    out = []
    for k in range(COUNT):
        names, position = _message(k)
        est = vehicle.step(*_stamp(k), names, position, [], now=0.0)
        assert est is not None
        out.append((est.r_z, est.sigma, est.state))
    return out


def test_one_message_in_one_out_per_sample_equal_to_the_library(peer: Peer) -> None:
    from rz_interfaces.msg import WheelLoads
    from sensor_msgs.msg import JointState

    from rz_ros.qos import SAMPLE_QOS

    overrides = [a for c in ("rl", "rr") for a in ("-p", f"{c}.corner.sprung_mass:={REAR_MASS}")]
    node = subprocess.Popen([sys.executable, "-m", "rz_observer.vehicle_observer_node", "--ros-args",
                             "-p", "lockstep.enabled:=true", "-p", "suspension.mode:=passive", *overrides,
                             "-p", "diagnostic_updater.period:=0.5"],
                            env=peer.env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    got: list[Any] = []
    try:
        peer.node.create_subscription(WheelLoads, "/vehicle/normal_reaction", got.append, SAMPLE_QOS)
        diagnostics = Diagnostics(peer)
        publisher = peer.node.create_publisher(JointState, "/joint_states", SAMPLE_QOS)
        step = Lockstep(peer, "/clock", "/vehicle/observer")
        assert peer.spin_until(lambda: publisher.get_subscription_count() > 0, 30.0), "no subscription"
        step.ready(0)

        def messages() -> Iterable[tuple[int, None]]:
            for k in range(COUNT):
                names, position = _message(k)
                msg = JointState(name=names, position=position)
                msg.header.stamp.sec, msg.header.stamp.nanosec = _stamp(k)
                publisher.publish(msg)
                yield 100 * 10**9 + k * MS, None

        step.feed(lambda _m: None, messages())
        assert peer.spin_until(lambda: len(got) >= COUNT, 10.0), f"{len(got)} of {COUNT} WheelLoads"

        def statuses() -> dict[str, Any]:
            return {s.hardware_id: s for s in diagnostics.of("observer: travel input")}

        def counted() -> bool:  # the next periodic publication after the drive
            last = statuses()
            return set(last) == set(CORNERS) and last["fl"].values.get("accepted") == str(COUNT)
        assert peer.spin_until(counted, 10.0), {c: s.values for c, s in statuses().items()}
        final = statuses()
    finally:
        node.terminate()
        log, _ = node.communicate(timeout=30)
    assert "Traceback" not in log, log
    assert len(got) == COUNT
    for k, (msg, (r_z, sigma, state)) in enumerate(zip(got, _oracle(), strict=True)):
        assert (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id) == (*_stamp(k), "base_link")
        assert list(msg.corner) == CORNERS
        assert msg.state.tolist() == state.tolist(), k
        assert msg.normal_reaction.tolist() == r_z.tolist() and msg.sigma.tolist() == sigma.tolist(), k
    states = np.array([m.state for m in got])
    fr, rl = CORNERS.index("fr"), CORNERS.index("rl")
    assert (states[300:350, fr] == CornerState.REFUSED).all() and (states[600:700, rl] == CornerState.REFUSED).all()
    assert (states[250:1200, CORNERS.index("fl")] & CornerState.VALID).all()  # untouched by the others' faults
    # One status per corner, under the per-corner observer's name, hardware_id the corner.
    assert int(final["fl"].values["refused: wrong joint name"]) == 0
    assert int(final["fr"].values["refused: wrong joint name"]) == 50
    assert int(final["rl"].values["refused: non-finite value"]) == 100


def test_a_bad_corner_override_is_refused_with_its_own_name() -> None:
    done = subprocess.run([sys.executable, "-m", "rz_observer.vehicle_observer_node", "--ros-args",
                           "-p", "rr.corner.sprung_mass:=-1.0"], env=ros_env(), capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 2, done.stderr
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "rr.corner.sprung_mass must be in (0, 1e+06], got -1.0" in lines[0], done.stderr
