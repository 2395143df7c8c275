"""rz analyze: offline rerun of the observer and monitor over a recorded drive."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from graph_helpers import rz
from rz_bag.columns import read_columns
from rz_bag.reader import open_bag
from rz_bag.series import load_series
from rz_bringup.analyze import analyze_bag


@pytest.fixture(scope="module")
def drive(tmp_path_factory: pytest.TempPathFactory) -> Path:
    bag = tmp_path_factory.mktemp("analyze") / "drive"
    done = rz("graph", "--duration", "5", "--mode", "active", "--bag", str(bag))
    assert done.returncode == 0, done.stdout + done.stderr
    return bag


def test_offline_rerun_reproduces_the_live_observer(drive: Path) -> None:
    """The same library code: the offline R_z equals what the live node published, stamp for stamp."""
    result = analyze_bag(drive)
    fl = result["corners"]["fl"]
    assert fl["samples"] == 5000 and fl["estimated"] > 4800
    live, _ = load_series(drive, ["/fl/normal_reaction"])
    cols = read_columns(open_bag(drive), ["/fl/suspension/travel"])
    from rz_bringup.analyze import analysis_settings  # noqa: PLC0415 - the same settings the analysis used
    from rz_model.observer import NormalReactionObserver

    scenario, estimator, _, _ = analysis_settings(open_bag(drive), None, None, None)
    observer = NormalReactionObserver(scenario.corner, scenario.suspension.mode, estimator, scenario.rate_hz)
    travel = cols["/fl/suspension/travel"]
    r_z, trusted = observer.update(travel.fields["position"], travel.fields["effort"])
    recorded = live["/fl/normal_reaction"]
    assert np.array_equal(travel.stamps_ns[trusted], recorded.stamps_ns)
    assert np.allclose(r_z[trusted], recorded.values[:, 0], rtol=0, atol=1e-6 * 13751)
    assert fl["error"]["rms_percent"] < 4.0
    assert fl["excursions"]["bearing"]["count"] > 0  # active mode on class E crosses W_s
    assert fl["detection"]["bearing"]["recall"] > 0.5
    assert 1.5 < fl["dominant"][0]["frequency_hz"] < 3.0  # the held-still wheel hops near 2.1 Hz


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


def test_the_mcap_copy_of_the_scenario_is_used_when_the_directory_has_none(drive: Path, tmp_path: Path) -> None:
    bare = tmp_path / "bare"
    shutil.copytree(drive, bare)
    (bare / "params.yaml").unlink()
    result = analyze_bag(bare)
    assert result["scenario"]["mode"] == "active"
    assert "from the MCAP" in result["scenario"]["source"] and "recorded by rz-suite" in result["scenario"]["source"]
    assert result["corners"] == analyze_bag(drive)["corners"]
    done = rz("analyze", str(bare))
    assert done.returncode == 0 and "scenario: params.yaml from the MCAP" in done.stdout, done.stderr


def test_a_bag_without_a_scenario_is_refused_unless_told_what_to_assume(tmp_path: Path) -> None:
    bare = tmp_path / "bare"
    shutil.copytree(Path(__file__).parents[2] / "bags" / "samples" / "active", bare)  # recorded before the attachment
    (bare / "params.yaml").unlink()
    refused = rz("analyze", str(bare))
    assert refused.returncode == 2 and refused.stdout == ""
    assert refused.stderr == (f"rz: error: bag {bare} has no scenario (params.yaml in the directory or in the MCAP); "
                              "`--params FILE` or `--assume-defaults` analyses it anyway\n")
    defaults = rz("analyze", str(bare), "--assume-defaults")
    assert defaults.returncode == 0 and "scenario: the defaults (--assume-defaults)" in defaults.stdout
    assert "passive" in defaults.stdout.splitlines()[0]  # what the defaults say, not what was driven
    params = tmp_path / "active.yaml"
    params.write_text("/**:\n  ros__parameters:\n    suspension:\n      mode: active\n")
    given = analyze_bag(bare, params=params)
    assert given["scenario"]["mode"] == "active" and given["scenario"]["source"].endswith("the bag has no scenario")
