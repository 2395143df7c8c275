"""rz vehicle --streams vehicle: a vehicle whose driver publishes one /joint_states for every corner, no simulator.

In separate processes and composed in one (``--layout composed``), the same checks.

The driver is the test's own node: one JointState per sample at 500 Hz of wall time carrying the
four corners' joints (``<c>_shock``, the vehicle file's names) among a steering and two wheel
joints, in an order that changes every second. Real time, so what a busy machine loses is
counted, not ruled out. The bag is read back with rosbags, and ``rz analyze`` re-runs it with each
corner's own joint and mass.
"""

from __future__ import annotations

import math
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from graph_helpers import Diagnostics, Peer
from rosbags.highlevel import AnyReader
from sensor_msgs.msg import JointState
from vehicle_file import RATE, UNSPRUNG, G

from rz_ros.qos import SAMPLE_QOS

pytestmark = pytest.mark.realtime

CORNERS = ("fl", "fr", "rl", "rr")
SPRUNG = {"fl": 1221.7, "fr": 1221.7, "rl": 1000.0, "rr": 1000.0}
PARAMS = f"""\
/**:
  ros__parameters:
    rate_hz: {RATE}
    soil:
      name: norfolk_sandy_loam
""" + "".join(f"""/{c}/**:
  ros__parameters:
    joint_name: {c}_shock
""" + (f"""    corner:
      sprung_mass: {SPRUNG[c]}
""" if c.startswith("r") else "") for c in CORNERS)


def _travel(k: int, c: int) -> float:
    return 0.002 * math.sin(2.0 * math.pi * 1.5 * k / RATE + c)


@pytest.mark.parametrize("layout", ["processes", "composed"])
def test_one_joint_states_topic_serves_every_corner(tmp_path: Path, peer: Peer, layout: str) -> None:
    from rz_interfaces.msg import WheelLoads

    params = tmp_path / "my_vehicle.yaml"
    params.write_text(PARAMS)
    bag = tmp_path / "drive"
    proc = subprocess.Popen(
        [str(Path(sys.executable).parent / "rz"), "vehicle", "--streams", "vehicle", "--layout", layout, "--params",
         str(params), "--record", str(bag)], env=peer.env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    published = 0
    try:
        publisher = peer.node.create_publisher(JointState, "/joint_states", SAMPLE_QOS)
        peer.keep("/vehicle/normal_reaction", WheelLoads, SAMPLE_QOS)
        diagnostics = Diagnostics(peer)
        assert peer.spin_until(lambda: proc.poll() is not None or publisher.get_subscription_count() >= 2, 90.0)
        assert proc.poll() is None, proc.communicate()[0]
        peer.spin_for(2.0)  # DDS matching lags the graph
        start_ns, start = time.time_ns(), time.monotonic()
        while published < 4 * RATE:
            due = min(int((time.monotonic() - start) * RATE) + 1, int(4 * RATE))
            for k in range(published, due):
                joints = [(f"{c}_shock", _travel(k, i)) for i, c in enumerate(CORNERS)]
                joints += [("steering", 0.1), ("fl_wheel", 0.01 * k), ("rr_wheel", 0.01 * k)]
                order = np.random.default_rng(int(k // RATE)).permutation(len(joints))
                msg = JointState(name=[joints[i][0] for i in order], position=[joints[i][1] for i in order])
                msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(start_ns + round(k * 1e9 / RATE), 10**9)
                publisher.publish(msg)
            published = due
            peer.spin_for(0.002)
        peer.spin_for(3.0)
    finally:
        running = proc.poll() is None
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=90)
    print(out)
    assert running and proc.returncode == 0, out
    # the vehicle observer, the vehicle monitor, the recorder; composed, in one process (R_z handed over in process,
    # and to this test's reader over DDS)
    assert ("rz vehicle: 3 nodes" if layout == "processes" else "rz vehicle: 1 process (observer, monitor, recorder)"
            ) in out, out
    loads: list[Any] = peer.messages("/vehicle/normal_reaction")
    assert len(loads) > 0.8 * published, (len(loads), published)
    for i, c in enumerate(CORNERS):  # each corner around its own static load, the rear ones lighter
        values = [m.normal_reaction[i] for m in loads if m.state[i] & 1]
        assert len(values) > 0.7 * published, (c, len(values))
        static = (SPRUNG[c] + UNSPRUNG) * G
        assert abs(sum(values) / len(values) - static) < 0.05 * static, (c, sum(values) / len(values))
    statuses = {(s.name, s.hardware_id) for s in diagnostics.statuses}
    for c in CORNERS:
        assert {("observer: travel input", c), ("monitor: traction", c)} <= statuses, statuses
    assert ("monitor: load balance", "vehicle") in statuses
    with AnyReader([bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts["/joint_states"] >= 0.9 * published and counts["/vehicle/normal_reaction"] >= 0.8 * published
    assert counts["/vehicle/margins"] > 0 and counts["/diagnostics"] > 0
    # rz analyze re-runs every corner on its own joint (<c>_shock) with its own mass, as the live observer did.
    from rz_bringup.analyze import analyze_bag

    analysed = analyze_bag(bag)["corners"]
    assert set(analysed) == set(CORNERS), analysed.keys()
    for i, c in enumerate(CORNERS):
        live = [m.normal_reaction[i] for m in loads if m.state[i] & 1]
        static = (SPRUNG[c] + UNSPRUNG) * G
        mean = analysed[c]["r_z"]["mean_n"]
        assert abs(mean - static) < 0.05 * static and abs(mean - sum(live) / len(live)) < 0.01 * static, (c, mean)
