"""The recorder as a real process: 2 x 500 JointState at 1 kHz, then SIGINT or SIGTERM.

Every process inherits tests/conftest.py's environment (own ROS_DOMAIN_ID, localhost only).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from graph_helpers import wait_for_status
from mcap.reader import make_reader

from rz_bag.metadata import load_metadata
from rz_bag.reader import decode, open_bag
from rz_bag.scenario import embedded_scenario

HERE = Path(__file__).parent
TOPICS = ["/a/x", "/a/y"]
COUNT = 500


def recorder(output: Path, *params: str) -> subprocess.Popen[str]:
    args = ["-p", f"output:={output}", "-p", f"topics:=[{','.join(TOPICS)}]", *params]
    return subprocess.Popen(
        [sys.executable, "-m", "rz_bag.recorder_node", "--ros-args", *args],
        env=dict(os.environ),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def joint_state_hash() -> str:
    data = json.loads((Path(sys.prefix) / "share" / "sensor_msgs" / "msg" / "JointState.json").read_text())
    return str(data["type_hashes"][0]["hash_string"])


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_recorder_finalizes_the_bag_on_signal(tmp_path: Path, signum: signal.Signals) -> None:
    output = tmp_path / "rec"
    rec = recorder(output)
    try:
        source = subprocess.run(
            [sys.executable, str(HERE / "joint_state_source.py"), str(COUNT), *TOPICS],
            env=dict(os.environ), capture_output=True, text=True, timeout=120, check=False,
        )
        assert source.returncode == 0, source.stdout + source.stderr
        # Every message is acknowledged; signal once the recorder's callbacks have written them all.
        written = wait_for_status(dict(os.environ), "recorder: bag", lambda v: v.get("messages") == str(2 * COUNT))
        rec.send_signal(signum)
        log, _ = rec.communicate(timeout=30)
    finally:
        rec.kill()
    assert written is not None, log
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


def test_recorder_keeps_the_scenario_file_from_the_start(tmp_path: Path) -> None:
    scenario = tmp_path / "run" / "params.yaml"
    scenario.parent.mkdir()
    scenario.write_text("/**:\n  ros__parameters:\n    suspension:\n      mode: active\n")
    output = tmp_path / "rec"
    rec = recorder(output, "-p", f"scenario_file:={scenario}")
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
        source = subprocess.run([sys.executable, str(HERE / "joint_state_source.py"), "50", *TOPICS],
                                env=dict(os.environ), capture_output=True, text=True, timeout=120, check=False)
        assert source.returncode == 0, source.stdout + source.stderr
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
