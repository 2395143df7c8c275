"""Lockstep (rz graph --lockstep): nothing lost under load, the same drive whatever the load, and a bounded stop.

Oracles: the bag read back (every stamp on the grid, each travel sample estimated), and ``rz
analyze`` of the same bag (the observer and monitor rerun offline, sample for sample).
"""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from pathlib import Path
from typing import NamedTuple

import numpy as np
import psutil
import pytest
import yaml
from graph_helpers import RZ, lockstep_graph, ros_env, wait_for_status
from rosbags.highlevel import AnyReader

from rz_bag.series import load_series
from rz_bringup.analyze import observer_output
from rz_bringup.summary import dropped_from_stamps

pytestmark = pytest.mark.graph

CORNERS = ("fl", "fr", "rl", "rr")
BUSY = "while True: pass"


@contextmanager
def busy(processes: int) -> Iterator[None]:
    """``processes`` CPU-bound processes at normal priority beside the block."""
    hogs = [subprocess.Popen([sys.executable, "-c", BUSY]) for _ in range(processes)]
    try:
        yield
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()


class Drives(NamedTuple):
    quiet: Path  # 1 corner, nothing beside it
    loaded: Path  # the same drive beside three busy processes
    loaded_four: Path  # 4 corners beside three busy processes


@pytest.fixture(scope="module")
def drives(tmp_path_factory: pytest.TempPathFactory) -> Drives:
    """The same 1-corner drive (active, class E, 2 s) quiet and beside three busy processes; 4 corners loaded (1 s).

    The two loaded drives run at the same time, beside the same three busy processes (each is then load to the
    other as well), so that the busy processes take the machine from the rest of the suite only once."""
    tmp = tmp_path_factory.mktemp("lockstep")
    bags = Drives(tmp / "quiet", tmp / "loaded", tmp / "loaded_four")
    args = ("--mode", "active", "--terrain-class", "E")

    def drive(bag: Path, corners: str, seconds: int, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
        return lockstep_graph(*args, "--duration", str(seconds), "--corners", corners, "--bag", str(bag), env=env)

    done = [drive(bags.quiet, "fl", 2, ros_env())]
    loaded = [(bags.loaded, "fl", 2, ros_env()), (bags.loaded_four, "fl,fr,rl,rr", 1, ros_env())]
    with busy(3), ThreadPoolExecutor(len(loaded)) as pool:
        done += list(pool.map(lambda a: drive(*a), loaded))
    for ran in done:
        assert ran.returncode == 0, ran.stdout + ran.stderr
        assert "dropped (stamp gaps): none" in ran.stdout
    return bags


def _every_sample_estimated(bag: Path, corners: tuple[str, ...], samples: int) -> None:
    series, _ = load_series(bag)
    for topic, s in series.items():
        assert dropped_from_stamps(s.stamps_ns) == 0, topic  # no stamp gap in any topic
    for corner in corners:
        travel = series[f"/{corner}/suspension/travel"]
        est = series[f"/{corner}/normal_reaction"]
        assert travel.count == samples and series[f"/{corner}/ground_truth/normal_reaction"].count == samples
        assert est.count >= samples - 200
        assert np.array_equal(est.stamps_ns, travel.stamps_ns[samples - est.count:])  # each one once settled
        stamps, r_z = observer_output(bag, corner)  # rz analyze's observer over the recorded travel
        assert np.array_equal(stamps, est.stamps_ns)
        assert np.allclose(r_z, est.values[:, 0], rtol=0, atol=1e-6)


def test_nothing_is_lost_beside_three_busy_processes(drives: Drives) -> None:
    _every_sample_estimated(drives.loaded, ("fl",), 2000)
    _every_sample_estimated(drives.loaded_four, CORNERS, 1000)


def _drive_record(bag: Path) -> tuple[dict[str, tuple[np.ndarray, np.ndarray]], list[tuple[str, int, str, str | None]]]:
    """Per /fl topic (stamps from the first travel sample, values); the monitor's level transitions."""
    series, events = load_series(bag)
    start = series["/fl/suspension/travel"].stamps_ns[0]
    transitions, last = [], {}
    for e in events:
        if e.name.startswith("monitor:") and last.get(e.name) != e.level:
            last[e.name] = e.level
            transitions.append((e.name, e.level, e.message, e.values.get("R_z [N]")))
    return {topic: (s.stamps_ns - start, s.values) for topic, s in series.items() if topic.startswith("/fl/")}, \
        transitions


def test_a_loaded_machine_changes_no_estimate_and_no_alarm(drives: Drives) -> None:
    """The same seed in lockstep, with and without load: the same travel, estimates and alarm transitions."""
    (quiet, quiet_alarms), (loaded, loaded_alarms) = _drive_record(drives.quiet), _drive_record(drives.loaded)
    assert quiet.keys() == loaded.keys()
    for topic in quiet:
        assert np.array_equal(quiet[topic][0], loaded[topic][0]), topic  # the same samples, stamp for stamp
        assert np.array_equal(quiet[topic][1], loaded[topic][1]), topic  # and values, to the bit
    assert [t for t in quiet_alarms if t[1] != 3] == [t for t in loaded_alarms if t[1] != 3]
    assert any(level == 1 for _, level, _, _ in quiet_alarms)  # the drive raises an alarm to compare


def _graph(bag: Path, params: Path | None = None) -> tuple[subprocess.Popen[str], dict[str, str]]:
    env = ros_env()
    args = [RZ, "graph", "--lockstep", "--real-time-factor", "0", "--duration", "60", "--quiet", "--bag", str(bag)]
    if params is not None:
        args += ["--params", str(params)]
    proc = subprocess.Popen(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    return proc, env


def _observer(graph: subprocess.Popen[str]) -> psutil.Process:
    for child in psutil.Process(graph.pid).children(recursive=True):
        if "rz_observer.observer_node" in " ".join(child.cmdline()):
            return child
    raise AssertionError("no observer process")


def _readable(bag: Path) -> int:
    """The finalized bag's travel count (metadata and MCAP agree)."""
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    with AnyReader([bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]} == counts
    return counts["/fl/suspension/travel"]


def test_a_killed_observer_stops_the_drive_at_once_and_leaves_a_readable_bag(tmp_path: Path) -> None:
    bag = tmp_path / "drive"
    graph, env = _graph(bag)
    recording = wait_for_status(env, "recorder: bag", lambda values: int(values.get("messages", 0)) >= 5000, 90.0)
    assert recording is not None
    _observer(graph).kill()
    killed = time.monotonic()
    out, _ = graph.communicate(timeout=60)
    print(f"rz graph ended {time.monotonic() - killed:.1f} s after the kill")
    assert graph.returncode == 1, out
    assert "rz graph: /observer exited with -9" in out, out
    assert _readable(bag) > 1000


def test_a_hung_observer_stops_the_drive_after_the_lockstep_timeout_naming_it(tmp_path: Path) -> None:
    """SIGSTOP: the observer's process is there but makes no progress; the simulator gives up after
    lockstep.timeout (2 s here) and names it, and the drive stops with a finalized bag."""
    bag = tmp_path / "drive"
    params = tmp_path / "timeout.yaml"
    params.write_text("/**:\n  ros__parameters:\n    lockstep: {timeout: 2.0}\n")
    graph, env = _graph(bag, params)
    recording = wait_for_status(env, "recorder: bag", lambda values: int(values.get("messages", 0)) >= 5000, 90.0)
    assert recording is not None
    observer = _observer(graph)
    observer.send_signal(signal.SIGSTOP)
    stopped = time.monotonic()
    log = tmp_path / ".drive.run" / "logs" / "corner_sim.log"
    try:
        while "lockstep:" not in log.read_text() and time.monotonic() - stopped < 60.0:
            time.sleep(0.1)
        gave_up = time.monotonic() - stopped
    finally:  # the stopped observer would answer the shutdown's SIGINT only after 5 s of SIGTERM escalation
        observer.send_signal(signal.SIGCONT)
    out, _ = graph.communicate(timeout=60)
    print(f"the simulator gave up {gave_up:.1f} s after the observer stopped; rz graph ended "
          f"{time.monotonic() - stopped:.1f} s after")
    assert graph.returncode == 1, out
    reason = [line for line in out.splitlines() if "lockstep:" in line]
    # It names the node it waited on, after at least lockstep.timeout (how much later it looked depends on the
    # machine's load, so that is not asserted).
    waited = re.search(r"lockstep: /fl/observer made no progress for (\d+\.\d) s", reason[0]) if reason else None
    assert len(reason) == 1 and waited is not None and float(waited.group(1)) >= 2.0, out
    assert reason[0].endswith(": stopping the drive")
    assert _readable(bag) > 1000
