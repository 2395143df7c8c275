"""One pipeline: a faulty recorded drive fed into the LIVE observer node gives what ``rz analyze`` gives.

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
from geometry_msgs.msg import WrenchStamped
from graph_helpers import NS, Diagnostics, Lockstep, Peer, node_process, stamp_ns
from sensor_msgs.msg import JointState

from rz_bag.reader import open_bag
from rz_bringup.analyze import analyze_bag, observer_output, observer_sigma_output
from rz_ros.qos import SAMPLE_QOS

pytestmark = pytest.mark.node

STATUS = "observer: travel input"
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
    assert counts == {k: str(v) for k, v in expected.items()}  # the same judgement of every message
    # Each estimate's 1-sigma, with the same stamps and values as analyze's pipeline gives.
    sigma_stamps, sigma = observer_sigma_output(bag)
    assert np.array_equal(sigma_stamps, stamps)
    sigmas = dict(_stamped_values(peer.messages("/fl/normal_reaction_sigma")))
    assert sorted(sigmas) == sorted(stamps.tolist())
    assert np.allclose([sigmas[s] for s in stamps.tolist()], sigma, rtol=1e-9, atol=0)
    assert all(expected[k] >= n for k, n in EXPECTED_FAULTS.items()), expected
