"""The soak script's CI variant: 30 s of 1 corner at 1 kHz in lockstep, no loss, flat memory.

In lockstep, as fast as the nodes go: whether this machine sustains the graph in real time is the figure
``bench/soak.py`` prints without ``--lockstep`` (4 corners by default); this test checks that no node
leaks and nothing is lost, whatever the machine.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from graph_helpers import ros_env

pytestmark = pytest.mark.graph

ROOT = Path(__file__).resolve().parents[2]  # `python -m bench.soak` runs from here


def test_thirty_second_soak_loses_nothing_and_memory_stays_flat(tmp_path: Path) -> None:
    env = ros_env()
    env["RZ_BENCH_DOMAIN"] = env["ROS_DOMAIN_ID"]
    out = tmp_path / "soak.json"
    done = subprocess.run([sys.executable, "-m", "bench.soak", "--duration", "30", "--corners", "fl", "--lockstep",
                           "--real-time-factor", "0", "--json", str(out)],
                          env=env, cwd=ROOT,
                          capture_output=True, text=True, timeout=400)
    print(done.stdout)
    assert out.exists(), f"soak.py wrote no figures (exit {done.returncode}):\n{done.stderr[-4000:]}"
    result = json.loads(out.read_text())
    assert result["graph_exit_status"] == 0, done.stdout[-2000:]
    assert result["counts"]["/fl/suspension/travel"] == 30000 and result["counts"]["/fl/normal_reaction"] > 29700
    assert result["lost_total"] == 0, result["lost"]
    roles = {name.split(" [")[0] for name in result["memory_growth"]}
    assert roles == {"rz_monitor.monitor_node", "rz_observer.observer_node", "sim_publisher.corner_sim",
                     "rz_bag.recorder_node"}, result["memory_growth"]
    assert result["memory_growth_max"] < 0.05, result["memory_growth"]
    assert result["latency"] == {}, "in lockstep the stamps are simulated time: no latency to measure"
    assert done.returncode == 0
