"""One pipeline: a faulty recorded drive replayed into the LIVE observer node gives what ``rz analyze`` gives.

The bag (tests/rz_bringup/faulty_drive.py) has NaN travel and damper force, malformed messages, a
duplicate and a past stamp, a 0.3 s dropout and 0.5 s at 500 Hz. ``rz replay`` plays its travel
(reliable, keep last 1000, at the recorded pace, once the observer has subscribed) into a live
observer; this test's own node records what the observer publishes and its input status. Then
the same bag goes through analyze's pipeline: the published stamps must be the same set, R_z
equal to 1e-9 relative, and the status counts identical.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from faulty_drive import EXPECTED_FAULTS, TRAVEL, write_faulty_drive
from geometry_msgs.msg import WrenchStamped
from graph_helpers import Collector, ros_env

from rz_bringup.analyze import analyze_bag, observer_output, observer_sigma_output
from rz_ros.qos import DIAGNOSTICS_QOS, SAMPLE_QOS

STATUS = "observer: travel input"


def _stamped_values(received: list[tuple[float, WrenchStamped]]) -> list[tuple[int, float]]:
    return [(m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec, m.wrench.force.z) for _, m in received]


def _status_counts(received: list[tuple[float, DiagnosticArray]]) -> dict[str, str]:
    """The key/values of the observer's last input status."""
    counts: dict[str, str] = {}
    for _, array in received:
        for s in array.status:
            if s.name == STATUS and s.hardware_id == "fl":
                counts = {kv.key: kv.value for kv in s.values}
    return counts


def test_the_live_observer_publishes_what_analyze_computes(tmp_path: Path) -> None:
    bag = tmp_path / "faulty"
    write_faulty_drive(bag)
    env = ros_env()
    observer = subprocess.Popen(
        [sys.executable, "-m", "rz_observer.observer_node", "--ros-args", "-r", "__ns:=/fl",
         "--params-file", str(bag / "params.yaml"), "-p", "diagnostic_updater.period:=0.2"], env=env)
    listener = Collector(env, {"/fl/normal_reaction": (WrenchStamped, SAMPLE_QOS),
                               "/fl/normal_reaction_sigma": (WrenchStamped, SAMPLE_QOS),
                               "/diagnostics": (DiagnosticArray, DIAGNOSTICS_QOS)}, "pipeline_listener")
    reaction = listener.subscriptions["/fl/normal_reaction"]
    replay = None
    try:
        assert listener.spin_until(lambda: reaction.get_publisher_count() >= 1 and listener.count("/diagnostics"),
                                   30.0), "the observer did not come up"
        replay = subprocess.Popen([str(Path(sys.executable).parent / "rz"), "replay", str(bag), "--topics", TRAVEL,
                                   "--wait-for-subscribers", "1", "--wait-timeout", "30"], env=env,
                                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        listener.spin_until(lambda: replay.poll() is not None, 60.0)
        assert replay.poll() == 0, replay.communicate()[0] if replay.poll() is not None else "replay did not finish"
        expected = analyze_bag(bag)["corners"]["fl"]["input"]
        # Done when the listener has every estimate, then a status after them (the one that counts them all).
        listener.spin_until(lambda: listener.count("/fl/normal_reaction") >= expected["published"], 20.0)
        statuses = listener.count("/diagnostics")
        listener.spin_until(lambda: listener.count("/diagnostics") > statuses + 1, 5.0)
        assert observer.poll() is None, "the observer died"
    finally:
        if replay is not None and replay.poll() is None:
            replay.kill()
        observer.terminate()
        observer.wait(timeout=20)
        listener.close()

    received = listener.received
    counts = _status_counts(received["/diagnostics"])
    stamps, r_z = observer_output(bag)
    estimates = _stamped_values(received["/fl/normal_reaction"])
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
    sigmas = dict(_stamped_values(received["/fl/normal_reaction_sigma"]))
    assert sorted(sigmas) == sorted(stamps.tolist())
    assert np.allclose([sigmas[s] for s in stamps.tolist()], sigma, rtol=1e-9, atol=0)
    assert all(expected[k] >= n for k, n in EXPECTED_FAULTS.items()), expected
