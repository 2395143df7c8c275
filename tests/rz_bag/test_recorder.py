"""The recorder as a real process: 2 x 500 JointState fed in lockstep, then SIGINT or SIGTERM.

Every process runs in the test's own ROS domain (the ``peer`` fixture), localhost only.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from feed import feed_joint_states
from graph_helpers import NS, Diagnostics, Lockstep, Peer
from mcap.reader import make_reader

from rz_bag.metadata import load_metadata
from rz_bag.reader import decode, open_bag
from rz_bag.scenario import embedded_scenario

pytestmark = pytest.mark.node

TOPICS = ["/a/x", "/a/y"]
COUNT = 500
MS = 1_000_000


def recorder(output: Path, *params: str, env: dict[str, str] | None = None) -> subprocess.Popen[str]:
    """The recorder of TOPICS into ``output``, in lockstep (its upstream: ``/clock``)."""
    args = ["-p", f"output:={output}", "-p", f"topics:=[{','.join(TOPICS)}]", "-p", "lockstep.enabled:=true", *params]
    return subprocess.Popen(
        [sys.executable, "-m", "rz_bag.recorder_node", "--ros-args", *args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def joint_state_hash() -> str:
    data = json.loads((Path(sys.prefix) / "share" / "sensor_msgs" / "msg" / "JointState.json").read_text())
    return str(data["type_hashes"][0]["hash_string"])


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_recorder_finalizes_the_bag_on_signal(tmp_path: Path, signum: signal.Signals, peer: Peer) -> None:
    output = tmp_path / "rec"
    rec = recorder(output, "-p", "diagnostic_updater.period:=0.2", env=peer.env)
    try:
        diagnostics = Diagnostics(peer)
        feed_joint_states(peer, TOPICS, COUNT)  # the recorder has written them all when this returns
        written = peer.spin_until(lambda: any(s.values.get("messages") == str(2 * COUNT)
                                              for s in diagnostics.of("recorder: bag")), 10.0)
        rec.send_signal(signum)
        log, _ = rec.communicate(timeout=30)
    finally:
        rec.kill()
    assert written, log
    assert rec.returncode == 0, log
    assert f"recording /a/x, /a/y to {output}" in log
    assert f"closed {output}: {2 * COUNT} messages" in log
    assert "Traceback" not in log

    info = load_metadata(output)  # finalized: metadata.yaml exists and is v9
    assert {t.name: t.message_count for t in info.topics} == dict.fromkeys(TOPICS, COUNT)
    for topic in info.topics:
        assert topic.type == "sensor_msgs/msg/JointState"
        assert topic.type_description_hash == joint_state_hash()
        [offered] = topic.offered_qos_profiles
        assert (offered.reliability, offered.durability, offered.history) == ("reliable", "volatile", "unknown")
    bag = open_bag(output)
    assert bag.truncations == ()
    positions: dict[str, list[float]] = {t: [] for t in TOPICS}
    for message in bag.messages():
        decoded = decode(message.type, message.data)  # raw subscription bytes: exact CDR
        assert list(decoded.name) == [message.topic]  # type: ignore[attr-defined]
        positions[message.topic].append(float(decoded.position[0]))  # type: ignore[attr-defined]
    assert positions == {t: [float(i) for i in range(COUNT)] for t in TOPICS}


def test_under_sim_time_what_came_before_the_first_clock_is_written_at_the_clocks_start(tmp_path: Path,
                                                                                        peer: Peer) -> None:
    """A message received before any /clock (the simulated time is 0) is not logged at time 0: it is held and
    written at the clock's first time, so the bag starts there and spans what was simulated."""
    from sensor_msgs.msg import JointState

    from rz_ros.qos import SAMPLE_QOS

    output = tmp_path / "rec"
    rec = recorder(output, "-p", "use_sim_time:=true", env=peer.env)
    start = 1_800_000_000 * NS  # a simulated clock on epoch time, as rz graph's
    try:
        publisher = peer.node.create_publisher(JointState, TOPICS[0], SAMPLE_QOS)
        assert peer.spin_until(lambda: publisher.get_subscription_count() > 0, 30.0), "no subscription"
        peer.spin_for(0.5)  # matched both ways
        publisher.publish(JointState(name=["early"], position=[-1.0]))
        peer.spin_for(0.5)
        step = Lockstep(peer, "/clock", "/recorder")
        step.ready(start)
        step.feed(publisher.publish, (((start + k * MS), JointState(name=["late"], position=[float(k)]))
                                      for k in range(1, 11)), every=1)
        rec.send_signal(signal.SIGINT)
        log, _ = rec.communicate(timeout=30)
    finally:
        rec.kill()
    assert rec.returncode == 0 and "Traceback" not in log, log
    messages = list(open_bag(output).messages())
    names = [decode(m.type, m.data).name[0] for m in messages]  # type: ignore[attr-defined]
    assert names == ["early"] + ["late"] * 10, names
    assert messages[0].log_time_ns >= start and messages[-1].log_time_ns <= start + 10 * MS
    info = load_metadata(output)
    assert info.starting_time_ns >= start and info.duration_ns <= 10 * MS, (info.starting_time_ns, info.duration_ns)


def test_under_sim_time_with_no_clock_at_all_nothing_held_is_lost(tmp_path: Path, peer: Peer) -> None:
    """No /clock ever comes: what was held is written at shutdown on the system clock, and the log says so."""
    from sensor_msgs.msg import JointState

    from rz_ros.qos import SAMPLE_QOS

    output = tmp_path / "rec"
    rec = subprocess.Popen([sys.executable, "-m", "rz_bag.recorder_node", "--ros-args", "-p", f"output:={output}",
                            "-p", f"topics:=[{TOPICS[0]}]", "-p", "use_sim_time:=true"], env=peer.env,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        publisher = peer.node.create_publisher(JointState, TOPICS[0], SAMPLE_QOS)
        assert peer.spin_until(lambda: publisher.get_subscription_count() > 0, 30.0), "no subscription"
        peer.spin_for(0.5)
        before = time.time_ns()
        for k in range(3):
            publisher.publish(JointState(name=["held"], position=[float(k)]))
        peer.spin_for(1.0)
        rec.send_signal(signal.SIGINT)
        log, _ = rec.communicate(timeout=30)
    finally:
        rec.kill()
    assert rec.returncode == 0 and "Traceback" not in log, log
    assert "no /clock came: 3 messages written on the system clock" in log, log
    messages = list(open_bag(output).messages())
    assert [decode(m.type, m.data).position[0] for m in messages] == [0.0, 1.0, 2.0]  # type: ignore[attr-defined]
    assert all(before <= m.log_time_ns <= time.time_ns() for m in messages)


def test_unwritable_output_exits_non_zero_with_a_clear_error(tmp_path: Path) -> None:
    (tmp_path / "plain_file").write_text("not a directory")
    output = tmp_path / "plain_file" / "bag"
    rec = recorder(output)
    try:
        log, _ = rec.communicate(timeout=30)
    finally:
        rec.kill()
    assert rec.returncode == 1, log
    assert f"cannot create bag {output}" in log
    assert "Traceback" not in log


def test_bad_parameters_exit_non_zero_with_a_clear_error(tmp_path: Path) -> None:
    rec = recorder(tmp_path / "bag", "-p", "chunk_size:=10")
    log, _ = rec.communicate(timeout=30)
    assert rec.returncode == 1 and "chunk_size out of range" in log and "Traceback" not in log
    rec = recorder(tmp_path / "bag", "-p", "compression:=lz5")
    log, _ = rec.communicate(timeout=30)
    assert rec.returncode == 1 and "compression must be one of zstd, none, got 'lz5'" in log
    for topics in ("[/a/x,relative]", "[/a/1x]"):
        rec = recorder(tmp_path / "bag", "-p", f"topics:={topics}")
        log, _ = rec.communicate(timeout=30)
        assert rec.returncode == 1 and "is not an absolute topic name" in log and "Traceback" not in log, log
    assert not (tmp_path / "bag").exists()


def test_recorder_keeps_the_scenario_file_from_the_start(tmp_path: Path, peer: Peer) -> None:
    scenario = tmp_path / "run" / "params.yaml"
    scenario.parent.mkdir()
    scenario.write_text("/**:\n  ros__parameters:\n    suspension:\n      mode: active\n")
    output = tmp_path / "rec"
    rec = recorder(output, "-p", f"scenario_file:={scenario}", env=peer.env)
    try:
        # Before any message: the directory copy, and the attachment in what a kill would leave (the file
        # exists a moment before its first records are written: wait for them, not only for the file).
        deadline = time.monotonic() + 60
        early = None
        while early is None and time.monotonic() < deadline:
            time.sleep(0.05)
            if (output / "rec_0.mcap").is_file():
                early = embedded_scenario(output / "rec_0.mcap")
        assert (output / "params.yaml").read_text() == scenario.read_text()
        assert early is not None and early.text == scenario.read_text()
        assert early.code_version.startswith("rz-suite ")
        feed_joint_states(peer, TOPICS, 50)
        rec.send_signal(signal.SIGINT)
        log, _ = rec.communicate(timeout=30)
    finally:
        rec.kill()
    assert rec.returncode == 0, log
    with (output / "rec_0.mcap").open("rb") as f:
        reader = make_reader(f)  # the mcap library's own reader of the finished file
        assert [(a.name, a.data) for a in reader.iter_attachments()] == [("params.yaml", scenario.read_bytes())]
        [meta] = [m.metadata for m in reader.iter_metadata() if m.name == "rz_scenario"]
        assert meta["code_version"] == early.code_version


def test_a_scenario_file_that_cannot_be_read_is_refused(tmp_path: Path) -> None:
    rec = recorder(tmp_path / "bag", "-p", f"scenario_file:={tmp_path / 'missing.yaml'}")
    log, _ = rec.communicate(timeout=30)
    assert rec.returncode == 1 and "parameter 'scenario_file': cannot read" in log and "Traceback" not in log, log
    assert not (tmp_path / "bag").exists()
