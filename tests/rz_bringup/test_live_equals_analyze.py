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
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from faulty_drive import EXPECTED_FAULTS, TRAVEL, write_faulty_drive
from geometry_msgs.msg import WrenchStamped
from graph_helpers import ros_env
from rclpy.context import Context
from rclpy.experimental.events_executor import EventsExecutor
from rclpy.serialization import deserialize_message
from rclpy.task import Future

from rz_bringup.analyze import analyze_bag, observer_output, observer_sigma_output
from rz_ros.qos import DIAGNOSTICS_QOS, SAMPLE_QOS

STATUS = "observer: travel input"


class Listener:
    """The observer's R_z and its input status, in a context of the test's own.

    The 1 kHz topics are taken raw on the EventsExecutor and decoded by rclpy once the drive is
    over: a listener that deserialized each message as it came fell more than the publisher's
    1000-sample history behind on a busy machine, and lost estimates the observer did publish.
    """

    def __init__(self, env: dict[str, str]) -> None:
        self.context = Context()
        rclpy.init(context=self.context, domain_id=int(env["ROS_DOMAIN_ID"]))
        self.node = rclpy.create_node("pipeline_listener", context=self.context)
        self.executor = EventsExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.raw_outputs: list[bytes] = []
        self.raw_sigmas: list[bytes] = []
        self.counts: dict[str, str] = {}
        self.reaction = self.node.create_subscription(WrenchStamped, "/fl/normal_reaction", self.raw_outputs.append,
                                                      SAMPLE_QOS, raw=True)
        self.node.create_subscription(WrenchStamped, "/fl/normal_reaction_sigma", self.raw_sigmas.append, SAMPLE_QOS,
                                      raw=True)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_status, DIAGNOSTICS_QOS)

    @staticmethod
    def _decoded(raw: list[bytes]) -> list[tuple[int, float]]:
        out = []
        for data in raw:
            msg = deserialize_message(data, WrenchStamped)
            out.append((msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec, msg.wrench.force.z))
        return out

    def outputs(self) -> list[tuple[int, float]]:
        """(stamp [ns], R_z [N]) of every estimate received, in arrival order."""
        return self._decoded(self.raw_outputs)

    def sigmas(self) -> dict[int, float]:
        """Each received sigma by stamp."""
        return dict(self._decoded(self.raw_sigmas))

    def _on_status(self, msg: DiagnosticArray) -> None:
        for s in msg.status:
            if s.name == STATUS and s.hardware_id == "fl":
                self.counts = {kv.key: kv.value for kv in s.values}

    def spin_until(self, done: Callable[[], bool], timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        never = Future()
        while not done() and time.monotonic() < deadline:
            self.executor.spin_until_future_complete(never, timeout_sec=0.05)
        return done()

    def close(self) -> None:
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def test_the_live_observer_publishes_what_analyze_computes(tmp_path: Path) -> None:
    bag = tmp_path / "faulty"
    write_faulty_drive(bag)
    env = ros_env()
    observer = subprocess.Popen(
        [sys.executable, "-m", "rz_observer.observer_node", "--ros-args", "-r", "__ns:=/fl",
         "--params-file", str(bag / "params.yaml"), "-p", "diagnostic_updater.period:=0.2"], env=env)
    listener = Listener(env)
    replay = None
    try:
        assert listener.spin_until(lambda: listener.reaction.get_publisher_count() >= 1 and listener.counts, 30.0), \
            "the observer did not come up"
        replay = subprocess.Popen([str(Path(sys.executable).parent / "rz"), "replay", str(bag), "--topics", TRAVEL,
                                   "--wait-for-subscribers", "1", "--wait-timeout", "30"], env=env,
                                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        listener.spin_until(lambda: replay.poll() is not None, 60.0)
        assert replay.poll() == 0, replay.communicate()[0] if replay.poll() is not None else "replay did not finish"
        expected = analyze_bag(bag)["corners"]["fl"]["input"]
        # Done when the observer's status shows every message judged and the listener has every estimate.
        listener.spin_until(lambda: listener.counts.get("published") == str(expected["published"])
                            and len(listener.raw_outputs) == expected["published"], 20.0)
        assert observer.poll() is None, "the observer died"
    finally:
        if replay is not None and replay.poll() is None:
            replay.kill()
        observer.terminate()
        observer.wait(timeout=20)
        listener.close()

    stamps, r_z = observer_output(bag)
    received = listener.outputs()
    outputs = dict(received)
    assert len(outputs) == len(received), "an estimate came twice"
    live = np.array(sorted(outputs))
    missing = sorted(set(stamps.tolist()) - set(live.tolist()))
    extra = sorted(set(live.tolist()) - set(stamps.tolist()))
    assert not missing and not extra, f"{len(missing)} missing (first {missing[:3]}), {len(extra)} extra ({extra[:3]})"
    assert np.allclose([outputs[s] for s in stamps.tolist()], r_z, rtol=1e-9, atol=0)
    assert listener.counts == {k: str(v) for k, v in expected.items()}  # the same judgement of every message
    # Each estimate's 1-sigma, with the same stamps and values as analyze's pipeline gives.
    sigma_stamps, sigma = observer_sigma_output(bag)
    assert np.array_equal(sigma_stamps, stamps)
    sigmas = listener.sigmas()
    assert sorted(sigmas) == sorted(stamps.tolist())
    assert np.allclose([sigmas[s] for s in stamps.tolist()], sigma, rtol=1e-9, atol=0)
    assert all(expected[k] >= n for k, n in EXPECTED_FAULTS.items()), expected
