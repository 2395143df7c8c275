"""What the benchmark sections share: verdicts against a target, and number formatting for their tables."""

from __future__ import annotations

__all__ = ["fmt", "verdict"]


def verdict(value: float | None, op: str, limit: float) -> str:
    """PASS or MISS of ``value`` against a target ``op limit`` (``op`` is ``>=`` or ``<=``); n/a without a value."""
    if value is None:
        return "n/a"
    return "PASS" if (value >= limit if op == ">=" else value <= limit) else "MISS"


def fmt(x: float | None, spec: str = ".2f") -> str:
    """``x`` formatted by ``spec``, or ``-`` when there is none."""
    return "-" if x is None else format(x, spec)
