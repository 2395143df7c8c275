"""rz analyze: offline rerun of the observer and monitor over a recorded drive."""

from __future__ import annotations

import dataclasses
import json
import re
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from cli_here import rz_here
from converted_bags import converted_sample
from faulty_drive import EXPECTED_FAULTS, TRAVEL, write_faulty_drive
from graph_helpers import COMPOSED, lockstep_graph
from mcap.reader import make_reader
from rosbags.typesys import Stores, get_typestore

from rz_bag.errors import BagReadError
from rz_bag.reader import decode, open_bag
from rz_bag.series import load_series
from rz_bag.writer import BagWriter
from rz_bringup.analyze import analyze_bag, observer_output
from rz_bringup.topic_selection import TopicSelection
from rz_model.estimation.input_guard import InputLimits
from rz_model.estimation.observer import EstimatorParams
from rz_model.parameters.params import CornerParams
from rz_model.pipelines.observer_pipeline import ObserverPipeline

pytestmark = pytest.mark.graph


@pytest.fixture(scope="module")
def drive(tmp_path_factory: pytest.TempPathFactory) -> Path:
    bag = tmp_path_factory.mktemp("analyze") / "drive"
    # The 5 s drive's W_s crossings are shallower than the default ERROR band (z sigma, about 360 N), where
    # ERROR rightly stays off; confidence 0.5 (ERROR at a negative margin) keeps them scorable here. The paper's
    # ideal actuator (eq 20 unlimited), whose held-still wheel hops at 2.1 Hz and crosses W_s within the 5 s.
    params = bag.parent / "alarm.yaml"
    params.write_text("/**:\n  ros__parameters:\n    alarm: {confidence: 0.5}\n"
                      "    suspension: {active_force_limit: 0.0}\n")
    done = lockstep_graph(*COMPOSED, "--duration", "5", "--mode", "active", "--bag", str(bag), "--params", str(params))
    assert done.returncode == 0, done.stdout + done.stderr
    return bag


def test_offline_rerun_reproduces_the_live_observer(drive: Path) -> None:
    """The analysis reads exactly what the live observer published: its R_z is in the bag, as the oracle."""
    result = analyze_bag(drive)
    fl = result["corners"]["fl"]
    recorded = load_series(drive, ["/fl/normal_reaction"])[0]["/fl/normal_reaction"]
    live = recorded.values[:, 0]
    assert fl["samples"] == 5000 and fl["estimated"] == live.size > 4800
    assert fl["input"]["published"] == live.size and fl["input"]["accepted"] == 5000
    assert fl["input"]["restarts"] == 0 and not any(v for k, v in fl["input"].items() if k.startswith("refused"))
    for key, value in (("mean_n", live.mean()), ("std_n", live.std()), ("min_n", live.min()), ("max_n", live.max()),
                       ("p1_n", np.quantile(live, 0.01)), ("p99_n", np.quantile(live, 0.99))):
        assert fl["r_z"][key] == pytest.approx(value, rel=1e-9, abs=1e-9 * 13751), key
    stamps, r_z = observer_output(drive)  # what the analysis above was computed from
    assert np.array_equal(stamps, recorded.stamps_ns)
    assert np.allclose(r_z, live, rtol=1e-9, atol=0)
    assert fl["error"]["rms_percent"] < 4.0
    assert fl["excursions"]["bearing"]["count"] > 0  # active mode on class E crosses W_s
    assert fl["detection"]["bearing"]["recall"] > 0.5
    assert 1.5 < fl["dominant"][0]["frequency_hz"] < 3.0  # the held-still wheel hops near 2.1 Hz


@pytest.fixture(scope="module")
def faulty(tmp_path_factory: pytest.TempPathFactory) -> Path:
    bag = tmp_path_factory.mktemp("faulty") / "drive"
    write_faulty_drive(bag)
    return bag


def test_faulty_travel_is_refused_as_live(faulty: Path) -> None:
    """NaN, malformed and out-of-order input is refused (not read as 0), dropouts and rate changes restart."""
    fl = analyze_bag(faulty)["corners"]["fl"]
    counts = fl["input"]
    assert all(counts[k] >= n for k, n in EXPECTED_FAULTS.items()), counts
    assert counts["refused: non-finite value"] == 2  # the NaN travel and the NaN damper force
    assert counts["accepted"] + sum(v for k, v in counts.items() if k.startswith("refused:")) == fl["samples"]
    assert 0 < fl["estimated"] < counts["accepted"] and fl["error"]["rms_percent"] < 4.0


def test_the_bulk_analysis_equals_the_pipeline_fed_one_message_at_a_time(faulty: Path) -> None:
    """Oracle: every message decoded by rosbags and fed to a fresh pipeline one at a time, as the node does."""
    stamps, r_z = observer_output(faulty)
    pipeline = ObserverPipeline(CornerParams(), "active", EstimatorParams(), 1000.0, InputLimits(), "fl_suspension")
    expected: dict[int, float] = {}
    for message in open_bag(faulty).messages([TRAVEL]):
        try:
            msg = decode(message.type, message.data)
        except BagReadError as err:
            pipeline.malformed(str(err), 0.0)
            continue
        sec, nanosec = msg.header.stamp.sec, msg.header.stamp.nanosec
        out = pipeline.step(sec, nanosec, list(msg.name), msg.position.tolist(), msg.effort.tolist(), 0.0)
        if out is not None:
            expected[sec * 1_000_000_000 + nanosec] = out
    assert stamps.tolist() == list(expected)
    assert np.allclose(r_z, list(expected.values()), rtol=1e-9, atol=0)
    fl = analyze_bag(faulty)["corners"]["fl"]
    counts = pipeline.status(0.0)[2]
    assert fl["input"].keys() == counts.keys()
    for key, value in counts.items():  # counts exact; the static load's floats to rounding
        assert fl["input"][key] == (value if isinstance(value, int) else pytest.approx(value, rel=1e-9, abs=1e-9)), key


def test_other_parameters_change_the_reading(drive: Path, tmp_path: Path) -> None:
    base = analyze_bag(drive)["corners"]["fl"]
    clay = analyze_bag(drive, soil="heavy_clay_40")["corners"]["fl"]
    assert clay["excursions"]["bearing"]["time_s"] < base["excursions"]["bearing"]["time_s"]
    baseline = analyze_bag(drive, estimator="finite_difference")["corners"]["fl"]
    assert baseline["error"]["rms_n"] > 20 * base["error"]["rms_n"]
    params = tmp_path / "grade.yaml"
    params.write_text("/**:\n  ros__parameters:\n    traction:\n      grade: 0.3\n")
    hill = analyze_bag(drive, params=params)["corners"]["fl"]
    assert hill["excursions"]["traction"]["time_s"] >= base["excursions"]["traction"]["time_s"]


def test_cli_prints_and_writes_json(drive: Path, tmp_path: Path) -> None:
    out = tmp_path / "a.json"
    done = rz_here("analyze", str(drive), "--json", str(out))
    assert done.returncode == 0, done.stderr
    assert "error vs truth" in done.stdout
    # the static load on a line of its own, not among the refusals; a nominal corner carries no payload
    assert re.search(r"static load: 137\d\d N \+- [\d.]+ \(1-sigma\), payload [+-]\d+\.\d kg, converged", done.stdout)
    assert "input: static load" not in done.stdout
    data = json.loads(out.read_text())
    assert set(data["corners"]["fl"]) >= {"r_z", "excursions", "dominant", "error", "detection"}
    assert abs(data["corners"]["fl"]["input"]["payload [kg]"]) < 0.02 * 1221.7


def test_truncated_bag_is_analysed_as_far_as_it_can_be_read(drive: Path, tmp_path: Path) -> None:
    cut = tmp_path / "cut"
    shutil.copytree(drive, cut)
    mcap = next(cut.glob("*.mcap"))
    data = mcap.read_bytes()
    # Cut 5 bytes into the first top-level record past 2/3 of the file (its opcode and part of its length), so
    # that a partial record is left whatever the layout: a cut at 2/3 itself may fall on a record boundary.
    # MCAP: 8 magic bytes, then records of opcode (1 byte), length (uint64 LE) and content.
    pos = 8
    while pos < len(data) * 2 // 3:
        pos += 9 + int.from_bytes(data[pos + 1:pos + 9], "little")
    mcap.write_bytes(data[:pos + 5])
    (cut / "metadata.yaml").unlink()  # as after a crash: no metadata written
    result = analyze_bag(cut)
    assert result["truncations"] and result["truncations"][0]["bytes_unread"] == 5
    fl = result["corners"]["fl"]
    assert 1000 < fl["samples"] < 5000
    done = rz_here("analyze", str(cut))
    assert done.returncode == 0 and "truncated:" in done.stdout


@pytest.mark.parametrize("name", ["passive", "active"])
def test_sample_bags_analyse(name: str) -> None:
    bag = Path(__file__).parents[2] / "bags" / "samples" / name
    result = analyze_bag(bag)
    fl = result["corners"]["fl"]
    assert result["scenario"]["mode"] == name and fl["samples"] == 10000
    assert fl["error"]["rms_percent"] < 4.0
    peak = fl["dominant"][0]["frequency_hz"]
    assert (0.5 < peak < 1.1) if name == "passive" else (1.7 < peak < 2.6)


def test_the_vehicle_sample_bag_analyses_every_corner() -> None:
    result = analyze_bag(Path(__file__).parents[2] / "bags" / "samples" / "vehicle")
    assert set(result["corners"]) == {"fl", "fr", "rl", "rr"}
    assert {t["travel"] for t in result["topics"].values()} == {"/joint_states"}
    for c in result["corners"].values():
        assert c["samples"] == 10000 and c["error"]["rms_percent"] < 4.0
        assert 0.5 < c["dominant"][0]["frequency_hz"] < 1.1  # passive: the body mode
    rms = [c["error"]["rms_n"] for c in result["corners"].values()]
    assert len(set(rms)) == 4  # each corner on its own road


LEGACY = Path(__file__).parents[1] / "data" / "legacy_samples"


def _same(got: Any, want: Any, where: str = "") -> None:
    """Equal JSON trees, floats to 1e-9 relative."""
    if isinstance(want, dict):
        assert isinstance(got, dict) and set(got) == set(want), where
        for k in want:
            _same(got[k], want[k], f"{where}/{k}")
    elif isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), where
        for i, (g, w) in enumerate(zip(got, want, strict=True)):
            _same(g, w, f"{where}[{i}]")
    elif isinstance(want, float):
        assert got == pytest.approx(want, rel=1e-9, abs=1e-9), where
    else:
        assert got == want, where


@pytest.mark.parametrize("name", ["passive", "active"])
def test_the_per_corner_bags_of_before_the_vehicle_streams_analyse_to_the_same_figures(name: str) -> None:
    want = json.loads((LEGACY / "figures.json").read_text())[name]
    result = analyze_bag(LEGACY / name)
    assert result["topics"]["fl"]["travel"] == "/fl/suspension/travel"  # the per-corner layout
    _same({**result["scenario"], "source": None}, want["scenario"], "scenario")
    _same(result["corners"], want["corners"], "corners")


def test_the_mcap_copy_of_the_scenario_is_used_when_the_directory_has_none(drive: Path, tmp_path: Path) -> None:
    bare = tmp_path / "bare"
    shutil.copytree(drive, bare)
    (bare / "params.yaml").unlink()
    result = analyze_bag(bare)
    assert result["scenario"]["mode"] == "active"
    assert "from the MCAP" in result["scenario"]["source"] and "recorded by rz-suite" in result["scenario"]["source"]
    assert result["corners"] == analyze_bag(drive)["corners"]
    done = rz_here("analyze", str(bare))
    assert done.returncode == 0 and "scenario: params.yaml from the MCAP" in done.stdout, done.stderr


def test_a_bag_without_a_scenario_is_refused_unless_told_what_to_assume(tmp_path: Path) -> None:
    bare = converted_sample("active", tmp_path, "mcap")  # another writer's MCAP: no scenario inside
    (bare / "params.yaml").unlink()
    refused = rz_here("analyze", str(bare))
    assert refused.returncode == 2 and refused.stdout == ""
    assert refused.stderr == (f"rz: error: bag {bare} has no scenario (params.yaml in the directory or in the MCAP); "
                              "`--params FILE` or `--assume-defaults` analyses it anyway\n")
    defaults = rz_here("analyze", str(bare), "--assume-defaults")
    assert defaults.returncode == 0 and "scenario: the defaults (--assume-defaults)" in defaults.stdout
    assert "passive" in defaults.stdout.splitlines()[0]  # what the defaults say, not what was driven
    params = tmp_path / "active.yaml"
    params.write_text("/**:\n  ros__parameters:\n    suspension:\n      mode: active\n")
    given = analyze_bag(bare, params=params)
    assert given["scenario"]["mode"] == "active" and given["scenario"]["source"].endswith("the bag has no scenario")


SAMPLES = Path(__file__).parents[2] / "bags" / "samples"


def figures(result: dict) -> dict:
    """What a re-read bag must reproduce: every corner's figures."""
    return result["corners"]


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
@pytest.mark.parametrize("name", ["passive", "active"])
def test_a_bag_rewritten_by_rosbags_gives_the_same_figures(tmp_path: Path, name: str, storage: str) -> None:
    bag = converted_sample(name, tmp_path, storage)
    original, rewritten = analyze_bag(SAMPLES / name), analyze_bag(bag)
    assert rewritten["read_with_rosbags"] == [str(next(bag.glob("*.db3" if storage == "sqlite3" else "*.mcap")))]
    assert original["read_with_rosbags"] == []
    assert figures(rewritten) == figures(original)
    fl = rewritten["corners"]["fl"]
    assert fl["samples"] == 10000 and fl["error"]["rms_percent"] < 4.0
    done = rz_here("analyze", str(bag))
    assert done.returncode == 0 and "read with rosbags" in done.stdout and "error vs truth" in done.stdout


def rewrite(source: Path, target: Path, *, skip: frozenset[tuple[str, int]] = frozenset(),
            rename: dict[str, str] | None = None, joints: list[str] | None = None) -> Path:
    """``source`` rewritten by our BagWriter, chunks uncompressed, without the ``skip`` (topic, log time) messages;
    topics renamed by ``rename``; with ``joints``, the travel becomes a JointState of those joints (rosbags-serialized),
    the recorded one under ``joints[1]``."""
    rename = rename or {}
    store = get_typestore(Stores.ROS2_JAZZY)
    contents = open_bag(source)
    with BagWriter(target, compression="none") as writer:
        channels = {t.name: writer.add_topic(dataclasses.replace(t, name=rename.get(t.name, t.name)))
                    for t in contents.info.topics}
        for m in contents.messages():
            if (m.topic, m.log_time_ns) in skip:
                continue
            data = m.data
            if joints and m.topic.endswith("/suspension/travel"):
                msg = decode(m.type, m.data)
                others = np.arange(1.0, len(joints))  # other joints' values, none the travel
                msg = store.types[m.type](header=msg.header, name=joints,
                                          position=np.insert(others, 1, msg.position[0]),
                                          velocity=np.array([], dtype=np.float64),
                                          effort=np.insert(-others, 1, msg.effort[0]))
                data = bytes(store.serialize_cdr(msg, m.type))
            writer.write(channels[m.topic], m.log_time_ns, data)
    shutil.copy(source / "params.yaml", target / "params.yaml")
    return target


def test_a_chunk_failing_its_crc_is_reported_skipped_and_never_used(tmp_path: Path) -> None:
    """A flipped byte in a travel message of an uncompressed chunk: the figures are those of the bag without
    that chunk, not of the wrong number."""
    bag = rewrite(SAMPLES / "active", tmp_path / "flipped")
    mcap = next(bag.glob("*.mcap"))
    with mcap.open("rb") as stream:  # the mcap library says where the chunk and its messages are
        reader = make_reader(stream)
        index = sorted(reader.get_summary().chunk_indexes, key=lambda i: i.chunk_start_offset)[5]
        in_chunk = [(ch.topic, m) for _, ch, m in reader.iter_messages()
                    if index.message_start_time <= m.log_time <= index.message_end_time]
    chunk = mcap.read_bytes()[index.chunk_start_offset : index.chunk_start_offset + index.chunk_length]
    members = [(t, m) for t, m in in_chunk if chunk.find(m.data) >= 0]
    victim = next(m for t, m in members if t == "/fl/suspension/travel")
    data = bytearray(mcap.read_bytes())
    at = data.find(victim.data, index.chunk_start_offset)
    data[at + len(victim.data) - 10] ^= 0x08  # the travel's exponent: a plausible, wrong number
    mcap.write_bytes(bytes(data))
    without = rewrite(SAMPLES / "active", tmp_path / "without", skip=frozenset((t, m.log_time) for t, m in members))

    result, expected = analyze_bag(bag), analyze_bag(without)
    assert [(d["file"], d["offset"]) for d in result["damaged_chunks"]] == [(str(mcap), index.chunk_start_offset)]
    assert expected["damaged_chunks"] == [] and expected["corners"]["fl"]["samples"] < 10000
    assert figures(result) == figures(expected)
    assert figures(result) != figures(analyze_bag(SAMPLES / "active"))
    done = rz_here("analyze", str(bag))
    assert done.returncode == 0 and f"damaged chunk skipped: {mcap} at byte {index.chunk_start_offset}" in done.stdout


def test_a_vehicles_own_topic_and_joint_names(tmp_path: Path) -> None:
    names = {"/fl/suspension/travel": "/vehicle/front_left/shock", "/fl/ground_truth/normal_reaction":
             "/bench/front_left/load", "/fl/peak_friction": "/estimates/front_left/mu"}
    bag = rewrite(SAMPLES / "active", tmp_path / "own", rename=names, joints=["steer", "fl_shock", "drive"])
    expected = figures(analyze_bag(SAMPLES / "active"))
    assert analyze_bag(bag)["corners"] == {}  # nothing under the graph's names
    one = TopicSelection({"travel": "/vehicle/front_left/shock", "truth": "/bench/front_left/load",
                          "friction": "/estimates/front_left/mu"}, corner="fl", joint="fl_shock")
    assert figures(analyze_bag(bag, topics=one)) == expected
    found = TopicSelection({"travel": "/vehicle/{corner}/shock", "truth": "/bench/{corner}/load",
                            "friction": "/estimates/{corner}/mu"}, joint="fl_shock")
    result = analyze_bag(bag, topics=found)
    assert list(result["corners"]) == ["front_left"] and result["corners"]["front_left"] == expected["fl"]
    assert result["topics"] == {"front_left": {"travel": "/vehicle/front_left/shock", "truth": "/bench/front_left/load",
                                               "friction": "/estimates/front_left/mu"}}
    # Without --joint the analysis looks for fl_suspension, as the live observer's joint_name default does,
    # and refuses every message as the live node would, saying why.
    unnamed = analyze_bag(bag, topics=TopicSelection({"travel": "/vehicle/front_left/shock"}))["corners"]["fl"]
    assert unnamed["estimated"] == 0 and "r_z" not in unnamed
    assert unnamed["input"]["refused: wrong joint name"] == unnamed["samples"] == 10000, unnamed["input"]
    done = rz_here("analyze", str(bag), "--corner", "fl", "--topic", "travel=/vehicle/front_left/shock", "--topic",
              "truth=/bench/front_left/load", "--topic", "friction=/estimates/front_left/mu", "--joint", "fl_shock")
    assert done.returncode == 0, done.stderr
    estimated = expected["fl"]["estimated"]  # what the library's analysis of the original bag publishes
    assert f"fl: {estimated}/10000 samples" in done.stdout and "error vs truth" in done.stdout
    refused = rz_here("analyze", str(bag), "--topic", "travel=/vehicle/rear/shock")
    assert refused.returncode == 2 and "has no topic /vehicle/rear/shock (travel of corner fl)" in refused.stderr
    wrong = rz_here("analyze", str(bag), "--topic", "travel=/bench/front_left/load")
    assert wrong.returncode == 2 and "a travel topic must be sensor_msgs/msg/JointState" in wrong.stderr
    bad_role = rz_here("analyze", str(bag), "--topic", "speed=/x")
    assert bad_role.returncode == 2 and "ROLE one of travel, truth, friction" in bad_role.stderr


def test_a_damaged_sqlite3_bag_is_a_clear_error_without_traceback(tmp_path: Path) -> None:
    bag = converted_sample("passive", tmp_path, "sqlite3")
    db3 = next(bag.glob("*.db3"))
    data = db3.read_bytes()
    db3.write_bytes(data[: len(data) // 2])
    done = rz_here("analyze", str(bag))
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.startswith(f"rz: error: cannot open {db3} with rosbags: ") and "malformed" in done.stderr
