"""The load_balance node against stand-in observers: a corner reading 1 kN high is named, a silent one is ERROR.

The stand-in publishes each corner's ``normal_reaction`` from this process (rclpy's own messages)
and plays the four observers in lockstep (tests/graph_helpers.py, ``Lockstep``): the node judges
silence on the clock the test sets.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from geometry_msgs.msg import WrenchStamped
from graph_helpers import NS, Diagnostics, Lockstep, Peer, node_process

from rz_ros.qos import SAMPLE_QOS

pytestmark = pytest.mark.node

NAME = "vehicle: load balance"
SHARE = (1221.7 + 180.0) * 9.81
RATE = 200.0  # the check bins by stamp, whatever the rate
CORNERS = ("fl", "fr", "rl", "rr")
T0_NS = 1000 * NS


def test_a_high_corner_is_named_and_a_silent_one_is_an_error(peer: Peer) -> None:
    process = node_process("rz_monitor.load_balance_node", peer.env, "-p", "balance.window:=2.0", namespace="/",
                           lockstep=True)
    offsets = {"fl": 0.0, "fr": 0.0, "rl": 0.0, "rr": 1000.0}
    rng = np.random.default_rng(0)
    k = 0
    try:
        diagnostics = Diagnostics(peer)
        pubs = {c: peer.node.create_publisher(WrenchStamped, f"/{c}/normal_reaction", SAMPLE_QOS) for c in CORNERS}
        step = Lockstep(peer, [f"/{c}/observer/progress" for c in CORNERS], "/vehicle")
        assert peer.spin_until(lambda: all(p.get_subscription_count() for p in pubs.values()), 30.0)
        step.ready(T0_NS)

        def run_until(live: set[str], found: str, seconds: float) -> list[str]:
            """Publish the live corners at 200 Hz until a status message starts with ``found`` (at most ``seconds``)."""
            nonlocal k
            count = len(diagnostics.of(NAME))
            for _ in range(int(seconds * RATE)):
                k += 1
                stamp = T0_NS + round(k * NS / RATE)
                for corner in live:
                    msg = WrenchStamped()
                    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, NS)
                    msg.wrench.force.z = SHARE + offsets[corner] + float(rng.normal(0.0, 100.0))
                    pubs[corner].publish(msg)
                if k % 10 == 0:
                    step.advance(stamp)
                    if any(s.message.startswith(found) for s in diagnostics.of(NAME)[count:]):
                        break
            return [s.message for s in diagnostics.of(NAME)[count:]]

        assert any(m.startswith("rr reads +") for m in run_until(set(CORNERS), "rr reads +", 20.0))
        flagged = next(s for s in diagnostics.of(NAME) if s.message.startswith("rr reads +"))
        assert flagged.level == 2 and flagged.hardware_id == "vehicle"
        assert "rr's travel sensor or parameters" in flagged.message
        assert abs(float(flagged.values["rr_deviation [N]"]) - 1000.0) < 60.0
        assert abs(float(flagged.values["sum_residual [N]"]) - 1000.0) < 120.0
        # nothing but rr was ever flagged
        assert all(s.level in (0, 3) for s in diagnostics.of(NAME) if not s.message.startswith("rr "))
        silent = run_until({"fl", "fr", "rl"}, "no normal_reaction from rr", 5.0)
        silence = [re.match(r"no normal_reaction from rr for (\d+\.\d+) s", m) for m in silent]
        assert any(m is not None and float(m.group(1)) >= 1.0 for m in silence), silent  # after balance.stale_timeout
        assert next(s for s in diagnostics.of(NAME) if s.message.startswith("no normal_reaction from rr")).level == 2
        run_until(set(), "no normal_reaction input", 5.0)
        assert diagnostics.of(NAME)[-1].level == 3  # all silent: STALE
    finally:
        process.terminate()
        process.wait(timeout=20)
