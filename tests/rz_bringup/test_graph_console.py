"""What rz graph shows while it runs, and who can see it: real drives under a pty, through a pipe.

* On a terminal the status line is rewritten in place (carriage return, erase to the end of
  the line) with each corner's samples, losses and alarm levels, and ended by a newline
  before the summary; ``--quiet`` leaves it out; through a pipe it is plain lines.
* Discovery: the banner names the domain and range, and every node rz graph starts runs with
  them (read from /proc/<pid>/environ); a range the user has set is kept; a bad --domain-id
  is refused before anything starts.
"""

from __future__ import annotations

import os
import re
import select
import signal
import subprocess
import time
from pathlib import Path

import pytest
from graph_helpers import RZ, ros_env, rz

pytestmark = pytest.mark.realtime

NODES = 4  # monitor, observer, corner_sim, recorder
LEVEL = r"(?:OK|WARN|ERROR|STALE|-)"
CORNER = re.compile(rf"(?P<corner>fl|rr) (?P<samples>[\d.]+k?) -(?P<lost>\d+) (?P<levels>{LEVEL}/{LEVEL}/{LEVEL})")
STATUS = re.compile(r"^(?:\[[#-]{10}\] )?\d+\.\d/3 s \| ")


def _env(**extra: str) -> dict[str, str]:
    env = ros_env()
    del env["ROS_AUTOMATIC_DISCOVERY_RANGE"]  # the user's shell sets none: rz graph's default applies
    env["COLUMNS"] = "200"  # the pty has no size: a line for two corners fits
    env.update(extra)
    return env


def _under_pty(args: list[str], env: dict[str, str], timeout: float = 180.0) -> tuple[int, str]:
    """Run ``rz`` with a pseudo-terminal as stdin, stdout and stderr; return its status and output."""
    import pty

    master, slave = pty.openpty()
    proc = subprocess.Popen([RZ, *args], stdin=slave, stdout=slave, stderr=slave, env=env)
    os.close(slave)
    chunks = []
    deadline = time.monotonic() + timeout
    try:
        while time.monotonic() < deadline:
            ready, _, _ = select.select([master], [], [], 1.0)
            if not ready:
                if proc.poll() is not None:
                    break
                continue
            try:
                data = os.read(master, 65536)
            except OSError:  # EIO: the terminal's last writer has gone
                break
            if not data:
                break
            chunks.append(data)
    finally:
        os.close(master)
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=60)
    return proc.returncode, b"".join(chunks).decode(errors="replace").replace("\r\n", "\n")


def _drive(tmp_path: Path, *extra: str) -> list[str]:
    # In lockstep, so that the counts are whole; paced at real time where the rewriting once a second is the
    # behaviour (extra: --real-time-factor 0 elsewhere).
    return ["graph", "--lockstep", "--duration", "3", "--corners", "fl,rr", "--bag", str(tmp_path / "drive"), *extra]


def test_a_terminal_gets_one_status_line_rewritten_in_place(tmp_path: Path) -> None:
    code, out = _under_pty(_drive(tmp_path, "--layout", "composed"), _env())  # the line is rz graph's, either layout
    assert code == 0, out
    assert "status: corner, samples used, -lost, alarm levels bearing/traction/steering" in out.partition("\r")[0]
    # Each frame: a carriage return, the line, erase to the end of the line (what is left of the one before).
    frames = re.findall(r"\r([^\r\n]*)\x1b\[K", out)
    assert len(frames) >= 3, out  # once a second, through start-up and the drive
    last = frames[-1]
    ended = out.rindex(f"\r{last}\x1b[K") + len(last) + 4
    assert out[ended] == "\n", out  # the line is ended by a newline ...
    assert "\nbag: " in out[ended:] and "fl: 3000 samples" in out[ended:], out  # ... before the summary
    assert "\r" not in out[ended:], out  # and not written again
    assert STATUS.match(last), out
    corners = {m["corner"]: m for m in CORNER.finditer(last)}
    assert set(corners) == {"fl", "rr"}, out
    for m in corners.values():
        assert (int(m["samples"]), int(m["lost"])) == (3000, 0), out  # the whole drive, nothing lost
        assert "-" not in m["levels"].split("/"), out  # every alarm has reported a level
    assert re.search(r"\| bag \d+\.\d (?:KiB|MiB), 1 file$", last), out
    with_counts = [f for f in frames if (m := CORNER.search(f)) and m["samples"] != "0"]
    assert len(with_counts) >= 2, out  # the counts grew while it ran


def test_quiet_prints_no_status_on_a_terminal(tmp_path: Path) -> None:
    code, out = _under_pty(_drive(tmp_path, "--quiet", "--real-time-factor", "0", "--layout", "composed"), _env())
    assert code == 0, out
    assert "\r" not in out and "\x1b[K" not in out
    assert "status:" not in out and not CORNER.search(out)
    assert "fl: 3000 samples" in out


def _children(pid: int) -> dict[int, list[str]]:
    """Process id -> command line of ``pid``'s child processes."""
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            if ppid == pid:
                found[int(entry.name)] = (entry / "cmdline").read_bytes().decode().split("\0")
        except (OSError, IndexError, ValueError):
            continue
    return found


def _environ(pid: int) -> dict[str, str]:
    pairs = (Path(f"/proc/{pid}/environ").read_bytes().decode(errors="replace").split("\0"))
    return dict(p.split("=", 1) for p in pairs if "=" in p)


def _node_environments(proc: subprocess.Popen[str], timeout: float = 60.0) -> dict[str, dict[str, str]]:
    """The environment of every node ``proc`` (rz graph) has started: module -> environ."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        children = _children(proc.pid)
        if len(children) >= NODES:
            return {cmd[2]: _environ(pid) for pid, cmd in children.items()}  # python -m <module>
        time.sleep(0.2)
    raise AssertionError(f"rz graph did not start {NODES} nodes in {timeout} s")


def test_piped_status_is_plain_lines_and_every_node_runs_in_the_domain_on_localhost(tmp_path: Path) -> None:
    env = _env()
    domain = env.pop("ROS_DOMAIN_ID")  # the leased domain, given only as --domain-id
    proc = subprocess.Popen([RZ, *_drive(tmp_path, "--domain-id", domain, "--real-time-factor", "0")], env=env,
                            stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        nodes = _node_environments(proc)
    finally:
        out, _ = proc.communicate(timeout=180)
    assert proc.returncode == 0, out
    assert f"rz graph: domain {domain} (--domain-id), discovery LOCALHOST (default);" in out
    assert len(nodes) == NODES and {m.rsplit(".", 1)[-1] for m in nodes} >= {"recorder_node", "corner_sim"}
    for module, environ in nodes.items():
        assert environ.get("ROS_DOMAIN_ID") == domain, module
        assert environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == "LOCALHOST", module
    assert "\r" not in out and "\x1b[" not in out
    lines = [ln for ln in out.splitlines() if STATUS.match(ln)]
    # Every 10 s and once at the end: a 3 s drive and its 2 s tail (under 30 s with start-up) has 1 to 3.
    assert 1 <= len(lines) <= 3, out
    final = {m["corner"]: m for m in CORNER.finditer(lines[-1])}
    assert {c: (int(m["samples"]), int(m["lost"])) for c, m in final.items()} == {"fl": (3000, 0), "rr": (3000, 0)}
    assert out.index(lines[-1]) < out.index("bag: ")


def test_a_range_the_user_has_set_is_kept(tmp_path: Path) -> None:
    # OFF: no discovery at all, so nothing leaves this computer; the graph never meets and is stopped.
    env = _env(ROS_AUTOMATIC_DISCOVERY_RANGE="OFF")
    proc = subprocess.Popen([RZ, *_drive(tmp_path, "--quiet")], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        nodes = _node_environments(proc)
    finally:
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=120)
    assert f"rz graph: domain {env['ROS_DOMAIN_ID']} (ROS_DOMAIN_ID), discovery OFF (ROS_AUTOMATIC_DISCOVERY_RANGE)" \
        in out
    assert {e.get("ROS_AUTOMATIC_DISCOVERY_RANGE") for e in nodes.values()} == {"OFF"}
    assert {e.get("ROS_DOMAIN_ID") for e in nodes.values()} == {env["ROS_DOMAIN_ID"]}


@pytest.mark.parametrize("value", ["233", "-1"])
def test_a_bad_domain_id_is_refused_before_anything_starts(tmp_path: Path, value: str) -> None:
    done = rz("graph", "--duration", "3", "--bag", str(tmp_path / "drive"), "--domain-id", value, env=_env())
    assert done.returncode == 2
    assert done.stderr.strip() == f"rz: error: --domain-id must be an integer in [0, 232], got {int(value)}"
    assert not (tmp_path / "drive").exists() and not list(tmp_path.iterdir())
