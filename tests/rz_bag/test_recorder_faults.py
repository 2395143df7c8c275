"""The recorder under faults, as real processes: SIGKILL mid-write (alone and under rz graph), splitting
under rz graph, a full disk. The graphs run in lockstep (the recorder is one of the consumers).

Figures these tests print (run with -s) are the ones in docs/reliability.md "Reliability".
"""

from __future__ import annotations

import json
import os
import re
import resource
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from feed import feed_joint_states
from graph_helpers import COMPOSED, RZ, Diagnostics, Peer, lockstep_graph, node_process, ros_env, rz
from mcap.reader import make_reader

from rz_bag.metadata import load_metadata
from rz_bag.reader import decode, open_bag
from rz_bag.scenario import embedded_scenario
from rz_bag.series import load_series

pytestmark = pytest.mark.graph

TOPICS = ["/k/x", "/k/y"]
CHUNK = 16_384


def per_file_sequences(bag: Path) -> dict[str, list[int]]:
    """Each topic's MCAP sequence numbers, file after file in metadata order."""
    seqs: dict[str, list[int]] = {}
    for name in load_metadata(bag).relative_file_paths:
        with (bag / name).open("rb") as f:
            for _, channel, message in make_reader(f).iter_messages(log_time_order=False):
                seqs.setdefault(channel.topic, []).append(message.sequence)
    return seqs


def check_counts_match_the_mcap(bag: Path) -> None:
    info = load_metadata(bag)
    total: dict[str, int] = {}
    for file in info.files:
        with (bag / file.path).open("rb") as f:
            summary = make_reader(f).get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.statistics.message_count == file.message_count, file
        for cid, n in summary.statistics.channel_message_counts.items():
            topic = summary.channels[cid].topic
            total[topic] = total.get(topic, 0) + n
    assert {t.name: t.message_count for t in info.topics} == total
    assert info.message_count == sum(total.values())


def test_sigkilled_recorder_loses_at_most_one_chunk_and_repair_finalizes(tmp_path: Path, peer: Peer) -> None:
    bag, count = tmp_path / "killed", 3000
    rec = node_process("rz_bag.recorder_node", peer.env, "-p", f"output:={bag}", "-p", f"topics:=[{','.join(TOPICS)}]",
                       "-p", f"chunk_size:={CHUNK}", "-p", "diagnostic_updater.period:=0.2", namespace="/",
                       lockstep=True)
    try:
        diagnostics = Diagnostics(peer)
        feed_joint_states(peer, TOPICS, count)  # in lockstep: written, every one, when this returns
        written = peer.spin_until(lambda: any(s.values.get("messages") == str(2 * count)
                                              for s in diagnostics.of("recorder: bag")), 10.0)
    finally:
        rec.send_signal(signal.SIGKILL)
        rec.communicate(timeout=30)
    assert written, "the recorder never reported every message written"
    assert not (bag / "metadata.yaml").exists()

    contents = open_bag(bag)  # what rz analyze and rz replay see
    [truncation] = contents.truncations
    recovered = list(contents.messages())
    assert len(recovered) == truncation.messages_recovered
    record = 9 + 22 + len(recovered[0].data)  # one message record in a chunk
    lost = 2 * count - len(recovered)
    print(f"SIGKILL: {lost} of {2 * count} messages lost, chunk {CHUNK} B = {CHUNK // record + 1} records")
    assert 0 <= lost <= CHUNK // record + 1
    for topic in TOPICS:  # what survives is a gap-free prefix of each topic
        positions = [decode(m.type, m.data).position[0] for m in recovered if m.topic == topic]  # type: ignore[attr-defined]
        assert positions == [float(i) for i in range(len(positions))]

    out = tmp_path / "fixed"
    done = rz("bag", "repair", str(bag), "--output", str(out))
    assert done.returncode == 0, done.stdout + done.stderr
    assert "the file ends" in done.stdout and f"{len(recovered)} messages" in done.stdout  # the cut is reported
    assert sorted(p.name for p in out.iterdir()) == ["fixed_0.mcap", "metadata.yaml"]
    check_counts_match_the_mcap(out)
    fixed = open_bag(out)
    assert fixed.truncations == ()
    assert list(fixed.messages()) == sorted(recovered, key=lambda m: m.log_time_ns)
    again = rz("bag", "repair", str(bag), "--output", str(out))  # never into an existing bag
    assert again.returncode == 2 and "not empty" in again.stderr


def test_rz_graph_splits_without_losing_a_message(tmp_path: Path) -> None:
    bag = tmp_path / "split"
    done = lockstep_graph(*COMPOSED, "--duration", "5", "--bag", str(bag), "--mode", "active",
                          "--max-bag-size", "65536")
    assert done.returncode == 0, done.stdout + done.stderr
    info = load_metadata(bag)
    files = info.relative_file_paths
    print(f"split: {len(files)} files of at most 65536 B + one chunk; sizes "
          f"{[(bag / f).stat().st_size for f in files]}")
    assert len(files) >= 3 and files == [f"split_{i}.mcap" for i in range(len(files))]
    check_counts_match_the_mcap(bag)
    for topic, seqs in per_file_sequences(bag).items():
        assert seqs == list(range(len(seqs))), topic  # consecutive across every split
    series, _ = load_series(bag)
    for topic in ("/fl/suspension/travel", "/fl/ground_truth/normal_reaction"):
        stamps = series[topic].stamps_ns
        assert stamps.size == 5000 and np.all(np.diff(stamps) == 1_000_000), topic  # contiguous on the grid
    analyzed = rz("analyze", str(bag), "--json", str(tmp_path / "a.json"))
    assert analyzed.returncode == 0, analyzed.stderr
    assert json.loads((tmp_path / "a.json").read_text())["corners"]["fl"]["samples"] == 5000
    refused = rz("graph", "--duration", "1", "--bag", str(tmp_path / "x"), "--max-bag-size", "1000")
    assert refused.returncode == 2 and "--max-bag-size" in refused.stderr and "65536" in refused.stderr


def _recorder_pid(parent: int, timeout: float = 30.0) -> int:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for entry in Path("/proc").iterdir():
            if not entry.name.isdigit():
                continue
            try:
                stat = (entry / "stat").read_text()
                cmdline = (entry / "cmdline").read_bytes().split(b"\0")
            except OSError:
                continue
            ppid = int(stat.rsplit(")", 1)[1].split()[1])
            if ppid == parent and b"rz_bag.recorder_node" in cmdline:  # python -m rz_bag.recorder_node
                return int(entry.name)
        time.sleep(0.1)
    raise AssertionError("no recorder process")


def test_sigkilled_recorder_under_rz_graph_leaves_a_bag_that_analyses_as_driven(tmp_path: Path) -> None:
    """The scenario is written before the first message, so a drive cut by SIGKILL is still that drive.

    Before, the bag of a killed recorder had no params.yaml and rz analyze silently took the
    defaults: "passive", and an "error" of 297 % of R_z,s for an active drive. In lockstep the
    simulator waits for the dead recorder for lockstep.timeout (6 s here), then stops the drive.

    The timeout is above the stall a killed reader can cause its writers (docs/reliability.md, "a reader
    SIGKILLed while it holds its shared-memory port"): with 2 s, the observer, stalled 2.9 s in Fast DDS's
    shared-memory transport, was the node named in a CI run, and in 1 of 6 runs here.
    """
    bag, duration = tmp_path / "killed", 8
    params = tmp_path / "timeout.yaml"
    params.write_text("/**:\n  ros__parameters:\n    lockstep: {timeout: 6.0}\n")
    graph = subprocess.Popen([RZ, "graph", "--lockstep", "--duration", str(duration), "--bag", str(bag), "--mode",
                              "active", "--params", str(params)],
                             env=ros_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        recorder = _recorder_pid(graph.pid)
        mcap = bag / "killed_0.mcap"
        deadline = time.monotonic() + 120
        while not (mcap.is_file() and mcap.stat().st_size > 500_000) and time.monotonic() < deadline:
            time.sleep(0.05)  # about 3 s of the 8 s drive recorded: kill it midway
        os.kill(recorder, signal.SIGKILL)
        out, _ = graph.communicate(timeout=180)
    finally:
        graph.kill()
    assert graph.returncode == 1 and f"rz bag repair {bag}" in out, out
    # It names the node it waited on, after at least lockstep.timeout; how much later it looked depends on the
    # machine's load (fc27 read 3.0 s), so that is not asserted.
    waited = re.search(r"lockstep: /recorder made no progress for (\d+\.\d) s", out)
    assert waited is not None and float(waited.group(1)) >= 6.0, out
    assert not (bag / "metadata.yaml").exists()
    ran = (tmp_path / ".killed.run" / "params.yaml").read_text()  # the file every node read
    assert (bag / "params.yaml").read_text() == ran
    (bag / "params.yaml").unlink()  # lose the directory copy too: the MCAP's must do

    done = rz("analyze", str(bag), "--json", str(tmp_path / "killed.json"))
    assert done.returncode == 0, done.stdout + done.stderr
    assert "scenario: params.yaml from the MCAP" in done.stdout and "truncated:" in done.stdout, done.stdout
    result = json.loads((tmp_path / "killed.json").read_text())
    fl = result["corners"]["fl"]
    print(f"SIGKILL under rz graph: {fl['samples']} of {duration * 1000} samples kept, "
          f"R_z error vs truth {fl['error']['rms_percent']:.2f} % of R_z,s RMS")
    assert result["scenario"]["mode"] == "active"
    assert 2000 < fl["samples"] < duration * 1000  # cut midway
    assert fl["error"]["rms_percent"] < 5.0  # a normal run's figure, not the defaults' 297 %

    fixed = tmp_path / "fixed"
    repaired = rz("bag", "repair", str(bag), "--output", str(fixed))
    assert repaired.returncode == 0 and f"scenario from {mcap}" in repaired.stdout, repaired.stdout + repaired.stderr
    assert (fixed / "params.yaml").read_text() == ran
    kept = embedded_scenario(fixed / "fixed_0.mcap")
    assert kept is not None and kept.text == ran and kept.code_version.startswith("rz-suite ")
    check_counts_match_the_mcap(fixed)
    again = rz("analyze", str(fixed), "--json", str(tmp_path / "fixed.json"))
    assert again.returncode == 0, again.stderr
    assert json.loads((tmp_path / "fixed.json").read_text())["corners"] == result["corners"]


def test_full_disk_stops_only_the_recording_and_alarms_go_on(tmp_path: Path, peer: Peer) -> None:
    """The recorder drops what it cannot write and keeps answering in lockstep: the drive goes on to its end."""
    bag, limit = tmp_path / "full", 300_000
    diagnostics = Diagnostics(peer)
    # confidence 0.5: ERROR as soon as the margin is negative, so the 8 s drive raises several after the failure
    # (with the paper's ideal actuator, whose wheel hop crosses W_s early)
    params = tmp_path / "alarm.yaml"
    params.write_text("/**:\n  ros__parameters:\n    alarm: {confidence: 0.5}\n"
                      "    suspension: {active_force_limit: 0.0}\n")
    graph = subprocess.Popen([RZ, "graph", "--lockstep", "--real-time-factor", "0", "--duration", "8", "--bag",
                              str(bag), "--mode", "active", "--params", str(params)], env=peer.env,
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        recorder = _recorder_pid(graph.pid)
        resource.prlimit(recorder, resource.RLIMIT_FSIZE, (limit, limit))  # the recorder's "disk" is full at 300 kB
        peer.spin_until(lambda: graph.poll() is not None, 300.0)
        out, _ = graph.communicate(timeout=120)
    finally:
        graph.kill()
    assert graph.returncode == 1, out
    assert "rz graph: recorder failed: cannot write bag file" in out, out
    assert "File too large (EFBIG)" in out and f"rz bag repair {bag}" in out, out
    assert "published 8000 samples" in (tmp_path / ".full.run" / "logs" / "corner_sim.log").read_text()
    failed = [s for s in diagnostics.of("recorder: bag") if s.level == 2]
    assert failed and "File too large" in failed[0].message
    after = [s for s in diagnostics.statuses if s.name.startswith("monitor: ") and s.stamp_ns > failed[0].stamp_ns]
    print(f"full disk: recorder ERROR at +0 s; {len(after)} monitor statuses after it, "
          f"{sum(s.level == 2 for s in after)} of them ERROR")
    assert any(s.level == 2 and s.name == "monitor: bearing capacity" for s in after)  # alarms still go out
    repaired = rz("bag", "repair", str(bag), "--output", str(tmp_path / "rescued"))
    assert repaired.returncode == 0, repaired.stderr
    check_counts_match_the_mcap(tmp_path / "rescued")
    assert open_bag(tmp_path / "rescued").info.message_count > 1000


def test_unwritable_bag_location_is_refused_before_any_node_starts(tmp_path: Path) -> None:
    (tmp_path / "plain_file").write_text("x")  # root ignores chmod: a path under a regular file is unwritable
    done = rz("graph", "--duration", "1", "--bag", str(tmp_path / "plain_file" / "bag"))
    assert done.returncode == 2, done.stdout + done.stderr
    assert "--bag" in done.stderr and "Not a directory" in done.stderr and "Traceback" not in done.stderr
    assert os.listdir(tmp_path) == ["plain_file"]
