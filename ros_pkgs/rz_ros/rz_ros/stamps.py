"""Conversions between nanoseconds and ``builtin_interfaces/Time``."""

from __future__ import annotations

from builtin_interfaces.msg import Time

__all__ = ["ns_from_stamp", "set_stamp"]


def set_stamp(stamp: Time, ns: int) -> None:
    """Write ``ns`` nanoseconds since the epoch into ``stamp`` in place."""
    stamp.sec, stamp.nanosec = divmod(ns, 1_000_000_000)


def ns_from_stamp(stamp: Time) -> int:
    """Nanoseconds since the epoch of ``stamp``."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec
