"""The diagnostic levels every judgement of the library is given in, and the one freshness rule.

The input guard, the alarms and the load balance all speak in these levels, as
``diagnostic_msgs/DiagnosticStatus`` does, so they live below all three (floor 1: this module
imports nothing of rz_model). All three also judge an input STALE the same way: silent for more
than a timeout on the caller's clock, or never heard (:func:`is_stale`), and say so in the same
words (:func:`silence`).
"""

from __future__ import annotations

from enum import IntEnum

__all__ = ["Level", "is_stale", "silence"]


class Level(IntEnum):
    """Diagnostic level, as in ``diagnostic_msgs/DiagnosticStatus``."""

    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3


def is_stale(last: float | None, now: float, timeout: float) -> bool:
    """Whether an input last heard at ``last`` (None: never) is silent at ``now`` for more than ``timeout`` [s]."""
    return last is None or now - last > timeout


def silence(last: float | None, now: float) -> str:
    """How long an input has been silent, as the statuses say it: ``yet`` if never heard, else ``for 1.25 s``."""
    return "yet" if last is None else f"for {now - last:.2f} s"
