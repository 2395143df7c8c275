"""rz replay with real processes: rate, topics, remap, clock, other writers' bags, a damaged chunk.

The replay runs through ``rz_bringup.replay_cli`` (the ``rz replay`` parser and handler) in a
child process; the test's own node (tests/graph_helpers.py, ``Peer``), in the same isolated
domain, collects what comes out. Its pacing is the behaviour here, so these run in real time.
(That a recorded drive's travel and friction make a fresh observer and monitor give the recorded
R_z and alarms again is ``tests/rz_bringup/test_live_equals_analyze.py``.)
"""

from __future__ import annotations

import itertools
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from graph_helpers import COMPOSED, Peer, lockstep_graph, ros_env, stamp_ns
from rosgraph_msgs.msg import Clock
from rz_interfaces.msg import WheelLoads
from sensor_msgs.msg import JointState

from rz_bag.reader import decode, open_bag
from rz_ros.qos import CLOCK_QOS, SAMPLE_QOS, WINDOW_QOS

pytestmark = pytest.mark.realtime

REPLAY = ("import argparse, sys\n"
          "from rz_bringup.replay_cli import add_replay_parser\n"
          "parser = argparse.ArgumentParser(prog='rz')\n"
          "add_replay_parser(parser.add_subparsers(dest='command', required=True))\n"
          "args = parser.parse_args(sys.argv[1:])\n"
          "sys.exit(args.func(args))\n")


@pytest.fixture(scope="module")
def drive(tmp_path_factory: pytest.TempPathFactory) -> Path:
    bag = tmp_path_factory.mktemp("replay") / "drive"
    done = lockstep_graph(*COMPOSED, "--duration", "4", "--mode", "active", "--bag", str(bag))
    assert done.returncode == 0, done.stdout + done.stderr
    return bag


def replay(collector: Peer, *args: str, timeout: float = 60.0) -> float:
    """Run ``rz replay ARGS`` while spinning the collector; return its wall time; drain 1 s after."""
    start = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-c", REPLAY, "replay", *args], env=collector.env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        collector.spin_until(lambda: proc.poll() is not None, timeout)
    finally:
        if proc.poll() is None:
            proc.kill()
        out = proc.communicate()[0]
    elapsed = time.monotonic() - start
    assert proc.returncode == 0, out
    assert "starting after" not in out, out  # it met its subscribers, rather than giving up waiting for them
    collector.spin_for(1.0)
    return elapsed


def recorded(bag: Path, topic: str) -> list[Any]:
    return [decode(m.type, m.data) for m in open_bag(bag).messages([topic])]


def test_rate_two_plays_in_half_the_time(drive: Path, peer: Peer) -> None:
    collector = peer
    collector.keep("/fl/peak_friction", Vector3Stamped, WINDOW_QOS)
    replay(collector, str(drive), "--topics", "/fl/peak_friction", "--rate", "2", "--wait-for-subscribers", "1")
    log = [m.log_time_ns for m in open_bag(drive).messages(["/fl/peak_friction"])]
    got = collector.received["/fl/peak_friction"]
    assert len(got) == len(log)
    recorded_span = (log[-1] - log[0]) / 1e9
    wall_span = got[-1][0] - got[0][0]
    # Wall time of arrival against recorded time: a robust (Theil-Sen) slope, which a delivery
    # stall of a few messages cannot move, where the first-to-last span can.
    from scipy.stats import theilslopes  # here: importing scipy.stats costs every collecting worker 1.3 s of CPU

    slope = theilslopes([t for t, _ in got], [(t - log[0]) / 1e9 for t in log])[0]
    print(f"rate 2: recorded span {recorded_span:.3f} s, replayed in {wall_span:.3f} s, slope {slope:.4f}")
    assert slope == pytest.approx(0.5, rel=0.05)


def test_topics_and_remap_select_and_rename(drive: Path, peer: Peer) -> None:
    collector = peer
    for topic in ("/replayed/mu", "/fl/peak_friction", "/fl/margins", "/fl/limits"):
        collector.keep(topic, Vector3Stamped, WINDOW_QOS)
    replay(collector, str(drive), "--topics", "/fl/peak_friction", "/fl/margins", "--rate", "4",
           "--remap", "/fl/peak_friction:=/replayed/mu", "--wait-for-subscribers", "1")
    got = {t: [(stamp_ns(m.header.stamp), m.vector.x, m.vector.y, m.vector.z) for _, m in v]
           for t, v in collector.received.items()}
    want = {t: [(stamp_ns(m.header.stamp), m.vector.x, m.vector.y, m.vector.z) for m in recorded(drive, t)]
            for t in ("/fl/peak_friction", "/fl/margins")}
    assert got["/replayed/mu"] == want["/fl/peak_friction"] and len(got["/replayed/mu"]) > 300
    assert got["/fl/margins"] == want["/fl/margins"] and len(got["/fl/margins"]) > 150
    assert got["/fl/peak_friction"] == [] and got["/fl/limits"] == []


def test_clock_publishes_the_bag_time_monotonically(drive: Path, peer: Peer) -> None:
    collector = peer
    collector.keep("/clock", Clock, CLOCK_QOS)
    collector.keep("/fl/peak_friction", Vector3Stamped, WINDOW_QOS)
    wall = replay(collector, str(drive), "--topics", "/fl/peak_friction", "--rate", "2", "--clock",
                  "--wait-for-subscribers", "1")
    info = open_bag(drive).info
    last = max(m.log_time_ns for m in open_bag(drive).messages(["/fl/peak_friction"]))
    clock = [int(m.clock.sec) * 1_000_000_000 + int(m.clock.nanosec) for _, m in collector.received["/clock"]]
    arrivals = [t for t, _ in collector.received["/clock"]]
    steps = [b - a for a, b in itertools.pairwise(clock)]
    gaps = sorted(b - a for a, b in itertools.pairwise(arrivals))
    print(f"/clock: {len(clock)} messages in {wall:.2f} s, median gap {gaps[len(gaps) // 2] * 1e3:.1f} ms")
    # Published every 5 ms; /clock is best effort (keep last 1), so a loaded machine may drop some:
    # require a median gap under 15 ms and at least 60 % of one message per 10 ms of playback.
    assert gaps[len(gaps) // 2] < 0.015
    assert len(clock) > 0.6 * info.duration_ns / 1e9 / 2 / 0.01
    assert all(s > 0 for s in steps)
    assert info.starting_time_ns <= clock[0] < info.starting_time_ns + 0.5e9
    assert clock[-1] == pytest.approx(last, abs=0.05e9)  # up to the last message played


OFFSET = 7.0  # bag seconds the replays of the 10 s sample bags skip (--start-offset): their last 3 s are enough


def replay_outputs(bag: Path) -> dict[str, list[tuple[float, Any]]]:
    """What ``rz replay`` of ``bag`` from ``OFFSET`` on publishes on fl's margins and normal_reaction, at twice the
    recorded rate."""
    collector = Peer(ros_env())
    try:
        collector.keep("/fl/margins", Vector3Stamped, WINDOW_QOS)
        collector.keep("/fl/normal_reaction", WrenchStamped, SAMPLE_QOS)
        replay(collector, str(bag), "--topics", "/fl/margins", "/fl/normal_reaction", "--rate", "2",
               "--start-offset", str(OFFSET), "--wait-for-subscribers", "1")
        return collector.received
    finally:
        collector.close()


def recorded_after(bag: Path, topic: str, offset: float) -> list[Any]:
    """The messages of ``topic`` logged ``offset`` s or more after the bag's start."""
    contents = open_bag(bag)
    start = contents.info.starting_time_ns + round(offset * 1e9)
    return [decode(m.type, m.data) for m in contents.messages([topic]) if m.log_time_ns >= start]


def test_a_vehicle_streams_bag_replays_with_its_own_message_types(tmp_path: Path, peer: Peer) -> None:
    """/joint_states and rz_interfaces' WheelLoads come out as recorded, message for message."""
    bag = tmp_path / "vehicle"
    done = lockstep_graph(*COMPOSED, "--streams", "vehicle", "--corners", "fl,fr", "--duration", "2", "--mode",
                          "active", "--bag", str(bag))
    assert done.returncode == 0, done.stdout + done.stderr
    peer.keep("/joint_states", JointState, SAMPLE_QOS)
    peer.keep("/vehicle/normal_reaction", WheelLoads, SAMPLE_QOS)
    replay(peer, str(bag), "--topics", "/joint_states", "/vehicle/normal_reaction", "--rate", "2",
           "--wait-for-subscribers", "1")  # each output waits for one subscription
    travel = [(stamp_ns(m.header.stamp), list(m.name), list(m.position), list(m.effort))
              for _, m in peer.received["/joint_states"]]
    assert travel == [(stamp_ns(m.header.stamp), list(m.name), list(m.position), list(m.effort))
                      for m in recorded(bag, "/joint_states")] and len(travel) == 2000
    loads = [(stamp_ns(m.header.stamp), list(m.corner), list(m.normal_reaction), list(m.sigma), list(m.state))
             for _, m in peer.received["/vehicle/normal_reaction"]]
    assert loads == [(stamp_ns(m.header.stamp), list(m.corner), list(m.normal_reaction), list(m.sigma),
                      list(m.state)) for m in recorded(bag, "/vehicle/normal_reaction")] and len(loads) == 2000


@pytest.mark.parametrize("name", ["passive", "active"])
def test_sample_bags_replay(name: str) -> None:
    bag = Path(__file__).parents[2] / "bags" / "samples" / name
    received = replay_outputs(bag)
    for topic in ("/fl/margins", "/fl/normal_reaction"):
        got = [stamp_ns(m.header.stamp) for _, m in received[topic]]
        assert got == [stamp_ns(m.header.stamp) for m in recorded_after(bag, topic, OFFSET)] and len(got) > 100


def test_a_sqlite3_bag_replays(tmp_path: Path) -> None:
    """The sample bag rewritten as sqlite3 by rosbags plays what the MCAP original holds, with its QoS."""
    from converted_bags import SAMPLES, converted_sample

    bag = converted_sample("passive", tmp_path, "sqlite3")
    assert open_bag(bag).general  # read through rosbags
    received = replay_outputs(bag)
    for topic in ("/fl/margins", "/fl/normal_reaction"):
        got = [stamp_ns(m.header.stamp) for _, m in received[topic]]
        want = recorded_after(SAMPLES / "passive", topic, OFFSET)
        assert got == [stamp_ns(m.header.stamp) for m in want] and len(got) > 100
    forces = [m.wrench.force.z for _, m in received["/fl/normal_reaction"]]
    assert forces == [m.wrench.force.z for m in recorded_after(SAMPLES / "passive", "/fl/normal_reaction", OFFSET)]


def test_a_damaged_chunk_ends_the_replay_with_status_one(tmp_path: Path) -> None:
    """No traceback: the player logs where the bag turned unreadable and exits 1."""
    from test_reader import flip_in_chunk, write_bag

    write_bag(tmp_path / "b", 400, compression="none")
    flip_in_chunk(tmp_path / "b", 2)
    done = subprocess.run([sys.executable, "-c", REPLAY, "replay", str(tmp_path / "b"), "--rate", "50"],
                          env=ros_env(), capture_output=True, text=True, timeout=60, check=False)
    out = done.stdout + done.stderr
    assert done.returncode == 1, out
    assert "stopped after" in out and "damaged chunk at byte" in out and "Traceback" not in out
