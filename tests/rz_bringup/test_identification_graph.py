"""Suspension identification live: the body accelerometer recorded, the mis-set spring identified and used, the same
estimates in ``rz analyze``; and without a body accelerometer, the nominal suspension and a warning."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from cli_here import rz_here
from graph_helpers import COMPOSED, lockstep_graph
from rosbags.highlevel import AnyReader

from rz_bag.series import load_series
from rz_bringup.analyze import analyze_bag, observer_output
from rz_model.parameters.params import CornerParams
from rz_model.physics.coupling import static_normal_reaction

pytestmark = pytest.mark.graph

R_ZS = static_normal_reaction(CornerParams())
STATUS = "observer: suspension identification"


def _rms_after(bag: Path, seconds: float) -> float:
    series, _ = load_series(bag, ["/fl/normal_reaction", "/fl/ground_truth/normal_reaction"])
    est, truth = series["/fl/normal_reaction"], series["/fl/ground_truth/normal_reaction"]
    _, i, j = np.intersect1d(est.stamps_ns, truth.stamps_ns, return_indices=True)
    late = est.stamps_ns[i] >= truth.stamps_ns[0] + round(seconds * 1e9)
    return float(np.sqrt(np.mean((est.values[i, 0] - truth.values[j, 0])[late] ** 2)))


def test_a_stiffer_spring_is_identified_live_and_used_and_rz_analyze_agrees(tmp_path: Path) -> None:
    """Active, class D, the true spring 10 % stiffer than the observer's: identified within 1 % and used."""
    bag = tmp_path / "drive"
    params = tmp_path / "identify.yaml"
    params.write_text("/**:\n  ros__parameters:\n    body_accelerometer: {enabled: true}\n"
                      "    identification: {enabled: true}\n    plant: {stiffness_scale: 1.1}\n")
    done = lockstep_graph(*COMPOSED, "--duration", "8", "--mode", "active", "--terrain-class", "D", "--bag", str(bag),
                          "--params", str(params))
    assert done.returncode == 0, done.stdout + done.stderr
    with AnyReader([bag]) as reader:
        counts = {c.topic: (c.msgtype, c.msgcount) for c in reader.connections}
    assert counts["/fl/body/imu"] == ("sensor_msgs/msg/Imu", 8000)
    _, events = load_series(bag, ["/diagnostics"])
    mine = [e for e in events if e.name == STATUS and e.hardware_id == "fl"]
    used = [e for e in mine if e.level == 0 and e.message == "suspension identified, in use"]
    assert used, [e.message for e in mine]
    last = used[-1].values
    assert float(last["suspension_stiffness"]) == pytest.approx(220e3, rel=0.01)
    assert float(last["sprung_mass"]) == pytest.approx(CornerParams().sprung_mass, rel=0.01)
    assert 0.0 < float(last["suspension_stiffness 1-sigma"]) < 0.01 * 220e3 and last["converged"] == "1"

    live = _rms_after(bag, 3.0)
    stamps, r_z = observer_output(bag)  # rz analyze pairs the body Imu with the travel as the live observer did
    series, _ = load_series(bag, ["/fl/normal_reaction"])
    est = series["/fl/normal_reaction"]
    _, a, b = np.intersect1d(stamps, est.stamps_ns, return_indices=True)
    assert a.size >= 0.99 * est.count and np.median(np.abs(r_z[a] - est.values[b, 0])) < 1e-6
    off = tmp_path / "off.yaml"
    off.write_text("/**:\n  ros__parameters:\n    identification: {enabled: false}\n")
    without = analyze_bag(bag, params=off)["corners"]["fl"]  # the same bag without identification
    assert "identification" not in without
    print(f"R_z RMS after 3 s: {100 * live / R_ZS:.2f} % of R_z,s identified live; the whole drive without "
          f"identification {without['error']['rms_percent']:.2f} %")
    assert live < 0.02 * R_ZS  # the nominal plant's figure on class D is about 1.2 %
    assert without["error"]["rms_percent"] > 2.0 * 100 * live / R_ZS
    told = rz_here("analyze", str(bag), "--json", str(tmp_path / "told.json"))
    assert told.returncode == 0 and "identified: sprung_mass" in told.stdout and "converged, in use" in told.stdout
    written = json.loads((tmp_path / "told.json").read_text())["corners"]["fl"]["identification"]
    assert written["converged"] == 1 and written["suspension_stiffness"] == pytest.approx(220e3, rel=0.01)


def test_without_a_body_accelerometer_the_nominal_suspension_and_a_warning(tmp_path: Path) -> None:
    bag = tmp_path / "drive"
    params = tmp_path / "identify.yaml"
    params.write_text("/**:\n  ros__parameters:\n    identification: {enabled: true}\n")
    done = lockstep_graph(*COMPOSED, "--duration", "4", "--terrain-class", "D", "--bag", str(bag),
                          "--params", str(params))
    assert done.returncode == 0, done.stdout + done.stderr
    series, events = load_series(bag, ["/fl/normal_reaction", "/fl/ground_truth/normal_reaction", "/diagnostics"])
    est, truth = series["/fl/normal_reaction"], series["/fl/ground_truth/normal_reaction"]
    assert all(math.isfinite(v) for v in est.values[:, 0])
    assert est.count >= truth.count - 1000  # every sample estimated once settled: nothing waits for ever
    warned = [e for e in events if e.name == STATUS and e.hardware_id == "fl" and e.level == 1]
    assert warned and warned[0].message == "body accelerometer never heard: the nominal suspension kept"
    assert _rms_after(bag, 1.0) < 0.03 * R_ZS
