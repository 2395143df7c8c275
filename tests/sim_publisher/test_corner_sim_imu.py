"""corner_sim's optional unsprung accelerometer: sensor_msgs/Imu on /<c>/unsprung/imu, off by default.

The simulator runs in lockstep with the test's node as its consumer: nothing it publishes can be lost.
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from graph_helpers import Peer, node_process, ros_env
from sensor_msgs.msg import Imu, JointState

from rz_model.physics.accelerometer import sample_sigma
from rz_ros.qos import SAMPLE_QOS, WINDOW_QOS

pytestmark = pytest.mark.node

DENSITY = 9.80665e-4


def _drive(*overrides: str, seconds: float = 2.0) -> tuple[list[Imu], list[JointState], list[int], int]:
    """Run corner_sim in lockstep for ``seconds``; return the Imu and state messages, the travel stamps, rc."""
    peer = Peer(ros_env())
    try:
        peer.keep("/fl/unsprung/imu", Imu, SAMPLE_QOS)
        peer.keep("/fl/ground_truth/state", JointState, WINDOW_QOS)
        peer.keep("/fl/suspension/travel", JointState, SAMPLE_QOS)
        peer.follow(["/clock"])
        wait = '["suspension/travel:1"]' if "accelerometer.enabled:=false" in overrides else \
            '["suspension/travel:1", "unsprung/imu:1"]'
        sim = node_process("sim_publisher.corner_sim", peer.env, "-p", "real_time_factor:=0.0",
                           "-p", f"duration:={seconds}", "-p", f"wait_for:={wait}",
                           "-p", 'lockstep.consumers:=["/test_peer"]', *[a for o in overrides for a in ("-p", o)],
                           lockstep=True)
        peer.spin_until(lambda: sim.poll() is not None, 60.0)
        rc = sim.wait(timeout=30)
        travel = [_stamp(m) for m in peer.messages("/fl/suspension/travel")]
        return peer.messages("/fl/unsprung/imu"), peer.messages("/fl/ground_truth/state"), travel, rc
    finally:
        peer.close()


def _stamp(msg: Imu | JointState) -> int:
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def test_imu_topic_convention_and_noise() -> None:
    imus, states, travel, rc = _drive("accelerometer.enabled:=true", "accelerometer.bias:=0.1",
                                      "terrain.terrain_class:=C")
    assert rc == 0
    assert len(travel) == 2000 and [_stamp(m) for m in imus] == travel  # one sample per travel sample, same stamp
    first = imus[0]
    assert first.header.frame_id == "fl_unsprung"
    assert first.orientation_covariance[0] == -1.0 and first.angular_velocity_covariance[0] == -1.0  # unknown
    sigma = sample_sigma(DENSITY, 1000.0)
    assert list(first.linear_acceleration_covariance) == [sigma**2, 0, 0, 0, sigma**2, 0, 0, 0, sigma**2]
    assert first.linear_acceleration.x == 0.0 and first.linear_acceleration.y == 0.0
    # REP 103, specific force: f_z = g + a_up + bias. The oracle is the truth topic's unsprung
    # acceleration (z up, JointState effort[1]) at its 100 Hz stamps.
    by_stamp = {_stamp(m): m.linear_acceleration.z for m in imus}
    residual = np.array([by_stamp[_stamp(s)] - (9.81 + s.effort[1] + 0.1) for s in states if _stamp(s) in by_stamp])
    assert residual.size >= 190
    assert abs(float(residual.mean())) < 4 * sigma / math.sqrt(residual.size)  # unbiased: the sign is right
    assert 0.7 * sigma < float(residual.std()) < 1.3 * sigma  # the noise is the data-sheet density's
    f_z = np.array([m.linear_acceleration.z for m in imus])
    assert abs(f_z.mean() - 9.91) < 0.5  # about +g (plus the bias) on average


def test_off_by_default_and_bad_parameters_refused() -> None:
    imus, _, travel, rc = _drive("accelerometer.enabled:=false", seconds=1.0)
    assert rc == 0 and len(travel) == 1000 and imus == []
    done = subprocess.run([sys.executable, "-m", "sim_publisher.corner_sim", "--ros-args",
                           "-p", "accelerometer.noise_density:=-1.0"],
                          env=ros_env(), capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert "accelerometer.noise_density must be in [0, 0.1], got -1.0" in done.stderr
