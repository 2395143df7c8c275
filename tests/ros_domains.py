"""ROS domain ids for test runs that share one machine, handed out under file locks.

A domain is held by an exclusive ``flock`` on ``<lock_dir>/<domain>.lock``; the
lock lives as long as the open file, so a run that ends (or dies) frees its
domains by itself, and no other run that uses this module gets them meanwhile::

    run = lease_domain(start=170)      # the run's own domain: 170, or the next free one
    child = lease_domain(run.domain + 1)
    child.release()                    # free again: the next lease may reuse it

The lock directory is ``$RZ_DOMAIN_LOCK_DIR`` if set (a test of this module keeps its own,
so the other workers of the same run cannot take a domain it freed), else
``<tmp>/rz-ros-domains``, shared by every run on the machine.

Domains are 1..232 (0 is everyone's default; FastDDS's port formula ends at 232);
a search that passes 232 wraps around to 1.
"""

from __future__ import annotations

import fcntl
import os
import tempfile
from pathlib import Path

__all__ = ["LOCK_DIR", "MAX_DOMAIN", "DomainLease", "lease_domain"]

LOCK_DIR = Path(os.environ.get("RZ_DOMAIN_LOCK_DIR") or Path(tempfile.gettempdir()) / "rz-ros-domains")
MAX_DOMAIN = 232


class DomainLease:
    """One held domain; :meth:`release` (or the end of the process) frees it."""

    def __init__(self, domain: int, fd: int) -> None:
        self.domain = domain
        self._fd: int | None = fd

    def release(self) -> None:
        """Free the domain (idempotent)."""
        if self._fd is not None:
            os.close(self._fd)  # closing the last descriptor drops the flock
            self._fd = None

    @property
    def held(self) -> bool:
        return self._fd is not None

    def __repr__(self) -> str:
        return f"DomainLease({self.domain}, held={self.held})"


def lease_domain(start: int, lock_dir: Path = LOCK_DIR) -> DomainLease:
    """The first domain from ``start`` on (wrapping 232 -> 1) that no other lease holds.

    Raises:
        ValueError: ``start`` is outside 1..232.
        RuntimeError: Every domain is held.
    """
    if not 1 <= start <= MAX_DOMAIN:
        raise ValueError(f"start must be a ROS domain id in [1, {MAX_DOMAIN}], got {start}")
    lock_dir.mkdir(parents=True, exist_ok=True)
    for offset in range(MAX_DOMAIN):
        domain = (start - 1 + offset) % MAX_DOMAIN + 1
        fd = os.open(lock_dir / f"{domain}.lock", os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            continue
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())  # who holds it, for a curious reader
        return DomainLease(domain, fd)
    raise RuntimeError(f"every ROS domain 1..{MAX_DOMAIN} is held by another run (locks in {lock_dir})")
