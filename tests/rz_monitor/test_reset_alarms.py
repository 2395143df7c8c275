"""alarm.latch on the live monitor: a bearing ERROR stays after R_z returns, until ~/reset_alarms is called.

The test plays the observer in lockstep (tests/graph_helpers.py, ``Lockstep``): every sample it
sends is judged before it looks at the levels.
"""

from __future__ import annotations

import pytest
from geometry_msgs.msg import WrenchStamped
from graph_helpers import Diagnostics, Lockstep, Peer, node_process
from std_srvs.srv import Trigger

from rz_ros.qos import SAMPLE_QOS

pytestmark = pytest.mark.node

BEARING = "monitor: bearing capacity"
T0_NS = 1_000_000_000_000
MS = 1_000_000


def test_a_latched_error_holds_until_the_reset_service(peer: Peer) -> None:
    monitor = node_process("rz_monitor.monitor_node", peer.env, "-p", "alarm.latch:=true",
                           "-p", "alarm.clear_hold:=0.05", "-p", "alarm.min_on_time:=0.0",
                           "-p", "diagnostic_updater.period:=0.1", lockstep=True)
    try:
        diagnostics = Diagnostics(peer)
        reaction = peer.node.create_publisher(WrenchStamped, "/fl/normal_reaction", SAMPLE_QOS)
        reset = peer.node.create_client(Trigger, "/fl/monitor/reset_alarms")
        step = Lockstep(peer, "/fl/observer/progress", "/fl/monitor")
        assert peer.spin_until(lambda: reaction.get_subscription_count() >= 1 and reset.service_is_ready(), 30.0), \
            "monitor did not come up"
        step.ready(T0_NS - MS)
        msg = WrenchStamped()
        k = 0

        def feed(value: float, seconds: float) -> None:
            nonlocal k

            def samples():  # (the sample's stamp, the message) for Lockstep.feed
                nonlocal k
                for _ in range(int(seconds * 1000)):
                    stamp = T0_NS + k * MS
                    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
                    msg.wrench.force.z = value
                    k += 1
                    yield stamp, msg

            step.feed(reaction.publish, samples())

        def levels() -> list[int]:
            return diagnostics.levels(BEARING, "fl")

        feed(13751.0, 0.3)
        feed(19000.0, 0.2)  # over W_s: ERROR
        feed(13751.0, 1.0)  # back to nominal: the latch holds
        assert peer.spin_until(lambda: 2 in levels(), 5.0), levels()
        peer.spin_for(0.3)  # periodic statuses (every 0.1 s) since the last sample: still the latched ERROR
        assert levels()[-1] == 2, f"latched ERROR cleared without a reset: {levels()}"
        response = peer.call(reset, Trigger.Request())
        assert response is not None and response.success and response.message.startswith("released 1 ")
        feed(13751.0, 0.3)  # the condition has cleared: ERROR goes at the next sample
        assert peer.spin_until(lambda: levels()[-1] == 0, 10.0), levels()
    finally:
        monitor.terminate()
        monitor.wait(timeout=20)
