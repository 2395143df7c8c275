"""ProcessGroup with real child processes: start, logs, and the SIGINT -> SIGTERM -> SIGKILL escalation."""

from __future__ import annotations

import signal
import sys
import time
from pathlib import Path

import pytest

from rz_bringup.launch_yaml import LaunchError, NodeSpec
from rz_bringup.processes import ExitStatus, ProcessGroup, ProcessGroupError, log_file_name

pytestmark = pytest.mark.offline

# Each script installs its handlers, then says "ready"; signalling earlier would hit the default handlers.
SCRIPTS = {
    "clean": """
import signal, sys, time
signal.signal(signal.SIGINT, lambda *_: sys.exit(0))
print("ready", flush=True)
while True:
    time.sleep(0.02)
""",
    "stubborn": """
import signal, time
signal.signal(signal.SIGINT, signal.SIG_IGN)
print("ready", flush=True)
while True:
    time.sleep(0.02)
""",
    "deaf": """
import signal, time
signal.signal(signal.SIGINT, signal.SIG_IGN)
signal.signal(signal.SIGTERM, signal.SIG_IGN)
print("ready", flush=True)
while True:
    time.sleep(0.02)
""",
    "quits": """
import sys
print("ready", flush=True)
print("bye", file=sys.stderr, flush=True)
sys.exit(3)
""",
    "env": """
import os
print("ready", os.environ.get("RZ_TEST_VALUE"), os.environ.get("PYTHONUNBUFFERED"), flush=True)
""",
}


def script_command(spec: NodeSpec) -> list[str]:
    return [sys.executable, "-c", SCRIPTS[spec.executable]]


def node(executable: str, name: str | None = None, namespace: str | None = None) -> NodeSpec:
    return NodeSpec(pkg="test", executable=executable, name=name or executable, namespace=namespace)


def wait_ready(group: ProcessGroup, timeout: float = 20.0) -> None:
    deadline = time.monotonic() + timeout
    pending = set(group.names)
    while pending and time.monotonic() < deadline:
        pending = {n for n in pending if "ready" not in group.log_path(n).read_text()}  # type: ignore[union-attr]
        time.sleep(0.02)
    assert not pending, f"children never became ready: {pending}"


def test_shutdown_escalates_sigint_sigterm_sigkill(tmp_path: Path) -> None:
    group = ProcessGroup(tmp_path, command=script_command)
    group.start([node("clean"), node("stubborn", namespace="/fl"), node("deaf", namespace="/fl/sim")])
    wait_ready(group)
    assert group.poll() == {"/clean": None, "/fl/stubborn": None, "/fl/sim/deaf": None}
    began = time.monotonic()
    result = group.shutdown(sigint_timeout=1.0, sigterm_timeout=1.0)
    elapsed = time.monotonic() - began
    assert result == {
        "/clean": ExitStatus(0, "sigint"),
        "/fl/stubborn": ExitStatus(-signal.SIGTERM, "sigterm"),
        "/fl/sim/deaf": ExitStatus(-signal.SIGKILL, "sigkill"),
    }
    assert result["/clean"] == (0, "sigint")  # plain tuples compare too
    assert 1.8 <= elapsed < 10.0  # both timeouts ran out, and not much more
    assert group.poll() == {"/clean": 0, "/fl/stubborn": -signal.SIGTERM, "/fl/sim/deaf": -signal.SIGKILL}


def test_sigterm_step_is_skipped_when_sigint_suffices(tmp_path: Path) -> None:
    group = ProcessGroup(tmp_path, command=script_command)
    group.start([node("clean", "a"), node("clean", "b")])
    wait_ready(group)
    began = time.monotonic()
    assert group.shutdown(sigint_timeout=60.0, sigterm_timeout=60.0) == {
        "/a": ExitStatus(0, "sigint"), "/b": ExitStatus(0, "sigint")}
    assert time.monotonic() - began < 30.0  # does not sit out the 60 s timeout once everyone is gone


def test_stubborn_child_waits_out_only_the_sigint_timeout(tmp_path: Path) -> None:
    group = ProcessGroup(tmp_path, command=script_command)
    group.start([node("stubborn")])
    wait_ready(group)
    began = time.monotonic()
    assert group.shutdown(sigint_timeout=1.0, sigterm_timeout=60.0) == {"/stubborn": (-signal.SIGTERM, "sigterm")}
    assert 0.8 <= time.monotonic() - began < 30.0  # the SIGINT timeout, not the 60 s SIGTERM one


def test_exited_child_is_reported_with_its_code_and_shutdown_twice_is_harmless(tmp_path: Path) -> None:
    group = ProcessGroup(tmp_path, command=script_command)
    group.start([node("quits"), node("clean")])
    wait_ready(group)
    deadline = time.monotonic() + 20.0
    while group.poll()["/quits"] is None and time.monotonic() < deadline:
        time.sleep(0.02)
    assert group.poll() == {"/quits": 3, "/clean": None}
    first = group.shutdown(sigint_timeout=5.0)
    assert first == {"/quits": ExitStatus(3, "exited"), "/clean": ExitStatus(0, "sigint")}
    began = time.monotonic()
    assert group.shutdown() == first
    assert time.monotonic() - began < 5.0  # sends nothing and waits for nothing
    with pytest.raises(ProcessGroupError, match="start\\(\\) may be called once"):
        group.start([node("clean", "again")])


def test_log_files_are_named_by_namespace_and_name_and_catch_stderr(tmp_path: Path) -> None:
    logs = tmp_path / "logs"
    with ProcessGroup(logs, command=script_command) as group:
        group.start([node("quits", "q", "/fl/sim")])
        assert group.wait(timeout=20.0) == {"/fl/sim/q": 3}
    assert group.log_path("/fl/sim/q") == logs / "fl_sim_q.log"
    assert (logs / "fl_sim_q.log").read_text().splitlines() == ["ready", "bye"]
    assert log_file_name(NodeSpec("p", "exec_only")) == "exec_only.log"


def test_environment_is_passed_through_with_unbuffered_python(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("RZ_TEST_VALUE", "inherited")
    with ProcessGroup(tmp_path / "a", command=script_command) as group:
        group.start([node("env")])
        group.wait(timeout=20.0)
    assert (tmp_path / "a" / "env.log").read_text().split() == ["ready", "inherited", "1"]
    with ProcessGroup(tmp_path / "b", env={"RZ_TEST_VALUE": "given", "PYTHONUNBUFFERED": "0"},
                      command=script_command) as group:
        group.start([node("env")])
        group.wait(timeout=20.0)
    assert (tmp_path / "b" / "env.log").read_text().split() == ["ready", "given", "0"]


def test_wait_returns_at_the_timeout_while_children_run(tmp_path: Path) -> None:
    with ProcessGroup(tmp_path, command=script_command) as group:
        group.start([node("clean")])
        began = time.monotonic()
        assert group.wait(timeout=0.3) == {"/clean": None}
        assert 0.25 <= time.monotonic() - began < 30.0  # the child runs on: only the timeout ends the wait


def test_context_manager_shuts_down_on_error(tmp_path: Path) -> None:
    with pytest.raises(RuntimeError, match="boom"), \
            ProcessGroup(tmp_path, command=script_command, sigint_timeout=0.5) as group:
        group.start([node("clean"), node("stubborn")])
        wait_ready(group)
        pid = group.pid("/clean")
        began = time.monotonic()  # the shutdown only, not the start-up
        raise RuntimeError("boom")
    assert group.poll() == {"/clean": 0, "/stubborn": -signal.SIGTERM}
    assert group.shutdown() == {"/clean": (0, "sigint"), "/stubborn": (-signal.SIGTERM, "sigterm")}
    assert pid > 0
    assert time.monotonic() - began < 4.5  # the group's own sigint_timeout applied, not the 5 s default


def test_duplicate_names_are_refused_before_anything_starts(tmp_path: Path) -> None:
    group = ProcessGroup(tmp_path, command=script_command)
    with pytest.raises(ProcessGroupError) as err:
        group.start([node("clean", "x", "/fl"), node("deaf", "x", "/fl")])
    assert str(err.value) == ("two nodes are named '/fl/x' (test/deaf and test/clean); give them distinct names "
                              "or namespaces")
    assert group.names == []
    with pytest.raises(ProcessGroupError, match=r"would share the log file 'a_b_c\.log'"):
        ProcessGroup(tmp_path, command=script_command).start([node("clean", "b_c", "/a"), node("clean", "c", "/a_b")])


def test_failed_start_stops_the_children_already_started(tmp_path: Path) -> None:
    def command(spec: NodeSpec) -> list[str]:
        if spec.executable == "missing":
            return [str(tmp_path / "no-such-program")]
        return script_command(spec)

    group = ProcessGroup(tmp_path, command=command)
    with pytest.raises(ProcessGroupError, match=r"^cannot start node '/missing': "):
        group.start([node("clean"), node("missing")])
    assert group.poll()["/clean"] is not None  # already stopped
    assert group.shutdown() == {"/clean": group.shutdown()["/clean"]}


def test_unknown_executable_starts_nothing(tmp_path: Path) -> None:
    group = ProcessGroup(tmp_path)  # the real command_for
    with pytest.raises(LaunchError, match=r"^no runnable module for pkg 'test' exec 'clean'"):
        group.start([NodeSpec("rz_bag", "recorder"), node("clean")])
    assert group.names == []
    assert list(tmp_path.iterdir()) == []


def test_inherited_output_has_no_log_file(capfd) -> None:
    with ProcessGroup(command=script_command) as group:
        group.start([node("quits")])
        assert group.wait(timeout=20.0) == {"/quits": 3}
        assert group.log_path("/quits") is None
    captured = capfd.readouterr()
    assert "ready" in captured.out
    assert "bye" in captured.err


def test_shutdown_before_start_is_empty() -> None:
    group = ProcessGroup(command=script_command)
    assert group.shutdown() == {}
    with pytest.raises(ProcessGroupError, match="no child named '/x'"):
        group.pid("/x")
