"""One BLAS thread for the processes the ``rz`` command, the benchmarks and the tests start.

Every matrix the model multiplies or factors is small (a corner's state is at most a few
entries: expm, Schur, Riccati, the batched recurrences), and a BLAS thread pool gains nothing
on it: the pool's threads wake and spin on every call. Measured by hand on 2 cores (2026-12-25,
OpenBLAS 0.3.31, numpy 2.4, scipy 1.17): ``rz analyze`` of a 20 s 4-corner bag took 3.4 s and 5.0 CPU-s with
the default pool, 2.6 s and 2.6 CPU-s with one thread; the quick rough-ground benchmark 3.9 s
and 7.7 CPU-s against 1.4 s and 1.4 CPU-s.

OpenBLAS, OpenMP and MKL read their thread counts when the library loads, that is when numpy
(or scipy.linalg) is first imported, so :func:`one_blas_thread` must run before that; every
child process inherits the setting. A value the user has set is kept.
"""

from __future__ import annotations

import os
import sys

__all__ = ["THREAD_VARIABLES", "one_blas_thread"]

THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def one_blas_thread() -> bool:
    """Ask for one BLAS thread in this process and its children, unless the environment says otherwise.

    Returns:
        Whether it takes effect in this process too: False when numpy was already imported
        (its BLAS has its pool by then; children still start with one thread).
    """
    for name in THREAD_VARIABLES:
        os.environ.setdefault(name, "1")
    return "numpy" not in sys.modules
