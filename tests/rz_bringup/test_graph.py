"""The graph end to end: rz graph with 1 and 4 corners, in lockstep at 1 kHz, read back with rosbags and mcap."""

from __future__ import annotations

import re
import signal
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml
from cli_here import rz_here
from graph_helpers import COMPOSED, RZ, lockstep_graph, ros_env, wait_for_status
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from rz_bag.series import load_series
from rz_bringup.analyze import observer_output
from rz_bringup.graph import corner_topics
from rz_bringup.summary import dropped_from_stamps
from rz_model.estimation.observer import EstimatorParams, NormalReactionObserver
from rz_model.parameters.params import CornerParams, SuspensionMode
from rz_model.physics.coupling import static_normal_reaction

pytestmark = pytest.mark.graph

TOPICS_PAGE = Path(__file__).resolve().parents[2] / "docs" / "topics.md"
_ROW = re.compile(r"^\| `(?P<topic>[^`]+)` \| `(?P<type>[^`/]+)/(?P<name>[^`/]+)` \|.*\| (?P<qos>[^|]+) \|$")


def documented_topics() -> dict[str, tuple[str, str]]:
    """docs/topics.md's Topics table: topic (``/<c>/`` kept) -> (type as a bag names it, reliability)."""
    section = TOPICS_PAGE.read_text(encoding="utf-8").split("\n## Topics\n", 1)[1].split("\n## ", 1)[0]
    section = section.split("\n### Vehicle streams", 1)[0]  # the per-corner layout's table only
    rows = {}
    for line in section.splitlines():
        if (row := _ROW.match(line)) is not None:
            reliability = "best_effort" if row["qos"].startswith("best effort") else "reliable"
            rows[row["topic"]] = (f"{row['type']}/msg/{row['name']}", reliability)
    assert "/diagnostics" in rows and "/<c>/normal_reaction" in rows, f"no Topics table parsed from {TOPICS_PAGE}"
    return rows


DOCUMENTED = documented_topics()
# Not recorded: /clock (publish_clock, lockstep) and the lockstep progress; only with accelerometer.enabled and
# body_accelerometer.enabled
OPTIONAL = {"/clock", "/<node>/progress", "/<c>/unsprung/imu", "/<c>/body/imu"}
DURING_A_DRIVE = {t: v for t, v in DOCUMENTED.items() if t not in OPTIONAL}
CORNER_TOPICS = [t.removeprefix("/<c>/") for t in DURING_A_DRIVE if t.startswith("/<c>/")]
RECORDED_CORNER_TOPICS = [t.removeprefix("/<c>/") for t in DOCUMENTED if t.startswith("/<c>/")]
DURATION = 2.0  # seed 7 crosses W_s at every corner within 1.2 s
R_ZS = static_normal_reaction(CornerParams())
SETTLE = NormalReactionObserver(CornerParams(), SuspensionMode.ACTIVE, EstimatorParams(), 1000.0).settle_samples
RATE = 1000.0


def _run(tmp_path: Path, corners: str, layout: str = "processes") -> Path:
    bag = tmp_path / f"drive_{layout}"
    # Seed 7 puts every corner over W_s within its first 1.2 s (by ground truth; seed 0 only after 3 s), by less
    # than the default ERROR band (z sigma, about 360 N); confidence 0.5 (ERROR at a negative margin) lets
    # /diagnostics show the crossing this test looks for. The paper's ideal actuator (eq 20 unlimited): its wheel
    # hop crosses early; the default 10 kN one crosses on seed 7 only after 4.4 s.
    params = tmp_path / "alarm.yaml"
    params.write_text("/**:\n  ros__parameters:\n    alarm: {confidence: 0.5}\n"
                      "    suspension: {active_force_limit: 0.0}\n")
    done = lockstep_graph("--duration", str(DURATION), "--bag", str(bag), "--corners", corners, "--mode", "active",
                 "--terrain-class", "E", "--seed", "7", "--params", str(params), "--layout", layout)
    assert done.returncode == 0, done.stdout + done.stderr
    assert f"bag: {bag}" in done.stdout
    return bag


def _documented_for(corners: list[str]) -> dict[str, tuple[str, str]]:
    """The documented topics of a drive with these corners, ``/<c>/`` filled in."""
    return {topic.replace("/<c>/", f"/{c}/"): row for topic, row in DURING_A_DRIVE.items() for c in corners}


def _check_bag(bag: Path, corners: list[str]) -> None:
    documented = _documented_for(corners)
    expected = {topic: msgtype for topic, (msgtype, _) in documented.items()}
    with AnyReader([bag]) as reader:
        found = {c.topic: c.msgtype for c in reader.connections}
        assert found == expected  # the docs' Topics table, topic and type
        counts = {c.topic: c.msgcount for c in reader.connections}
        for conn, _, raw in reader.messages([c for c in reader.connections if c.topic == "/diagnostics"]):
            reader.deserialize(raw, conn.msgtype)  # every message deserializes
    with (bag / f"{bag.name}_0.mcap").open("rb") as f:
        mcap = make_reader(f)
        summary = mcap.get_summary()
        assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
        assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
        assert "rosbag2" in {m.name for m in mcap.iter_metadata()}
        assert summary.statistics.message_count == sum(counts.values())
        # The scenario every node read is in the bag: beside the files and in the MCAP, with the code version.
        scenario = (bag.parent / f".{bag.name}.run" / "params.yaml").read_bytes()
        assert (bag / "params.yaml").read_bytes() == scenario
        assert [(a.name, a.data) for a in mcap.iter_attachments()] == [("params.yaml", scenario)]
        [recorded] = [m.metadata for m in mcap.iter_metadata() if m.name == "rz_scenario"]
        assert recorded["code_version"].startswith("rz-suite ")
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9
    assert {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]} == counts
    offered = {t["topic_metadata"]["name"]: {q["reliability"] for q in t["topic_metadata"]["offered_qos_profiles"]}
               for t in meta["topics_with_message_count"]}
    assert offered == {topic: {reliability} for topic, (_, reliability) in documented.items()}  # and its QoS column

    series, events = load_series(bag)
    samples = round(DURATION * RATE)
    for corner in corners:
        for topic in ("suspension/travel", "ground_truth/normal_reaction"):
            s = series[f"/{corner}/{topic}"]
            assert s.count == samples
            assert np.all(np.diff(s.stamps_ns) == round(1e9 / RATE))  # monotonic, on the sample grid, no gap
        est = series[f"/{corner}/normal_reaction"]
        travel = series[f"/{corner}/suspension/travel"]
        # Every sample is estimated once the estimate has settled (a last settled sample included).
        assert est.count in (samples - SETTLE, samples - SETTLE - 1)
        assert np.array_equal(est.stamps_ns, travel.stamps_ns[samples - est.count:])
        for name in CORNER_TOPICS:
            assert dropped_from_stamps(series[f"/{corner}/{name}"].stamps_ns) == 0, (corner, name)
        truth = series[f"/{corner}/ground_truth/normal_reaction"]
        _, i, j = np.intersect1d(est.stamps_ns, truth.stamps_ns, return_indices=True)
        err = est.values[i, 0] - truth.values[j, 0]
        assert np.sqrt(np.mean(err**2)) < 0.04 * R_ZS  # R_z tracks the truth within 4 % of R_z,s RMS
        assert series[f"/{corner}/ground_truth/state"].count == pytest.approx(DURATION * 100, abs=2)  # 100 Hz
        assert series[f"/{corner}/peak_friction"].count == pytest.approx(DURATION * 100, abs=2)
        # One margins message per 20 estimates (50 Hz), from the first estimate on, stamped with its window's last.
        margins = series[f"/{corner}/margins"].stamps_ns
        assert np.array_equal(margins, est.stamps_ns[19::20])
    # The active scenario crosses the bearing capacity, and /diagnostics says so.
    for corner in corners:
        margins = series[f"/{corner}/margins"]
        assert (margins.values[:, 0] < 0).any()
        errors = [e for e in events if e.hardware_id == corner and e.level == 2]
        assert any(e.message.startswith("bearing capacity exceeded") and e.name == "monitor: bearing capacity"
                   for e in errors)


def test_one_corner(tmp_path: Path) -> None:
    bag = _run(tmp_path, "fl")
    _check_bag(bag, ["fl"])


@pytest.fixture(scope="module")
def four_corners(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The same 4-corner drive in each layout: layout -> bag."""
    where = tmp_path_factory.mktemp("four")
    return {layout: _run(where, "fl,fr,rl,rr", layout) for layout in ("processes", "composed")}


def test_four_corners(four_corners: dict[str, Path]) -> None:
    bag = four_corners["processes"]
    _check_bag(bag, ["fl", "fr", "rl", "rr"])
    series, _ = load_series(bag, [f"/{c}/ground_truth/state" for c in ("fl", "fr", "rl")])
    ground = {c: series[f"/{c}/ground_truth/state"].values[:, 2] for c in ("fl", "fr", "rl")}
    delay = round(3.0 / (40 / 3.6) * 1000 / 10)  # wheelbase / speed, in 100 Hz state samples
    assert np.allclose(ground["rl"][delay:], ground["fl"][:-delay], atol=1e-9)  # rear follows the front track
    assert not np.allclose(ground["fr"], ground["fl"], atol=1e-3)  # the right wheels have their own track


def test_four_corners_in_one_process(four_corners: dict[str, Path]) -> None:
    """``--layout composed``: every role in one process records the same bag as one process per role."""
    bag = four_corners["composed"]
    _check_bag(bag, ["fl", "fr", "rl", "rr"])
    # Every topic sample for sample, stamps counted from each drive's first (its clock starts at its wall time).
    composed, processes = load_series(bag)[0], load_series(four_corners["processes"])[0]
    assert set(composed) == set(processes)
    t0 = [int(s["/fl/suspension/travel"].stamps_ns[0]) for s in (composed, processes)]
    for name, a in composed.items():
        b = processes[name]
        assert (a.stamps_ns - t0[0]).tolist() == (b.stamps_ns - t0[1]).tolist(), name
        assert a.values.tolist() == b.values.tolist(), name
    logs = bag.parent / f".{bag.name}.run" / "logs"
    # One process ran the whole graph; the 4-corner load-balance check runs beside it, as in both layouts.
    assert sorted(p.name for p in logs.iterdir()) == ["composed.log", "vehicle.log"]
    text = (logs / "composed.log").read_text()
    assert all(f"publishing {c} at 1000 Hz, in lockstep" in text for c in ("fl", "fr", "rl", "rr"))
    assert "[recorder]" in text


def test_topic_list_matches_the_documented_topics() -> None:
    assert corner_topics(("fl", "rr")) == [f"/{c}/{t}" for c in ("fl", "rr")
                                           for t in RECORDED_CORNER_TOPICS] + ["/diagnostics"]
    assert set(DOCUMENTED) - set(DURING_A_DRIVE) == OPTIONAL


@pytest.mark.parametrize(("signum", "layout"), [(signal.SIGINT, "processes"), (signal.SIGTERM, "composed")],
                         ids=["SIGINT", "SIGTERM"])
def test_signal_leaves_a_finalized_bag(tmp_path: Path, signum: signal.Signals, layout: str) -> None:
    bag = tmp_path / "drive"
    env = ros_env()
    proc = subprocess.Popen([RZ, "graph", "--lockstep", "--real-time-factor", "0", "--duration", "60", "--bag",
                             str(bag), "--layout", layout], env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)
    # Mid-drive: once the recorder reports 4 000 messages (over 1 s of the drive, travel a third of them).
    recording = wait_for_status(env, "recorder: bag", lambda values: int(values.get("messages", 0)) >= 4_000, 90.0)
    proc.send_signal(signum)
    out, _ = proc.communicate(timeout=60)
    assert recording is not None, out
    assert proc.returncode == 0, out
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    with AnyReader([bag]) as reader:
        actual = {c.topic: sum(1 for _ in reader.messages([c])) for c in reader.connections}
    recorded = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    assert recorded == actual
    assert actual["/fl/suspension/travel"] > 1000
    assert meta["message_count"] == sum(actual.values())


def test_accelerometer_is_recorded_and_fused_when_enabled(tmp_path: Path) -> None:
    bag = tmp_path / "drive"
    params = tmp_path / "accel.yaml"
    params.write_text("/**:\n  ros__parameters:\n    accelerometer: {enabled: true}\n    fusion: {enabled: true}\n")
    done = lockstep_graph(*COMPOSED, "--duration", "4", "--bag", str(bag), "--terrain-class", "D", "--params",
                          str(params))
    assert done.returncode == 0, done.stdout + done.stderr
    with AnyReader([bag]) as reader:
        counts = {c.topic: (c.msgtype, c.msgcount) for c in reader.connections}
    assert counts["/fl/unsprung/imu"] == ("sensor_msgs/msg/Imu", 4000)
    series, events = load_series(bag, ["/fl/normal_reaction", "/fl/ground_truth/normal_reaction", "/diagnostics"])
    fusing = [e.message for e in events if e.name == "observer: accelerometer input" and e.level == 0]
    assert "fusing the accelerometer" in fusing
    est, truth = series["/fl/normal_reaction"], series["/fl/ground_truth/normal_reaction"]
    _, i, j = np.intersect1d(est.stamps_ns, truth.stamps_ns, return_indices=True)
    late = est.stamps_ns[i] >= truth.stamps_ns[0] + 2_500_000_000  # the fused estimate, once its bias is learnt
    err = (est.values[i, 0] - truth.values[j, 0])[late]
    assert late.sum() >= 1000 and np.sqrt(np.mean(err**2)) < 0.005 * R_ZS  # travel alone: about 1.3 %
    # rz analyze pairs the recorded Imu with the travel and fuses as the live observer did: the same estimates.
    stamps, r_z = observer_output(bag)
    _, a, b = np.intersect1d(stamps, est.stamps_ns, return_indices=True)
    assert a.size >= 0.99 * est.count and np.median(np.abs(r_z[a] - est.values[b, 0])) < 1e-6


def test_a_travel_sensor_slower_than_the_plant(tmp_path: Path) -> None:
    """sensor.rate_hz 250 on fr only: its observer runs at 250 Hz live and in rz analyze; fl at the plant's 1 kHz."""
    bag = tmp_path / "drive"
    params = tmp_path / "slow.yaml"
    params.write_text("/fr/corner_sim:\n  ros__parameters:\n    sensor: {rate_hz: 250.0}\n")
    done = lockstep_graph(*COMPOSED, "--duration", "3", "--corners", "fl,fr", "--bag", str(bag), "--params",
                          str(params))
    assert done.returncode == 0, done.stdout + done.stderr
    live = dict(re.findall(r"(f[lr]): \d+ samples; R_z error vs ground truth RMS ([\d.]+) N", done.stdout))
    assert set(live) == {"fl", "fr"}, done.stdout
    with AnyReader([bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts["/fl/suspension/travel"] == 3000 and counts["/fr/suspension/travel"] == 750
    settle = NormalReactionObserver(CornerParams(), SuspensionMode.PASSIVE, EstimatorParams(), 250.0).settle_samples
    assert counts["/fr/normal_reaction"] in (750 - settle, 750 - settle - 1)  # every sensor sample once settled
    offline = rz_here("analyze", str(bag))
    assert offline.returncode == 0, offline.stderr
    again = dict(re.findall(r"(f[lr]): \d+/\d+ samples.*?error vs truth: RMS ([\d.]+) N", offline.stdout, re.S))
    assert again == live, offline.stdout  # the bag's /fr/** section gives rz analyze the sensor's rate
