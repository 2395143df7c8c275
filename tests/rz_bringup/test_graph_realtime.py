"""The graph off and on the wall clock: --real-time-factor, in real time and as lockstep's cap.

Real time is the behaviour here, so these drives are not run as fast as the nodes go.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from graph_helpers import rz
from rosbags.highlevel import AnyReader

pytestmark = pytest.mark.realtime


def test_off_wall_clock_time_every_node_follows_the_simulators_clock(tmp_path: Path) -> None:
    """--real-time-factor 0.5: the nodes run on /clock (use_sim_time), their discovery and staleness
    timers on the steady clock; the drive is recorded and estimated whole, at half the wall clock's pace
    (in lockstep, so that a loaded machine loses nothing of it)."""
    bag = tmp_path / "drive"
    done = rz("graph", "--lockstep", "--duration", "2", "--bag", str(bag), "--real-time-factor", "0.5", "--quiet")
    assert done.returncode == 0, done.stdout + done.stderr
    assert "dropped (stamp gaps): none" in done.stdout, done.stdout
    assert "use_sim_time: true" in (bag / "params.yaml").read_text()
    with AnyReader([bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts["/fl/suspension/travel"] == 2000
    assert 2000 - 200 <= counts["/fl/normal_reaction"] < 2000  # every sample once the estimate has settled
    log = (tmp_path / ".drive.run" / "logs" / "corner_sim.log").read_text()
    found = re.search(r"done: 4 s simulated in ([\d.]+) s of wall time", log)  # 2 s of samples, 2 s of tail
    assert found is not None and float(found[1]) >= 8.0 - 0.02, log  # at half speed at most


def test_the_real_time_factor_caps_a_lockstep_drive(tmp_path: Path) -> None:
    """--lockstep --real-time-factor 1: never faster than the wall clock, the tail (lockstep.tail, 2 s) included."""
    bag = tmp_path / "drive"
    done = rz("graph", "--lockstep", "--duration", "1", "--bag", str(bag), "--quiet")
    assert done.returncode == 0, done.stdout + done.stderr
    assert "dropped (stamp gaps): none" in done.stdout, done.stdout
    log = (tmp_path / ".drive.run" / "logs" / "corner_sim.log").read_text()
    found = re.search(r"every consumer has caught up; done: 3 s simulated in ([\d.]+) s of wall time", log)
    assert found is not None, log
    assert float(found[1]) >= 3.0 - 0.01  # 1 s of samples and 2 s of tail, at most at real time
