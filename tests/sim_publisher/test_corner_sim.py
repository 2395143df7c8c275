"""corner_sim alone: faster than real time with /clock (the pace is the behaviour: real time)."""

from __future__ import annotations

import itertools

import pytest
from graph_helpers import Peer, node_process, stamp_ns
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from rz_ros.qos import CLOCK_QOS, SAMPLE_QOS

pytestmark = pytest.mark.realtime


def test_faster_than_real_time_publishes_clock(peer: Peer) -> None:
    peer.keep("/fl/suspension/travel", JointState, SAMPLE_QOS)
    peer.keep("/clock", Clock, CLOCK_QOS)
    sim = node_process("sim_publisher.corner_sim", peer.env, "-p", "real_time_factor:=4.0",
                       "-p", "publish_clock:=true", "-p", "duration:=4.0", "-p", 'wait_for:=["suspension/travel:1"]')
    try:
        assert peer.spin_until(lambda: peer.count("/fl/suspension/travel") >= 4000 or sim.poll() is not None, 40.0)
        assert sim.wait(timeout=20) == 0
    finally:
        if sim.poll() is None:
            sim.kill()
    arrivals = [at for at, _ in peer.raw["/fl/suspension/travel"]]
    wall = arrivals[-1] - arrivals[0]
    stamps = [stamp_ns(m.header.stamp) for m in peer.messages("/fl/suspension/travel")]
    clock = [stamp_ns(m.clock) for m in peer.messages("/clock")]
    assert len(stamps) == 4000
    assert all(b - a == 1_000_000 for a, b in itertools.pairwise(stamps))
    print(f"4 simulated s at real_time_factor 4 in {wall:.2f} s wall")
    # 4 simulated seconds at 4x take about 1 s: faster than real time (4 s) even on a loaded
    # machine, and not faster than twice the factor asks.
    assert 0.5 < wall < 4.0
    assert clock and clock[-1] == stamps[-1] and clock == sorted(clock)
