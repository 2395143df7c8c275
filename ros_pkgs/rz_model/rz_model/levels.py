"""The diagnostic levels every judgement of the library is given in (floor 1: imports nothing of rz_model).

The input guard, the alarms and the load balance all speak in these levels, as
``diagnostic_msgs/DiagnosticStatus`` does, so they live below all three.
"""

from __future__ import annotations

from enum import IntEnum

__all__ = ["Level"]


class Level(IntEnum):
    """Diagnostic level, as in ``diagnostic_msgs/DiagnosticStatus``."""

    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3
