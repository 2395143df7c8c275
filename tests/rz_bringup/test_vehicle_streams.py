"""rz graph --streams vehicle: one message per stream and sample for the whole vehicle, in lockstep at 1 kHz.

* 1, 2, 4 and 8 corners (a four-axle truck): every sample of every corner in /joint_states and the
  ground truth, every one from the estimate's settling on estimated, the margins windows whole,
  no stamp gap anywhere; one process per role whatever the number of corners (4 and 8; 1 and 2 composed).
  The 4-corner drive is the one the next test compares: each drive runs once in the module.
* The same drive as the per-corner graph (same seed), and as the vehicle streams composed in one
  process: R_z, its sigma, the margins and limits of every corner equal sample for sample (the
  vehicle bag read through rz_bag.vehicle_split), the same alarm levels on /diagnostics, per
  corner and boundary, and the same ``rz analyze`` figures; the block path over the bag's
  /joint_states equals what the live observer published.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from graph_helpers import lockstep_graph, rz
from rosbags.highlevel import AnyReader

from rz_bag.columns import Undecodable, read_joint_states
from rz_bag.reader import open_bag
from rz_bag.series import load_series
from rz_bringup.analyze import analysis_values, analyze_bag
from rz_bringup.graph import VEHICLE_TOPICS
from rz_bringup.report import load_report_data
from rz_bringup.summary import dropped_from_stamps
from rz_model.config import scenario_from_parameters, scenario_to_parameters
from rz_model.estimation.observer import EstimatorParams, NormalReactionObserver
from rz_model.parameters.params import CornerParams, SuspensionMode
from rz_model.pipelines.vehicle_observer import VehicleObserver

pytestmark = pytest.mark.graph

RATE = 1000.0
SETTLE = NormalReactionObserver(CornerParams(), SuspensionMode.ACTIVE, EstimatorParams(), RATE).settle_samples
VALID = 1


Drive = Callable[..., Path]


@pytest.fixture(scope="module")
def drive(tmp_path_factory: pytest.TempPathFactory) -> Drive:
    """``drive(corners, duration, *args)``: the bag of that lockstep drive, driven once in this module."""
    where, bags = tmp_path_factory.mktemp("drives"), {}

    def _drive(corners: str, duration: float, *extra: str) -> Path:
        key = (corners, duration, *extra)
        if key not in bags:
            bag = where / "_".join(["drive", *corners.split(","), str(duration), *(e.strip("-") for e in extra)])
            done = lockstep_graph("--duration", str(duration), "--bag", str(bag), "--corners", corners, "--mode",
                                  "active", "--terrain-class", "E", "--seed", "7", *extra)
            assert done.returncode == 0, done.stdout + done.stderr
            bags[key] = bag
        return bags[key]
    return _drive


# 4 corners: the drive in processes that test_the_same_drive_as_the_per_corner_graph compares, driven once.
@pytest.mark.parametrize(("corners", "layout", "duration"), [
    ("fl", "composed", 1.5), ("fl,fr", "composed", 1.5), ("fl,fr,rl,rr", "processes", 2.0),
    ("fl,fr,sl,sr,tl,tr,rl,rr", "processes", 1.5)], ids=["1", "2", "4", "8"])
def test_every_sample_of_every_corner_is_there(drive: Drive, corners: str, layout: str, duration: float) -> None:
    names = corners.split(",")
    samples = round(duration * RATE)
    bag = drive(corners, duration, "--streams", "vehicle", "--layout", layout)
    with AnyReader([bag]) as reader:
        assert {c.topic for c in reader.connections} == set(VEHICLE_TOPICS)
        counts = {c.topic: c.msgcount for c in reader.connections}
        loads = [reader.deserialize(raw, c.msgtype) for c, _t, raw in
                 reader.messages([c for c in reader.connections if c.topic == "/vehicle/normal_reaction"])]
        travel = [reader.deserialize(raw, c.msgtype) for c, _t, raw in
                  reader.messages([c for c in reader.connections if c.topic == "/joint_states"])]
    assert counts["/joint_states"] == counts["/vehicle/ground_truth/normal_reaction"] == samples
    assert counts["/vehicle/normal_reaction"] == samples  # one per sample, whatever each corner's state
    assert counts["/vehicle/peak_friction"] == samples // 10 and counts["/vehicle/ground_truth/state"] == samples // 10
    assert sorted(travel[0].name) == sorted(f"{c}_suspension" for c in names)
    assert all(len(m.position) == len(m.effort) == len(names) for m in travel)  # active: F_sd beside L
    states = np.array([m.state for m in loads])
    assert all(list(m.corner) == names for m in loads)
    valid = (states & VALID) > 0
    assert not valid[:SETTLE].any() and valid[SETTLE + 1:].all(), np.argwhere(~valid[SETTLE + 1:])[:5]
    assert counts["/vehicle/margins"] == (samples - SETTLE - 1) // 20
    series, _events = load_series(bag)
    for topic in ("suspension/travel", "ground_truth/normal_reaction", "normal_reaction"):
        for c in names:
            assert dropped_from_stamps(series[f"/{c}/{topic}"].stamps_ns) == 0, (c, topic)


def test_the_same_drive_as_the_per_corner_graph(drive: Drive) -> None:
    corners = "fl,fr,rl,rr"
    # The per-corner graph composed: its layouts record the same bag (test_graph.py's four corners).
    bags = (drive(corners, 2.0, "--layout", "composed"),
            drive(corners, 2.0, "--streams", "vehicle", "--layout", "processes"))
    per_corner, vehicle = load_series(bags[0]), load_series(bags[1])
    # Composed, the vehicle streams are the same messages: every topic of the bag equal, sample for sample.
    composed = load_series(drive(corners, 2.0, "--streams", "vehicle", "--layout", "composed"))
    assert set(composed[0]) == set(vehicle[0])
    t0 = [int(s[0]["/fl/suspension/travel"].stamps_ns[0]) for s in (vehicle, composed)]
    for name, a in vehicle[0].items():
        b = composed[0][name]
        assert (a.stamps_ns - t0[0]).tolist() == (b.stamps_ns - t0[1]).tolist(), name
        assert a.values.tolist() == b.values.tolist(), name
    # rz analyze: the same figures from either layout's bag.
    analyses = [analyze_bag(b) for b in bags]
    assert set(analyses[1]["corners"]) == set(corners.split(","))
    assert analyses[0]["corners"] == analyses[1]["corners"]
    # rz report's data: the same recorded and re-simulated series from either bag.
    reports = [load_report_data(b, "rl") for b in bags]
    assert reports[0].estimator_rms == reports[1].estimator_rms and np.isfinite(reports[0].estimator_rms)
    for attr in ("recorded_ground", "recorded_friction"):
        for a, b in zip(getattr(reports[0], attr), getattr(reports[1], attr), strict=True):
            assert np.array_equal(a, b), attr
    # The block path over the bag's /joint_states equals what the live vehicle observer published, per corner.
    contents = open_bag(bags[1])
    values, _ = analysis_values(contents, None, None, None, False)
    values = {**scenario_to_parameters(scenario_from_parameters(values)), **values}  # every group, as a node has
    observer = VehicleObserver.from_parameters(values, corners.split(","),
                                               [f"{c}_suspension" for c in corners.split(",")])
    blocks = [b for b in read_joint_states(contents, "/joint_states") if not isinstance(b, Undecodable)]
    runs = [observer.run_block(*b) for b in blocks]
    published = np.concatenate([r[0] for r in runs])
    r_z, sigma = np.concatenate([r[1] for r in runs]), np.concatenate([r[2] for r in runs])
    for i, c in enumerate(corners.split(",")):
        live = vehicle[0][f"/{c}/normal_reaction"].values[:, 0]
        np.testing.assert_allclose(r_z[published[:, i], i], live, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(sigma[published[:, i], i], vehicle[0][f"/{c}/normal_reaction_sigma"].values[:, 0],
                                   rtol=1e-9, atol=1e-9)
    # Stamps from each drive's first sample (a drive's clock starts at the wall time it started).
    t0 = [int(s[0]["/fl/suspension/travel"].stamps_ns[0]) for s in (per_corner, vehicle)]
    for c in corners.split(","):
        for topic in ("suspension/travel", "ground_truth/normal_reaction", "normal_reaction", "normal_reaction_sigma",
                      "peak_friction", "margins", "limits", "ground_truth/state"):
            a, b = per_corner[0][f"/{c}/{topic}"], vehicle[0][f"/{c}/{topic}"]
            assert (a.stamps_ns - t0[0]).tolist() == (b.stamps_ns - t0[1]).tolist(), (c, topic)
            assert a.values.tolist() == b.values.tolist(), (c, topic)

    def levels(events: list[Any]) -> dict[tuple[str, str], list[tuple[int, str | None]]]:
        """Each status's level changes with the R_z of the sample that made them (a status's header stamp is
        the node's clock when it went out, which the layouts step differently)."""
        out: dict[tuple[str, str], list[tuple[int, str | None]]] = {}
        for e in events:
            if e.name.startswith("monitor: ") and e.name != "monitor: load balance" and e.level != 3:
                trail = out.setdefault((e.name, e.hardware_id), [])
                if not trail or trail[-1][0] != e.level:
                    trail.append((e.level, e.values.get("R_z [N]")))
        return out

    # The same level changes at the same samples, per corner and boundary (STALE at start and end aside).
    a, b = levels(per_corner[1]), levels(vehicle[1])
    assert set(a) == set(b) and len(a) == 12
    for key in a:
        assert a[key] == b[key], key
    assert levels(composed[1]) == b


@pytest.mark.parametrize(("args", "message"), [
    (["--corners", "fl,fl"], "--corners must be distinct lowercase names"),
    (["--corners", "fl,front"], "--corners must be distinct lowercase names"),
], ids=["repeated", "no-side"])
def test_what_vehicle_streams_do_not_take_is_refused_before_any_node_starts(tmp_path: Path, args: list[str],
                                                                              message: str) -> None:
    done = rz("graph", "--streams", "vehicle", "--duration", "1", "--bag", str(tmp_path / "bag"), *args, timeout=60)
    assert done.returncode == 2, done.stdout + done.stderr
    assert message in done.stderr and not (tmp_path / "bag").exists()


def test_foxgloves_client_decodes_the_live_vehicle_streams(tmp_path: Path) -> None:
    """The bridge serves WheelLoads with its ros2msg schema; Foxglove's own client decodes what the bag holds."""
    import json
    import signal
    import socket
    import subprocess
    import time

    from graph_helpers import RZ, ros_env

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    bag = tmp_path / "bridged"
    # The drive is far longer than the client needs, so a slow start cannot end it before the client has
    # subscribed; SIGINT stops it once the client is done, and the bag is finalized all the same.
    graph = subprocess.Popen([RZ, "graph", "--streams", "vehicle", "--corners", "fl,fr", "--lockstep",
                              "--real-time-factor", "0.25", "--duration", "600", "--bag", str(bag), "--foxglove",
                              str(port), "--quiet"], env=ros_env(), stdout=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    break
            time.sleep(0.2)
        client = Path(__file__).resolve().parents[1] / "js" / "foxglove_client.js"
        listen = subprocess.run(["node", str(client), "listen", f"ws://127.0.0.1:{port}", "2",
                                 "/vehicle/normal_reaction"], capture_output=True, text=True, timeout=90)
        running = graph.poll() is None
        graph.send_signal(signal.SIGINT)
        out, _ = graph.communicate(timeout=120)
    finally:
        graph.kill()
    assert running and graph.returncode == 0, out
    events = [json.loads(line) for line in listen.stdout.splitlines()]
    [channel] = [e for e in events if e["event"] == "channel" and e["topic"] == "/vehicle/normal_reaction"]
    assert (channel["schemaName"], channel["schemaEncoding"]) == ("rz_interfaces/msg/WheelLoads", "ros2msg")
    got = [e["value"] for e in events if e["event"] == "message"]
    assert len(got) > 100, listen.stdout[-2000:]
    with AnyReader([bag]) as reader:
        recorded = {(m.header.stamp.sec, m.header.stamp.nanosec): m for c, _t, raw in reader.messages(
            [c for c in reader.connections if c.topic == "/vehicle/normal_reaction"])
            for m in [reader.deserialize(raw, c.msgtype)]}
    for value in got:
        m = recorded[(value["header"]["stamp"]["sec"], value["header"]["stamp"]["nanosec"])]
        assert value["corner"] == list(m.corner)
        decoded = value["normal_reaction"]
        assert [decoded[str(i)] if isinstance(decoded, dict) else decoded[i] for i in range(2)] == \
            m.normal_reaction.tolist()
