"""The observer's input goes STALE after a silence on the wall clock (real time is the behaviour here)."""

from __future__ import annotations

import pytest
from graph_helpers import NS, Diagnostics, Peer, node_process
from sensor_msgs.msg import JointState

from rz_cdr.codec import encode_joint_state
from rz_ros.qos import SAMPLE_QOS

pytestmark = pytest.mark.realtime

STATUS = "observer: travel input"


def test_a_status_goes_stale_when_travel_stops(peer: Peer) -> None:
    observer = node_process("rz_observer.observer_node", peer.env, "-p", "diagnostic_updater.period:=0.2")
    try:
        diagnostics = Diagnostics(peer)
        travel = peer.node.create_publisher(JointState, "/fl/suspension/travel", SAMPLE_QOS)
        assert peer.spin_until(lambda: travel.get_subscription_count() and diagnostics.of(STATUS), 30.0)
        for k in range(300):
            travel.publish(encode_joint_state(*divmod(1000 * NS + k * 1_000_000, NS), b"", b"fl_suspension", 0.0, 0.0))
        assert peer.spin_until(lambda: any(s.level == 0 for s in diagnostics.of(STATUS)), 10.0)
        assert peer.spin_until(lambda: diagnostics.of(STATUS)[-1].level == 3, 30.0)
    finally:
        observer.terminate()
        observer.wait(timeout=20)
    message = diagnostics.of(STATUS)[-1].message
    assert message.startswith("no travel input for "), diagnostics.statuses[-5:]
    # The observer's own clock: STALE once input.stale_timeout (0.5 s) has passed (printed to 10 ms, so 0.50);
    # its check runs every 0.25 s; the bound is generous for a loaded machine.
    assert 0.5 <= float(message.removeprefix("no travel input for ").removesuffix(" s")) < 2.0, message
