"""The ROS domain allocator: runs never share a domain, a freed domain is used again."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from ros_domains import MAX_DOMAIN, lease_domain

pytestmark = pytest.mark.offline

TESTS = Path(__file__).parent
HOLDER = """
import sys
sys.path.insert(0, sys.argv[1])
from pathlib import Path
from ros_domains import lease_domain
lease = lease_domain(int(sys.argv[2]), Path(sys.argv[3]))
print(lease.domain, flush=True)
sys.stdin.read()  # hold it until the parent closes stdin
"""


def _holder(start: int, lock_dir: Path) -> tuple[subprocess.Popen[str], int]:
    proc = subprocess.Popen([sys.executable, "-c", HOLDER, str(TESTS), str(start), str(lock_dir)],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    return proc, int(proc.stdout.readline())


def test_two_processes_get_different_domains_and_an_ended_one_frees_its_own(tmp_path: Path) -> None:
    first, a = _holder(40, tmp_path)
    second, b = _holder(40, tmp_path)
    try:
        assert (a, b) == (40, 41)
        assert lease_domain(40, tmp_path).domain == 42  # both still held
    finally:
        for proc in (first, second):
            proc.communicate("")  # stdin closed: the holder exits
    assert lease_domain(40, tmp_path).domain == 40  # a process that ended holds nothing


def test_a_released_domain_is_reused_and_the_search_wraps(tmp_path: Path) -> None:
    a = lease_domain(7, tmp_path)
    b = lease_domain(7, tmp_path)  # the same process cannot take its own domain twice
    assert (a.domain, b.domain) == (7, 8)
    a.release()
    a.release()  # idempotent
    assert not a.held and b.held
    c = lease_domain(7, tmp_path)
    assert c.domain == 7
    top = lease_domain(MAX_DOMAIN, tmp_path)
    assert top.domain == MAX_DOMAIN
    assert lease_domain(MAX_DOMAIN, tmp_path).domain == 1  # past 232 the search wraps to 1, never 0
    with pytest.raises(ValueError, match=r"start must be a ROS domain id in \[1, 232\], got 0"):
        lease_domain(0, tmp_path)


def test_every_domain_held_is_an_error(tmp_path: Path) -> None:
    held = [lease_domain(1, tmp_path) for _ in range(MAX_DOMAIN)]
    assert sorted(h.domain for h in held) == list(range(1, MAX_DOMAIN + 1))
    with pytest.raises(RuntimeError, match=r"every ROS domain 1\.\.232 is held by another run"):
        lease_domain(5, tmp_path)
    for lease in held:
        lease.release()


RUN = """
import os, sys
sys.path.insert(0, sys.argv[1])
import conftest, graph_helpers
children = [graph_helpers.ros_env()["ROS_DOMAIN_ID"] for _ in range(2)]
graph_helpers.release_domains()
again = graph_helpers.ros_env()["ROS_DOMAIN_ID"]
print(os.environ["ROS_DOMAIN_ID"], *children, again)
"""


def test_a_run_starts_at_its_explicit_domain_and_skips_the_held_ones(tmp_path: Path) -> None:
    # A lock directory of its own: in the shared one, another worker of this run may take a domain
    # between this test's probe and the child's lease (CI saw 155 where 153 was asked).
    explicit = 150
    blocker = lease_domain(explicit + 1, tmp_path)  # another run's domain, just above
    try:
        env = {"PATH": "/usr/bin:/bin", "ROS_DOMAIN_ID": str(explicit), "RZ_DOMAIN_LOCK_DIR": str(tmp_path)}
        out = subprocess.run([sys.executable, "-c", RUN, str(TESTS)], env=env, capture_output=True, text=True,
                             timeout=60, check=True).stdout.split()
        run, first, second, again = map(int, out)
        assert run == explicit  # the explicit ROS_DOMAIN_ID is the base
        assert len({run, first, second, blocker.domain}) == 4  # children skip the run's and the held domain
        assert again == first  # released child domains are handed out again
    finally:
        blocker.release()
