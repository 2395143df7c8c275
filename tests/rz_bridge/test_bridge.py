"""The live bridge with real clients: Foxglove's own ``@foxglove/ws-protocol`` client (run with node)
against the bridge of a live 1-corner ``rz graph --foxglove --lockstep`` at 1 kHz, paced at a quarter of real
time (``--real-time-factor 0.25``, a quarter of the CPU of real time).

One graph serves every test of the module (one start-up on a loaded machine): while it runs, a
second bridge tries the same port, the client listens and decodes with ``@foxglove/rosmsg2-serialization``
from the advertised schema, and a client connects and disconnects 100 times. The drive is far longer than
the clients need however slow the machine, and SIGINT ends it once they are done; the bag is finalized
all the same. The bag (read with rosbags, an independent reader) is the oracle for the values and for loss.
In lockstep the bridge is one of the consumers the simulator waits for, so neither the graph nor
the bridge loses a sample however busy the machine; how fast a bridge relays in real time is a
figure of ``bench/bench_bridge.py``.
"""

from __future__ import annotations

import itertools
import json
import shutil
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any, NamedTuple

import psutil
import pytest
from graph_helpers import ros_env
from rosbags.highlevel import AnyReader

pytestmark = pytest.mark.graph

JS = Path(__file__).resolve().parents[1] / "js"
CLIENT = JS / "foxglove_client.js"
RZ = str(Path(sys.executable).parent / "rz")
DURATION = 3600.0  # simulated seconds the drive would last: SIGINT ends it once the clients are done
WINDOW = 50  # lockstep.window in samples (0.05 s at 1 kHz): what the simulator may be ahead when stopped
RATE = 1000.0  # Hz
STEP_NS = round(1e9 / RATE)
CYCLES = 100
SAMPLE_TOPICS = ("/fl/suspension/travel", "/fl/ground_truth/normal_reaction", "/fl/normal_reaction")
TYPES = {
    "/fl/suspension/travel": "sensor_msgs/msg/JointState", "/fl/ground_truth/normal_reaction":
    "geometry_msgs/msg/WrenchStamped", "/fl/ground_truth/state": "sensor_msgs/msg/JointState",
    "/fl/peak_friction": "geometry_msgs/msg/Vector3Stamped", "/fl/normal_reaction": "geometry_msgs/msg/WrenchStamped",
    "/fl/margins": "geometry_msgs/msg/Vector3Stamped", "/fl/limits": "geometry_msgs/msg/Vector3Stamped",
    "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
}


class Run(NamedTuple):
    bag: Path
    graph: subprocess.CompletedProcess[str]
    listened: list[dict[str, Any]]
    second: subprocess.CompletedProcess[str]
    cycles: subprocess.CompletedProcess[str]
    before: tuple[int, int]  # the bridge's open files and threads, before and after the cycles
    after: tuple[int, int]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _bridge_process(graph: subprocess.Popen[str]) -> psutil.Process | None:
    for child in psutil.Process(graph.pid).children(recursive=True):
        try:
            if "rz_bridge.bridge_node" in " ".join(child.cmdline()):
                return child
        except psutil.Error:
            continue
    return None


def _usage(proc: psutil.Process) -> tuple[int, int]:
    return proc.num_fds(), proc.num_threads()


def _node(*args: str, timeout: float) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["node", str(CLIENT), *args], capture_output=True, text=True, timeout=timeout, cwd=JS)


def _wait_listening(port: int, deadline: float) -> None:
    while time.monotonic() < deadline:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.2)
    pytest.fail(f"the bridge never listened on 127.0.0.1:{port}")


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Run]:
    if shutil.which("node") is None or not (JS / "node_modules" / "@foxglove" / "ws-protocol").is_dir():
        pytest.fail(f"node and the npm packages of {JS / 'package.json'} are needed: `make test-deps` installs them")
    bag = tmp_path_factory.mktemp("bridge") / "bag"
    port = _free_port()
    env = ros_env()
    graph = subprocess.Popen([RZ, "graph", "--lockstep", "--real-time-factor", "0.25", "--duration", str(DURATION),
                              "--bag", str(bag), "--foxglove", str(port)], env=env, stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True)
    try:
        _wait_listening(port, time.monotonic() + 60)
        url = f"ws://127.0.0.1:{port}"
        # First, while the drive surely runs: a second bridge on the taken port (a listen that waits long on a slow
        # machine must not leave it to bind a port the ended drive has freed).
        second = subprocess.run([RZ, "bridge", "--address", f"127.0.0.1:{port}"], env=env, capture_output=True,
                                text=True, timeout=60)
        # 4 s from the first R_z, and until /diagnostics (1 Hz of simulated time) has come too, however slow the drive
        listen = _node("listen", url, "4", "/fl/normal_reaction", "/diagnostics", timeout=90)
        listened = [json.loads(line) for line in listen.stdout.splitlines()]
        bridge = _bridge_process(graph)
        assert bridge is not None, "no bridge process under rz graph"
        before = _usage(bridge)
        cycles = _node("cycles", url, str(CYCLES), timeout=120)
        time.sleep(0.5)  # the last unsubscription reaches the node within a tick
        after = _usage(bridge)
        assert graph.poll() is None, "the drive ended before the clients were done"
        graph.send_signal(signal.SIGINT)
        out, _ = graph.communicate(timeout=120)
    finally:
        if graph.poll() is None:
            graph.kill()
            print(graph.communicate()[0])  # what rz graph said, shown with a failure of the clients
    yield Run(bag, subprocess.CompletedProcess(graph.args, graph.returncode, out, ""), listened, second, cycles,
              before, after)


def _bag(bag: Path, topic: str) -> list[Any]:
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        return [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(connections=conns)]


def _stamp(header: Any) -> int:
    return int(header["stamp"]["sec"]) * 1_000_000_000 + int(header["stamp"]["nanosec"])


def test_graph_ran_whole_and_lost_nothing(run: Run) -> None:
    assert run.graph.returncode == 0, run.graph.stdout
    assert "dropped (stamp gaps): none" in run.graph.stdout
    travel: list[int] = []
    for topic in SAMPLE_TOPICS:  # reliable per-sample topics, through every client connect and disconnect
        stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in _bag(run.bag, topic)]
        travel = travel or stamps
        # every sample from the first to the last, one period apart (the observer starts publishing after its
        # warm-up, so its first stamp is later); stopped by SIGINT, a consumer may end up to the lockstep window
        # before the simulator's last sample, never further
        assert 0 <= travel[-1] - stamps[-1] <= WINDOW * STEP_NS, topic
        assert {b - a for a, b in itertools.pairwise(stamps)} == {STEP_NS}, topic
        assert len(stamps) >= 100, topic  # at least what the listening client was sent (below)


def test_channels_are_advertised_with_their_schemas(run: Run) -> None:
    channels = {e["topic"]: e for e in run.listened if e["event"] == "channel"}
    for topic, type_name in TYPES.items():
        assert topic in channels, f"{topic} not advertised; got {sorted(channels)}"
        ch = channels[topic]
        assert (ch["encoding"], ch["schemaName"], ch["schemaEncoding"]) == ("cdr", type_name, "ros2msg")
        assert ch["schemaLength"] > 0


def test_messages_arrive_in_order_without_a_gap_and_equal_the_bag(run: Run) -> None:
    got = [e for e in run.listened if e["event"] == "message" and e["topic"] == "/fl/normal_reaction"]
    assert len(got) >= 100, f"{len(got)} messages of /fl/normal_reaction in 4 s"
    stamps = [_stamp(e["value"]["header"]) for e in got]
    steps = {b - a for a, b in itertools.pairwise(stamps)}
    assert steps == {STEP_NS}, f"not every {STEP_NS} ns sample arrived in order: steps {sorted(steps)[:5]} ns"
    truth = {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec: m for m in _bag(run.bag, "/fl/normal_reaction")}
    for e in got:
        recorded = truth[_stamp(e["value"]["header"])]
        assert e["value"]["wrench"]["force"]["z"] == recorded.wrench.force.z
        assert e["value"]["header"]["frame_id"] == recorded.header.frame_id


def _statuses(statuses: list[Any]) -> list[tuple[Any, ...]]:
    return [(int.from_bytes(s.level) if isinstance(s.level, bytes) else int(s.level), s.message, s.hardware_id,
             [(v.key, v.value) for v in s.values]) for s in statuses]


def test_diagnostics_decode_to_the_bags(run: Run) -> None:
    got = [e["value"] for e in run.listened if e["event"] == "message" and e["topic"] == "/diagnostics"]
    assert got, "no /diagnostics message"
    # By (stamp, status names): on the simulated clock of lockstep several messages can share a stamp.
    recorded: dict[tuple[int, tuple[str, ...]], list[list[tuple[Any, ...]]]] = {}
    for m in _bag(run.bag, "/diagnostics"):
        key = (m.header.stamp.sec * 10**9 + m.header.stamp.nanosec, tuple(s.name for s in m.status))
        recorded.setdefault(key, []).append(_statuses(m.status))
    # Each publisher's statuses after the stamp of its first recorded one: one the bridge passed on
    # before the recorder had discovered that publisher (DDS discovery on a busy machine) is not the
    # bag's to hold, and in lockstep such a message can share its stamp with the first recorded one.
    first: dict[tuple[str, ...], int] = {}
    for stamp, names in sorted(recorded):
        first.setdefault(names, stamp)
    checked = 0
    for value in got:
        key = (_stamp(value["header"]), tuple(s["name"] for s in value["status"]))
        if key[0] <= first.get(key[1], 2**63):
            continue
        checked += 1
        decoded = [(s["level"], s["message"], s["hardware_id"], [(v["key"], v["value"]) for v in s["values"]])
                   for s in value["status"]]
        assert decoded in recorded.get(key, []), key
    assert checked >= len(got) // 2, f"only {checked} of {len(got)} statuses after the recorder heard their publisher"


def test_a_second_bind_on_the_port_is_refused_in_one_line(run: Run) -> None:
    assert run.second.returncode == 1
    lines = [ln for ln in run.second.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, run.second.stderr
    assert lines[0].startswith("error: foxglove bridge: cannot listen on 127.0.0.1:")
    assert "in use" in lines[0]


def test_connect_disconnect_cycles_leak_nothing(run: Run) -> None:
    assert run.cycles.returncode == 0, run.cycles.stderr
    assert json.loads(run.cycles.stdout.splitlines()[-1]) == {"cycles": CYCLES, "messages": CYCLES}
    fds, threads = run.before
    assert run.after[0] <= fds + 2, f"open files {run.before[0]} -> {run.after[0]} over {CYCLES} clients"
    assert run.after[1] <= threads + 2, f"threads {run.before[1]} -> {run.after[1]} over {CYCLES} clients"
