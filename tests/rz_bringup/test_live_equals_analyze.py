"""One pipeline: recorded input fed into the LIVE nodes gives what was recorded, and what ``rz analyze`` gives.

A recorded drive's travel and peak friction, fed into a fresh observer and monitor, give the
recorded R_z and alarm levels again.

The bag (tests/rz_bringup/faulty_drive.py) has NaN travel and damper force, malformed messages, a
duplicate and a past stamp, a 0.3 s dropout and 0.5 s at 500 Hz. This test's own node publishes
the bag's travel messages, byte for byte, into a live observer in lockstep (tests/graph_helpers.py,
``Lockstep``: the observer takes every one of them), and records what the observer publishes and
its input status. Then the same bag goes through analyze's pipeline: the published stamps must be
the same set, R_z equal to 1e-9 relative, and the status counts identical.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from faulty_drive import EXPECTED_FAULTS, TRAVEL, write_faulty_drive
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from graph_helpers import COMPOSED, NS, Diagnostics, Lockstep, Peer, lockstep_graph, node_process, stamp_ns
from sensor_msgs.msg import JointState

from rz_bag.reader import decode, open_bag
from rz_bringup.analyze import analyze_bag, observer_output, observer_sigma_output
from rz_ros.qos import SAMPLE_QOS, WINDOW_QOS

pytestmark = pytest.mark.node

STATUS = "observer: travel input"
STALE = 3
TOLERANCE = 1e-6 * 13751.0  # the estimator's float tolerance [N]
CLOCK0_NS = 10_000 * NS  # the observer's clock: 1 ms per message fed


def _stamped_values(messages: list[WrenchStamped]) -> list[tuple[int, float]]:
    return [(stamp_ns(m.header.stamp), m.wrench.force.z) for m in messages]


def test_the_live_observer_publishes_what_analyze_computes(tmp_path: Path, peer: Peer) -> None:
    bag = tmp_path / "faulty"
    write_faulty_drive(bag)
    observer = node_process("rz_observer.observer_node", peer.env, "--params-file", str(bag / "params.yaml"),
                            "-p", "diagnostic_updater.period:=0.2", lockstep=True)
    try:
        peer.keep("/fl/normal_reaction", WrenchStamped, SAMPLE_QOS)
        peer.keep("/fl/normal_reaction_sigma", WrenchStamped, SAMPLE_QOS)
        diagnostics = Diagnostics(peer)
        travel = peer.node.create_publisher(JointState, TRAVEL, SAMPLE_QOS)
        step = Lockstep(peer, "/clock", "/fl/observer")
        assert peer.spin_until(lambda: travel.get_subscription_count() and diagnostics.of(STATUS, "fl"), 30.0), \
            "the observer did not come up"
        step.ready(CLOCK0_NS)
        recorded = [m.data for m in open_bag(bag).messages([TRAVEL])]
        step.feed(travel.publish, ((CLOCK0_NS + (i + 1) * 1_000_000, data) for i, data in enumerate(recorded)))
        count = len(diagnostics.of(STATUS, "fl"))
        # A status after the last message (published every 0.2 s): the one that counts them all.
        assert peer.spin_until(lambda: len(diagnostics.of(STATUS, "fl")) > count, 5.0)
        assert observer.poll() is None, "the observer died"
    finally:
        observer.terminate()
        observer.wait(timeout=20)

    expected = analyze_bag(bag)["corners"]["fl"]["input"]
    counts = diagnostics.of(STATUS, "fl")[-1].values
    stamps, r_z = observer_output(bag)
    estimates = _stamped_values(peer.messages("/fl/normal_reaction"))
    outputs = dict(estimates)
    assert len(outputs) == len(estimates), "an estimate came twice"
    live = np.array(sorted(outputs))
    missing = sorted(set(stamps.tolist()) - set(live.tolist()))
    extra = sorted(set(live.tolist()) - set(stamps.tolist()))
    assert not missing and not extra, f"{len(missing)} missing (first {missing[:3]}), {len(extra)} extra ({extra[:3]})"
    assert np.allclose([outputs[s] for s in stamps.tolist()], r_z, rtol=1e-9, atol=0)
    assert counts.keys() == expected.keys()
    for key, value in expected.items():  # the same judgement of every message; the static load to its 6 digits
        assert counts[key] == str(value) if isinstance(value, int) else float(counts[key]) == pytest.approx(
            value, rel=1e-5, abs=1e-6), key
    # Each estimate's 1-sigma, with the same stamps and values as analyze's pipeline gives.
    sigma_stamps, sigma = observer_sigma_output(bag)
    assert np.array_equal(sigma_stamps, stamps)
    sigmas = dict(_stamped_values(peer.messages("/fl/normal_reaction_sigma")))
    assert sorted(sigmas) == sorted(stamps.tolist())
    assert np.allclose([sigmas[s] for s in stamps.tolist()], sigma, rtol=1e-9, atol=0)
    assert all(expected[k] >= n for k, n in EXPECTED_FAULTS.items()), expected


def _without_stale_ends(levels: list[int]) -> list[int]:
    """Drop the leading and trailing STALE entries: before the first and after the last input."""
    start, end = 0, len(levels)
    while start < end and levels[start] == STALE:
        start += 1
    while end > start and levels[end - 1] == STALE:
        end -= 1
    return levels[start:end]


def test_recorded_travel_and_friction_reproduce_normal_reaction_and_alarms(tmp_path: Path, peer: Peer) -> None:
    bag = tmp_path / "drive"
    # A short off-delay gives the 4 s drive several level changes to compare (the 2 s default merges them).
    params = tmp_path / "clear.yaml"
    params.write_text("/**:\n  ros__parameters:\n    alarm: {clear_hold: 0.1}\n")
    done = lockstep_graph(*COMPOSED, "--duration", "4", "--mode", "active", "--bag", str(bag), "--params", str(params))
    assert done.returncode == 0, done.stdout + done.stderr
    nodes = [node_process(module, peer.env, "--params-file", str(bag / "params.yaml"), lockstep=True)
             for module in ("rz_observer.observer_node", "rz_monitor.monitor_node")]
    try:
        peer.keep("/fl/normal_reaction", WrenchStamped, SAMPLE_QOS)
        diagnostics = Diagnostics(peer)
        inputs = {TRAVEL: peer.node.create_publisher(JointState, TRAVEL, SAMPLE_QOS),
                  "/fl/peak_friction": peer.node.create_publisher(Vector3Stamped, "/fl/peak_friction", WINDOW_QOS)}
        step = Lockstep(peer, "/clock", "/fl/monitor")  # the monitor follows the observer, which follows /clock
        assert peer.spin_until(lambda: all(p.get_subscription_count() for p in inputs.values()), 30.0)
        messages = list(open_bag(bag).messages(list(inputs)))
        first = stamp_ns(decode(messages[0].type, messages[0].data).header.stamp)
        step.ready(first - 1_000_000)
        # Each message with its own stamp as the clock: the simulator's clock when it published it.
        step.feed(lambda m: inputs[m.topic].publish(m.data),
                  ((stamp_ns(decode(m.type, m.data).header.stamp), m) for m in messages))
        step.advance(stamp_ns(decode(messages[-1].type, messages[-1].data).header.stamp) + 2 * NS)  # the tail
    finally:
        for proc in nodes:
            proc.terminate()
        for proc in nodes:
            proc.wait(timeout=20)

    expected = {stamp_ns(m.header.stamp): m.wrench.force.z
                for m in (decode(r.type, r.data) for r in open_bag(bag).messages(["/fl/normal_reaction"]))}
    replayed = {stamp_ns(m.header.stamp): m.wrench.force.z for m in peer.messages("/fl/normal_reaction")}
    assert len(expected) > 3000
    assert sorted(replayed) == sorted(expected)  # every recorded estimate, and no other
    worst = max(abs(replayed[s] - v) for s, v in expected.items())
    print(f"normal_reaction: {len(expected)} stamps, max |live again - recorded| = {worst:.3g} N")
    assert worst <= TOLERANCE
    recorded = Diagnostics.recorded((r.log_time_ns / NS, decode(r.type, r.data))
                                    for r in open_bag(bag).messages(["/diagnostics"]))
    names = ("monitor: bearing capacity", "monitor: traction", "monitor: steering")
    for name in names:
        before, after = recorded.levels(name, "fl"), diagnostics.levels(name, "fl")
        print(f"{name}: recorded {before}, live again {after}")
        assert _without_stale_ends(after) == _without_stale_ends(before), name
    assert len(_without_stale_ends(recorded.levels(names[0], "fl"))) > 2  # the drive crosses W_s
