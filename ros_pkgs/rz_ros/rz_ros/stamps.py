"""Writing nanoseconds into ``builtin_interfaces/Time``."""

from __future__ import annotations

from builtin_interfaces.msg import Time

__all__ = ["set_stamp"]


def set_stamp(stamp: Time, ns: int) -> None:
    """Write ``ns`` nanoseconds since the epoch into ``stamp`` in place."""
    stamp.sec, stamp.nanosec = divmod(ns, 1_000_000_000)
