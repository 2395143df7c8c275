"""The ``rz`` command asks for one BLAS thread before numpy loads and keeps a user's own; its children inherit it."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from rz_bringup.blas import THREAD_VARIABLES

pytestmark = pytest.mark.offline

# Imports the rz command's module, then what loads both BLAS libraries, then reports the threads and the setting.
PROBE = """
import os, subprocess, sys
import rz_bringup.cli
import numpy, scipy.linalg
child = subprocess.run([sys.executable, "-c", "import os; print(os.environ['OPENBLAS_NUM_THREADS'])"],
                       capture_output=True, text=True, check=True).stdout.strip()
print(len(os.listdir("/proc/self/task")), os.environ["OPENBLAS_NUM_THREADS"], child)
"""


def _probe(**env: str) -> list[str]:
    clean = {k: v for k, v in os.environ.items() if k not in THREAD_VARIABLES}
    done = subprocess.run([sys.executable, "-c", PROBE], env={**clean, **env}, capture_output=True, text=True,
                          check=True, timeout=60)
    return done.stdout.split()


@pytest.mark.skipif(not os.path.isdir("/proc/self/task") or (os.cpu_count() or 1) < 2,
                    reason="counts threads in /proc; on one core BLAS makes no pool anyway")
def test_the_rz_command_loads_numpy_and_scipy_with_no_blas_pool() -> None:
    threads, setting, child = _probe()
    assert (int(threads), setting, child) == (1, "1", "1")  # one thread: no pool in numpy's OpenBLAS nor scipy's


def test_a_users_own_setting_is_kept() -> None:
    _, setting, child = _probe(OPENBLAS_NUM_THREADS="2")
    assert (setting, child) == ("2", "2")


def test_it_says_when_numpy_was_already_loaded() -> None:
    code = "import numpy; from rz_bringup.blas import one_blas_thread; print(one_blas_thread())"
    clean = {k: v for k, v in os.environ.items() if k not in THREAD_VARIABLES}
    out = subprocess.run([sys.executable, "-c", code], env=clean, capture_output=True, text=True, check=True,
                         timeout=60).stdout.split()
    assert out == ["False"]
