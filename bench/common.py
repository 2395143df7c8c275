"""What the benchmark sections share: a line of the summary table, verdicts against a target, number formatting
for their tables, and the fastest of repeated timings."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import NamedTuple, TypeVar

import numpy as np

__all__ = ["FLIGHT_BAND", "FLIGHT_TARGET", "Line", "fastest", "flight_starts", "fmt", "verdict"]

T = TypeVar("T")

FLIGHT_BAND = 0.03  # in flight (true R_z = 0), an estimate within this x R_z,s of 0 N counts as right
FLIGHT_TARGET = 0.99  # the share of in-flight samples that must be within the band (issue 22, item 5)


class Line(NamedTuple):
    """One line of the summary table."""

    section: str
    figure: str
    value: float | None
    unit: str
    reference: str  # what the ratio is taken against
    ratio: float | None
    verdict: str  # PASS, MISS, n/a or "" (no target)


def flight_starts(airborne: np.ndarray) -> np.ndarray:
    """The indices where each flight (a run of True in ``airborne``) begins."""
    return np.flatnonzero(np.diff(np.concatenate([[False], airborne]).astype(np.int8)) == 1)


def verdict(value: float | None, op: str, limit: float) -> str:
    """PASS or MISS of ``value`` against a target ``op limit`` (``op`` is ``>=`` or ``<=``); n/a without a value."""
    if value is None:
        return "n/a"
    return "PASS" if (value >= limit if op == ">=" else value <= limit) else "MISS"


def fmt(x: float | None, spec: str = ".2f") -> str:
    """``x`` formatted by ``spec``, or ``-`` when there is none."""
    return "-" if x is None else format(x, spec)


def fastest(work: Callable[[], T], repeats: int = 2) -> tuple[T, float]:
    """``work()``'s result and its fastest wall time [s] of ``repeats`` passes (the first also pays imports and
    caches)."""
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        out = work()
        best = min(best, time.perf_counter() - start)
    return out, best
