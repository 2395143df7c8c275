"""``rz sweep GRID.yaml``: evaluate every grid point into the reference-value database, in parallel, resumably."""

from __future__ import annotations

import ctypes
import ctypes.util
import multiprocessing
import signal
import sys
from collections.abc import Mapping
from concurrent.futures import FIRST_COMPLETED, Executor, ProcessPoolExecutor, wait
from functools import partial
from pathlib import Path
from typing import Any

import yaml
from tqdm import tqdm

from rz_bag.scenario import code_version
from rz_bringup.blas import one_blas_thread
from rz_model.errors import ParameterError
from rz_model.reference.reference_db import ReferenceDb
from rz_model.reference.sweep import evaluate, grid_points

__all__ = ["filter_points", "run_sweep"]


def _evaluate_with_version(point: Mapping[str, Any], version: str) -> dict[str, Any]:
    row = evaluate(point)
    row["code_version"] = version  # what a bag records too (rz_bag.scenario.code_version)
    return row


def _local_pool(workers: int) -> ProcessPoolExecutor:
    """Worker processes with one BLAS thread each.

    A point's small matrix work (expm, Schur, Riccati) gains nothing from BLAS threads,
    which otherwise spin on every core and stop the workers from scaling; the workers are
    spawned so that they start with the limit in their environment.
    """
    one_blas_thread()
    return ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_die_with_parent)


def _die_with_parent() -> None:
    """A worker ends when the sweep process does, even if that one is killed (Linux PR_SET_PDEATHSIG)."""
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG = 1


def filter_points(points: list[dict[str, Any]], filters: list[str]) -> list[dict[str, Any]]:
    """Keep the points matching every ``key=value`` filter (values compared as text)."""
    wanted = []
    for item in filters:
        key, sep, value = item.partition("=")
        if not sep:
            raise ParameterError("--where", item, "key=value")
        wanted.append((key, value))
    return [p for p in points if all(key in p and str(p[key]) == value for key, value in wanted)]


def run_sweep(grid_file: Path, db_file: Path, workers: int, limit: int | None = None,
              filters: list[str] | None = None, executor: Executor | None = None, out: Any = sys.stderr) -> int:
    """Evaluate the grid's missing points into ``db_file``; return how many rows were added.

    ``executor`` may be any ``concurrent.futures.Executor`` (a Dask ``Client.get_executor()``
    for a cluster); by default a local process pool of ``workers``.  At most ``2 * workers``
    points are in flight, so a kill loses at most those.
    """
    grid = yaml.safe_load(grid_file.read_text(encoding="utf-8")) or {}
    if not isinstance(grid, dict):
        raise ParameterError("grid", str(grid_file), "a YAML map of axes")
    points = filter_points(grid_points(grid), filters or [])
    db = ReferenceDb(db_file)
    todo = db.missing(points)[:limit] if limit is not None else db.missing(points)
    print(f"rz sweep: {len(points)} points, {len(points) - len(db.missing(points))} already in {db_file}, "
          f"{len(todo)} to run on {workers} worker(s)", file=out)
    pool = executor or _local_pool(workers)
    task = partial(_evaluate_with_version, version=code_version())  # taken once, in this process
    added = 0
    try:
        with tqdm(total=len(todo), unit="pt", file=out, dynamic_ncols=True) as bar:
            pending = set()
            queue = iter(todo)
            for point in queue:
                pending.add(pool.submit(task, point))
                if len(pending) >= 2 * workers:
                    break
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    db.add(future.result())
                    added += 1
                    bar.update(1)
                    nxt = next(queue, None)
                    if nxt is not None:
                        pending.add(pool.submit(task, nxt))
    finally:
        if executor is None:
            pool.shutdown(cancel_futures=True)
        db.close()
    return added
