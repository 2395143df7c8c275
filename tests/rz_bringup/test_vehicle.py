"""rz vehicle end to end: the observer, monitor and recorder fed by a stand-in travel driver, no simulator.

The driver is the test's own node: JointState on its own topic (``/driver/<c>/shock_travel``)
under its own joint name (``<c>_shock``) at 500 Hz of wall time, for two corners. A vehicle has
no simulator to wait for, so this is real time, and what a busy machine loses is counted, not
ruled out. The bag is read back with the independent ``rosbags`` reader.
"""

from __future__ import annotations

import json
import math
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from geometry_msgs.msg import WrenchStamped
from graph_helpers import Diagnostics, Peer
from rosbags.highlevel import AnyReader
from sensor_msgs.msg import JointState
from vehicle_file import PARAMS, RATE, SPRUNG, UNSPRUNG, G

from rz_ros.qos import SAMPLE_QOS

pytestmark = pytest.mark.realtime

CORNERS = ("fl", "rr")


def _travel(k: int) -> float:
    """2 mm at 1.5 Hz around the static position: the mean R_z is the static one."""
    return 0.002 * math.sin(2.0 * math.pi * 1.5 * k / RATE)


def test_rz_vehicle_estimates_alarms_and_records_the_drivers_topic(tmp_path: Path, peer: Peer) -> None:
    params = tmp_path / "my_vehicle.yaml"
    params.write_text(PARAMS)
    bag = tmp_path / "drive"
    env = peer.env
    proc = subprocess.Popen(
        [str(Path(sys.executable).parent / "rz"), "vehicle", "--corners", ",".join(CORNERS), "--params", str(params),
         "--travel-topic", "/driver/{corner}/shock_travel", "--record", str(bag), "--max-bag-duration", "3"],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    published = 0
    try:
        publishers = {c: peer.node.create_publisher(JointState, f"/driver/{c}/shock_travel", SAMPLE_QOS)
                      for c in CORNERS}
        for c in CORNERS:
            peer.keep(f"/{c}/normal_reaction", WrenchStamped, SAMPLE_QOS)

        diagnostics = Diagnostics(peer)
        # Wait until the observers subscribe to the driver's topics and the recorder is up.
        assert peer.spin_until(lambda: proc.poll() is not None or all(p.get_subscription_count() >= 2
                                                                      for p in publishers.values()), 90.0)
        assert proc.poll() is None, proc.communicate()[0]
        # ... and the recorder to every observer's output, or a loaded machine loses the first estimates
        # from the bag (the live count and the bag's are compared below).
        outputs = {f"/{c}/{t}" for c in CORNERS for t in ("normal_reaction", "normal_reaction_sigma")}

        def recorded() -> set[str]:
            if ("recorder", "/") not in peer.node.get_node_names_and_namespaces():
                return set()
            return {t for t, _ in peer.node.get_subscriber_names_and_types_by_node("recorder", "/")}

        assert peer.spin_until(lambda: proc.poll() is not None or outputs <= recorded(), 60.0), recorded()
        children = _children_environ(proc.pid)
        peer.spin_for(2.0)  # DDS matching lags the graph: let the readers match the writers
        start_ns = time.time_ns()
        start = time.monotonic()
        # 5 s of 500 Hz samples, stamped on a grid, published as they fall due.
        while published < 5 * RATE:
            due = min(int((time.monotonic() - start) * RATE) + 1, int(5 * RATE))
            for k in range(published, due):
                stamp = start_ns + round(k * 1e9 / RATE)
                for c, pub in publishers.items():
                    msg = JointState(name=[f"{c}_shock"], position=[_travel(k)])
                    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 10**9)
                    pub.publish(msg)
            published = due
            peer.spin_for(0.002)
        peer.spin_for(3.0)  # the last estimates and the periodic diagnostics
    finally:
        running = proc.poll() is None
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=90)
    print(out)
    assert running, out
    assert proc.returncode == 0, out
    # The user's discovery settings are kept, printed, and every node runs with them.
    domain = env["ROS_DOMAIN_ID"]
    assert f"domain {domain} (ROS_DOMAIN_ID), discovery LOCALHOST (ROS_AUTOMATIC_DISCOVERY_RANGE)" in out, out
    assert len(children) == 3, children  # observer, monitor, recorder: no simulator
    for environ in children.values():
        assert (environ["ROS_DOMAIN_ID"], environ["ROS_AUTOMATIC_DISCOVERY_RANGE"]) == (domain, "LOCALHOST")
    # Piped: the live status as plain lines (wall seconds, no bar: a drive until stopped), the last before the summary.
    lines = [ln for ln in out.splitlines() if re.match(r"^\d+ s \| fl \d", ln)]
    assert lines and "\r" not in out and "\x1b[" not in out, out
    final = re.search(r"\| rr (\d+) -(\d+) (?:OK|WARN|ERROR|STALE)/\S+(?: input \w+)? \| bag [\d.]+ (?:B|KiB|MiB), "
                      r"\d+ files?$", lines[-1])
    assert final and int(final[1]) + int(final[2]) == published, out  # every sample used or counted lost
    # R_z estimated for each corner, around its own static load.
    reactions = {c: [m.wrench.force.z for m in peer.messages(f"/{c}/normal_reaction")] for c in CORNERS}
    for c in CORNERS:
        assert len(reactions[c]) > 0.8 * published, (c, len(reactions[c]), out)
        mean = sum(reactions[c]) / len(reactions[c])
        assert abs(mean - (SPRUNG[c] + UNSPRUNG) * G) < 0.05 * (SPRUNG[c] + UNSPRUNG) * G, (c, mean)
    # Alarms on /diagnostics, per corner; the traction status names where mu_px comes from.
    statuses = {(s.name, s.hardware_id): s.message for s in diagnostics.statuses}
    for c in CORNERS:
        assert {("monitor: bearing capacity", c), ("monitor: steering", c), ("observer: travel input", c)} <= set(
            statuses), statuses
    assert statuses[("monitor: traction", "fl")].endswith("mu_px from a parameter, no peak_friction topic yet")
    assert statuses[("monitor: traction", "rr")].endswith(
        "mu_px from the soil (Mohr-Coulomb at R_z,s), no peak_friction topic yet")
    # A finalized bag that rosbags reads: the driver's own topic is in it, split into several files.
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert len(meta["relative_file_paths"]) >= 2 and len(list(bag.glob("*.mcap"))) >= 2
    with AnyReader([bag]) as reader:
        counts = {c.topic: sum(1 for _ in reader.messages([c])) for c in reader.connections}
        types = {c.topic: c.msgtype for c in reader.connections}
        first = next(m for c, _, raw in reader.messages() if c.topic == "/driver/rr/shock_travel"
                     for m in [reader.deserialize(raw, c.msgtype)])
    for c in CORNERS:
        assert types[f"/driver/{c}/shock_travel"] == "sensor_msgs/msg/JointState"
        assert counts[f"/driver/{c}/shock_travel"] >= 0.9 * published, counts
        assert counts[f"/{c}/normal_reaction"] >= 0.8 * published, counts
    assert list(first.name) == ["rr_shock"]
    means = {c: sum(r) / len(r) for c, r in reactions.items()}
    print(f"rz vehicle: {published} samples per corner published at {RATE:g} Hz; R_z received "
          f"{ {c: len(r) for c, r in reactions.items()} }, mean { {c: round(m) for c, m in means.items()} } N; "
          f"bag files {len(meta['relative_file_paths'])}, counts {counts}")
    assert counts["/diagnostics"] > 0
    assert "/fl/suspension/travel" not in counts  # nothing publishes the simulator's topic
    # Offline, the bag's own parameter file (each corner's section included) gives the live figures.
    done = subprocess.run([str(Path(sys.executable).parent / "rz"), "analyze", str(bag), "--topic",
                           "travel=/driver/{corner}/shock_travel", "--json", str(tmp_path / "a.json")],
                          capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stderr
    offline = json.loads((tmp_path / "a.json").read_text())["corners"]
    for c in CORNERS:
        # the same estimates (a live reader matched late could miss a few: hence not exact)
        assert abs(offline[c]["estimated"] - counts[f"/{c}/normal_reaction"]) <= 5, (c, offline[c]["estimated"])
        assert offline[c]["r_z"]["mean_n"] == pytest.approx(means[c], rel=1e-3)


def _children_environ(pid: int) -> dict[int, dict[str, str]]:
    """The environment of each child process of ``pid`` (the nodes rz vehicle started)."""
    out = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            if int(fields[1]) == pid:
                raw = (stat.parent / "environ").read_bytes().decode(errors="replace")
                out[int(stat.parent.name)] = dict(p.split("=", 1) for p in raw.split("\0") if "=" in p)
        except (OSError, IndexError, ValueError):
            continue
    return out
