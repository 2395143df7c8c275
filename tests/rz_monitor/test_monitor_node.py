"""Alarm correctness: a scripted R_z crosses each boundary; a /diagnostics consumer sees the right transitions.

The test plays the observer in lockstep (tests/graph_helpers.py, ``Lockstep``): it publishes 50 samples,
then the observer's progress, and waits for the monitor's, so every sample is judged and the
monitor's clock is the samples' own.
"""

from __future__ import annotations

import pytest
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from graph_helpers import Diagnostics, Lockstep, Peer, node_process

from rz_model.monitoring.alarms import AlarmParams
from rz_model.monitoring.boundaries import BoundaryTable
from rz_model.monitoring.monitor import MarginMonitor
from rz_model.parameters.params import CornerParams, SoilParams, TireParams, TractionParams
from rz_model.physics.scenario import Scenario
from rz_model.pipelines.monitor_pipeline import reaction_sigma
from rz_ros.qos import SAMPLE_QOS, WINDOW_QOS

pytestmark = pytest.mark.node

# (R_z [N], mu_px, seconds): nominal, near and over W_s, traction lost on low friction,
# near and under the steering limit, back to nominal.
SCRIPT = [(13751.0, 0.27, 0.3), (16600.0, 0.27, 0.3), (19000.0, 0.27, 0.3), (13751.0, 0.27, 0.3),
          (13751.0, 0.03, 0.3), (13751.0, 0.27, 0.3), (3100.0, 0.27, 0.3), (2000.0, 0.27, 0.3),
          (13751.0, 0.27, 0.3)]
TASKS = {"monitor: bearing capacity": 0, "monitor: traction": 1, "monitor: steering": 2}
T0_NS = 1_000_000_000_000  # the samples' stamps start at 1000 s
MS = 1_000_000
# Short delays, and no look-ahead: the script's steps are unphysical (a 5 kN step in 1 ms predicts a crossing of
# every boundary); the predictive WARN and the default delays are tested in tests/rz_model/test_alarm_policy.py.


def _expected() -> dict[str, list[int]]:
    table = BoundaryTable(CornerParams(), TireParams(), SoilParams(), TractionParams())
    r_z, mu = [], []
    for value, friction, seconds in SCRIPT:
        n = int(seconds * 1000)
        r_z += [value] * n
        mu += [friction] * n
    params = AlarmParams(clear_hold=0.05, min_on_time=0.05, lead_time=0.0)
    run = MarginMonitor(table, params, 1000.0, reaction_sigma(Scenario(), params)).run(r_z, mu)
    out = {}
    for name, i in TASKS.items():
        levels = run[("bearing", "traction", "steering")[i] + "_level"].tolist()
        out[name] = [3] + [lv for k, lv in enumerate(levels) if k == 0 or lv != levels[k - 1]] + [3]
    return out


def test_scripted_crossings_give_the_expected_transitions(peer: Peer) -> None:
    monitor = node_process("rz_monitor.monitor_node", peer.env, "-p", "alarm.clear_hold:=0.05",
                           "-p", "alarm.min_on_time:=0.05", "-p", "alarm.lead_time:=0.0",
                           "-p", "diagnostic_updater.period:=0.2", lockstep=True)
    try:
        diagnostics = Diagnostics(peer)
        reaction = peer.node.create_publisher(WrenchStamped, "/fl/normal_reaction", SAMPLE_QOS)
        friction = peer.node.create_publisher(Vector3Stamped, "/fl/peak_friction", WINDOW_QOS)
        step = Lockstep(peer, "/fl/observer/progress", "/fl/monitor")
        assert peer.spin_until(lambda: reaction.get_subscription_count() and friction.get_subscription_count()
                               and diagnostics.of("monitor: steering", "fl"), 30.0), "monitor did not come up"
        step.ready(T0_NS - MS)
        msg, mu_msg = WrenchStamped(), Vector3Stamped()
        k = 0
        for value, mu, seconds in SCRIPT:
            for _ in range(int(seconds * 1000)):
                stamp = T0_NS + k * MS
                msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
                if k % 10 == 0:
                    mu_msg.header.stamp = msg.header.stamp
                    mu_msg.vector.x = mu_msg.vector.y = mu_msg.vector.z = mu
                    friction.publish(mu_msg)
                msg.wrench.force.z = value
                reaction.publish(msg)
                k += 1
                if k % 50 == 0:
                    step.advance(stamp)
        step.advance(T0_NS + (k + 300) * MS)  # input stops: 0.3 s later (alarm.stale_timeout 0.2 s) every task is STALE
        assert peer.spin_until(lambda: all(diagnostics.levels(name, "fl")[-1:] == [3] for name in TASKS), 10.0)
    finally:
        monitor.terminate()
        monitor.wait(timeout=20)
    levels = {name: diagnostics.levels(name, "fl") for name in TASKS}
    messages = {name: [s.message for s in diagnostics.transitions(name, "fl")] for name in TASKS}
    expected = _expected()
    assert levels == expected
    assert expected["monitor: bearing capacity"][1:5] == [0, 1, 2, 0]
    assert 2 in expected["monitor: traction"] and expected["monitor: steering"][1:5] == [0, 1, 2, 0]
    assert any(m.startswith("bearing capacity exceeded") for m in messages["monitor: bearing capacity"])
    # the traction status names where mu_px comes from: here the peak_friction topic
    assert "traction lost: R_z below R_z^min; mu_px from the peak_friction topic" in messages["monitor: traction"]
    # STALE on the simulated clock the monitor follows in lockstep, which moved in steps of 50 samples: the last
    # R_z was taken at 2.649 s (the step before it), the silence judged at 3.0 s
    assert messages["monitor: steering"][-1] == "no normal_reaction input for 0.35 s"
