"""rz analyze: offline rerun of the observer and monitor over a recorded drive."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from faulty_drive import EXPECTED_FAULTS, TRAVEL, write_faulty_drive
from graph_helpers import rz
from rz_bag.errors import BagReadError
from rz_bag.reader import decode, open_bag
from rz_bag.series import load_series
from rz_bringup.analyze import analyze_bag, observer_output
from rz_model.input_guard import InputLimits
from rz_model.observer import EstimatorParams
from rz_model.observer_pipeline import ObserverPipeline
from rz_model.params import CornerParams


@pytest.fixture(scope="module")
def drive(tmp_path_factory: pytest.TempPathFactory) -> Path:
    bag = tmp_path_factory.mktemp("analyze") / "drive"
    done = rz("graph", "--duration", "5", "--mode", "active", "--bag", str(bag))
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
        out = pipeline.sample(sec, nanosec, list(msg.name), msg.position.tolist(), msg.effort.tolist(), 0.0)
        if out is not None:
            expected[sec * 1_000_000_000 + nanosec] = out
    assert stamps.tolist() == list(expected)
    assert np.allclose(r_z, list(expected.values()), rtol=1e-9, atol=0)
    fl = analyze_bag(faulty)["corners"]["fl"]
    assert fl["input"] == pipeline.status(0.0)[2]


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
    done = rz("analyze", str(drive), "--json", str(out))
    assert done.returncode == 0, done.stderr
    assert "error vs truth" in done.stdout
    data = json.loads(out.read_text())
    assert set(data["corners"]["fl"]) >= {"r_z", "excursions", "dominant", "error", "detection"}


def test_truncated_bag_is_analysed_as_far_as_it_can_be_read(drive: Path, tmp_path: Path) -> None:
    cut = tmp_path / "cut"
    shutil.copytree(drive, cut)
    mcap = next(cut.glob("*.mcap"))
    data = mcap.read_bytes()
    mcap.write_bytes(data[: len(data) * 2 // 3])
    (cut / "metadata.yaml").unlink()  # as after a crash: no metadata written
    result = analyze_bag(cut)
    assert result["truncations"] and result["truncations"][0]["bytes_unread"] > 0
    fl = result["corners"]["fl"]
    assert 1000 < fl["samples"] < 5000
    done = rz("analyze", str(cut))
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
