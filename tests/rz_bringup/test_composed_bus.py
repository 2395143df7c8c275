"""``rz graph --layout composed`` takes its own data topics in process (rz_ros.local_bus), and loses nothing.

While the composed vehicle graph drives (in lockstep, paced at real time), an outside node counts
no DDS reader on ``/joint_states`` or ``/vehicle/normal_reaction``: the observer, the monitor and the
recorder take them in process. The bag still holds every sample of both, with no stamp gap, and every
margins window the monitor (in process too) closes from the estimates' settling on.
(The same drive's bag equals the processes' sample for sample: ``test_vehicle_streams.py``.)
"""

from __future__ import annotations

import subprocess
import time
from pathlib import Path

import pytest
from graph_helpers import RZ, Peer, ros_env

from rz_bag.metadata import load_metadata
from rz_model.estimation.observer import EstimatorParams, NormalReactionObserver
from rz_model.parameters.params import CornerParams, SuspensionMode

pytestmark = pytest.mark.graph

SETTLE = NormalReactionObserver(CornerParams(), SuspensionMode.ACTIVE, EstimatorParams(), 1000.0).settle_samples


def test_a_composed_graph_takes_its_own_data_topics_in_process(tmp_path: Path) -> None:
    env = ros_env()
    bag = tmp_path / "bag"
    duration = 6.0
    graph = subprocess.Popen([RZ, "graph", "--lockstep", "--real-time-factor", "1", "--layout", "composed", "--streams",
                              "vehicle", "--corners", "fl,fr,rl,rr", "--duration", str(duration), "--mode", "active",
                              "--bag", str(bag), "--quiet"],
                             env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    peer = Peer(env, "bus_counter")
    try:
        seen: dict[str, int] = {"/joint_states": -1, "/vehicle/normal_reaction": -1}
        end = time.monotonic() + 60.0
        while time.monotonic() < end and graph.poll() is None:
            publishers = {t: peer.node.count_publishers(t) for t in seen}
            if all(publishers.values()):  # the drive's writers are up: count the readers
                time.sleep(2.0)
                seen = {t: peer.node.count_subscribers(t) for t in seen}
                break
            time.sleep(0.1)
        out, _ = graph.communicate(timeout=120)
    finally:
        peer.close()
    assert graph.returncode == 0, out
    assert seen == {"/joint_states": 0, "/vehicle/normal_reaction": 0}, out
    counts = {t.name: t.message_count for t in load_metadata(bag).topics}
    samples = round(1000 * duration)
    assert counts["/joint_states"] == counts["/vehicle/ground_truth/normal_reaction"] == samples
    assert counts["/vehicle/normal_reaction"] == samples  # one WheelLoads per sample, whatever each corner's state
    # The monitor took them in process too: every margins window from the estimates' settling on.
    assert counts["/vehicle/margins"] == (samples - SETTLE - 1) // 20
    assert "dropped (stamp gaps): none" in out
