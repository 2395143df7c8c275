"""rz replay with real processes: a recorded drive feeds a fresh observer and monitor; rate, topics, remap, clock.

The replay runs through ``rz_bringup.replay_cli`` (the ``rz replay`` parser and handler) in a
child process; the test's own rclpy context, in the same isolated domain, collects what comes out.
"""

from __future__ import annotations

import itertools
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from graph_helpers import Collector, ros_env, rz
from rosgraph_msgs.msg import Clock
from scipy.stats import theilslopes

from rz_bag.reader import decode, open_bag
from rz_ros.qos import CLOCK_QOS, DIAGNOSTICS_QOS, SAMPLE_QOS, WINDOW_QOS

STATIC_LOAD = 13751.0  # R_z,s [N]
TOLERANCE = 1e-6 * STATIC_LOAD  # the estimator's float tolerance
STALE = 3
REPLAY = ("import argparse, sys\n"
          "from rz_bringup.replay_cli import add_replay_parser\n"
          "parser = argparse.ArgumentParser(prog='rz')\n"
          "add_replay_parser(parser.add_subparsers(dest='command', required=True))\n"
          "args = parser.parse_args(sys.argv[1:])\n"
          "sys.exit(args.func(args))\n")


@pytest.fixture(scope="module")
def drive(tmp_path_factory: pytest.TempPathFactory) -> Path:
    bag = tmp_path_factory.mktemp("replay") / "drive"
    # STALE only where input ends, not in a delivery stall of a loaded machine, when recording and
    # (the bag's params.yaml carries it) when replaying: the level sequences compare exactly.
    # A short off-delay gives the 4 s drive several level changes to compare (the 2 s default merges them).
    params = bag.parent / "stale.yaml"
    params.write_text("/**:\n  ros__parameters:\n    alarm: {stale_timeout: 2.0, clear_hold: 0.1}\n"
                      "    input: {stale_timeout: 2.0}\n")
    done = rz("graph", "--duration", "4", "--mode", "active", "--bag", str(bag), "--params", str(params))
    assert done.returncode == 0, done.stdout + done.stderr
    return bag


def replay(collector: Collector, env: dict[str, str], *args: str, timeout: float = 60.0) -> float:
    """Run ``rz replay ARGS`` while spinning the collector; return its wall time; drain 1 s after."""
    start = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-c", REPLAY, "replay", *args], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        collector.spin_until(lambda: proc.poll() is not None, timeout)
    finally:
        if proc.poll() is None:
            proc.kill()
        out = proc.communicate()[0]
    elapsed = time.monotonic() - start
    assert proc.returncode == 0, out
    collector.spin_for(1.0)
    return elapsed


def stamp_ns(msg: Any) -> int:
    return int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)


def level_changes(arrays: list[Any], hardware_id: str) -> dict[str, list[int]]:
    """Per status name, the levels in order with repeats collapsed."""
    out: dict[str, list[int]] = {}
    for array in arrays:
        for status in array.status:
            if status.hardware_id != hardware_id:
                continue
            level = status.level if isinstance(status.level, int) else status.level[0]  # rclpy: one byte
            seen = out.setdefault(status.name, [])
            if not seen or seen[-1] != level:
                seen.append(level)
    return out


def without_stale_ends(levels: list[int]) -> list[int]:
    """Drop the leading and trailing STALE entries: before the first and after the last input."""
    start, end = 0, len(levels)
    while start < end and levels[start] == STALE:
        start += 1
    while end > start and levels[end - 1] == STALE:
        end -= 1
    return levels[start:end]


def recorded(bag: Path, topic: str) -> list[Any]:
    return [decode(m.type, m.data) for m in open_bag(bag).messages([topic])]


def test_travel_and_friction_reproduce_normal_reaction_and_alarms(drive: Path) -> None:
    env = ros_env()
    nodes = [subprocess.Popen([sys.executable, "-m", module, "--ros-args", "-r", "__ns:=/fl",
                               "--params-file", str(drive / "params.yaml")], env=env)
             for module in ("rz_observer.observer_node", "rz_monitor.monitor_node")]
    collector = Collector(env, {"/fl/normal_reaction": (WrenchStamped, SAMPLE_QOS),
                                "/diagnostics": (DiagnosticArray, DIAGNOSTICS_QOS)})
    try:
        subs = collector.subscriptions.values()
        collector.spin_until(lambda: all(s.get_publisher_count() >= 1 for s in subs), 30.0)
        assert all(s.get_publisher_count() >= 1 for s in subs), "observer or monitor did not come up"
        replay(collector, env, str(drive), "--topics", "/fl/suspension/travel", "/fl/peak_friction",
               "--wait-for-subscribers", "1")
    finally:
        for proc in nodes:
            proc.terminate()
        for proc in nodes:
            proc.wait(timeout=20)
        collector.close()

    expected = {stamp_ns(m): m.wrench.force.z for m in recorded(drive, "/fl/normal_reaction")}
    replayed = {stamp_ns(m): m.wrench.force.z for _, m in collector.received["/fl/normal_reaction"]}
    assert len(expected) > 3000
    missing = sorted(set(expected) - set(replayed))
    assert not missing, f"{len(missing)} recorded stamps not replayed, first {missing[:3]}"
    worst = max(abs(replayed[s] - v) for s, v in expected.items())
    print(f"normal_reaction: {len(expected)} stamps, max |replayed - recorded| = {worst:.3g} N")
    assert worst <= TOLERANCE

    before = level_changes(recorded(drive, "/diagnostics"), "fl")
    after = level_changes([m for _, m in collector.received["/diagnostics"]], "fl")
    assert set(before) == set(after) == {"monitor: bearing capacity", "monitor: traction", "monitor: steering",
                                         "observer: travel input"}
    assert without_stale_ends(after["observer: travel input"]) == [0]  # the replayed input is clean
    del before["observer: travel input"]
    for name, levels in before.items():
        print(f"{name}: recorded {levels}, replayed {after[name]}")
        assert without_stale_ends(after[name]) == without_stale_ends(levels), name
    assert len(without_stale_ends(before["monitor: bearing capacity"])) > 2  # the drive crosses W_s


def test_rate_two_plays_in_half_the_time(drive: Path) -> None:
    env = ros_env()
    collector = Collector(env, {"/fl/peak_friction": (Vector3Stamped, WINDOW_QOS)})
    try:
        replay(collector, env, str(drive), "--topics", "/fl/peak_friction", "--rate", "2",
               "--wait-for-subscribers", "1")
    finally:
        collector.close()
    log = [m.log_time_ns for m in open_bag(drive).messages(["/fl/peak_friction"])]
    got = collector.received["/fl/peak_friction"]
    assert len(got) == len(log)
    recorded_span = (log[-1] - log[0]) / 1e9
    wall_span = got[-1][0] - got[0][0]
    # Wall time of arrival against recorded time: a robust (Theil-Sen) slope, which a delivery
    # stall of a few messages cannot move, where the first-to-last span can.
    slope = theilslopes([t for t, _ in got], [(t - log[0]) / 1e9 for t in log])[0]
    print(f"rate 2: recorded span {recorded_span:.3f} s, replayed in {wall_span:.3f} s, slope {slope:.4f}")
    assert slope == pytest.approx(0.5, rel=0.05)


def test_topics_and_remap_select_and_rename(drive: Path) -> None:
    env = ros_env()
    topics = ("/replayed/mu", "/fl/peak_friction", "/fl/margins", "/fl/limits")
    collector = Collector(env, dict.fromkeys(topics, (Vector3Stamped, WINDOW_QOS)))
    try:
        replay(collector, env, str(drive), "--topics", "/fl/peak_friction", "/fl/margins", "--rate", "4",
               "--remap", "/fl/peak_friction:=/replayed/mu", "--wait-for-subscribers", "1")
    finally:
        collector.close()
    got = {t: [(stamp_ns(m), m.vector.x, m.vector.y, m.vector.z) for _, m in v]
           for t, v in collector.received.items()}
    want = {t: [(stamp_ns(m), m.vector.x, m.vector.y, m.vector.z) for m in recorded(drive, t)]
            for t in ("/fl/peak_friction", "/fl/margins")}
    assert got["/replayed/mu"] == want["/fl/peak_friction"] and len(got["/replayed/mu"]) > 300
    assert got["/fl/margins"] == want["/fl/margins"] and len(got["/fl/margins"]) > 150
    assert got["/fl/peak_friction"] == [] and got["/fl/limits"] == []


def test_clock_publishes_the_bag_time_monotonically(drive: Path) -> None:
    env = ros_env()
    collector = Collector(env, {"/clock": (Clock, CLOCK_QOS), "/fl/peak_friction": (Vector3Stamped, WINDOW_QOS)})
    try:
        wall = replay(collector, env, str(drive), "--topics", "/fl/peak_friction", "--rate", "2", "--clock",
                      "--wait-for-subscribers", "1")
    finally:
        collector.close()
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


def replay_outputs(bag: Path) -> dict[str, list[tuple[float, Any]]]:
    """What ``rz replay`` of ``bag`` publishes on fl's margins and normal_reaction, at twice the recorded rate."""
    env = ros_env()
    collector = Collector(env, {"/fl/margins": (Vector3Stamped, WINDOW_QOS),
                                "/fl/normal_reaction": (WrenchStamped, SAMPLE_QOS)})
    try:
        replay(collector, env, str(bag), "--topics", "/fl/margins", "/fl/normal_reaction", "--rate", "2",
               "--wait-for-subscribers", "1")
    finally:
        collector.close()
    return collector.received


@pytest.mark.parametrize("name", ["passive", "active"])
def test_sample_bags_replay(name: str) -> None:
    bag = Path(__file__).parents[2] / "bags" / "samples" / name
    received = replay_outputs(bag)
    for topic in ("/fl/margins", "/fl/normal_reaction"):
        got = [stamp_ns(m) for _, m in received[topic]]
        assert got == [stamp_ns(m) for m in recorded(bag, topic)] and len(got) > 100


def test_a_sqlite3_bag_replays(tmp_path: Path) -> None:
    """The sample bag rewritten as sqlite3 by rosbags plays what the MCAP original holds, with its QoS."""
    from converted_bags import SAMPLES, converted_sample

    bag = converted_sample("passive", tmp_path, "sqlite3")
    assert open_bag(bag).general  # read through rosbags
    received = replay_outputs(bag)
    for topic in ("/fl/margins", "/fl/normal_reaction"):
        got = [stamp_ns(m) for _, m in received[topic]]
        assert got == [stamp_ns(m) for m in recorded(SAMPLES / "passive", topic)] and len(got) > 100
    forces = [m.wrench.force.z for _, m in received["/fl/normal_reaction"]]
    assert forces == [m.wrench.force.z for m in recorded(SAMPLES / "passive", "/fl/normal_reaction")]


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
