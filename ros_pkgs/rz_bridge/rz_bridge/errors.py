"""Errors raised by :mod:`rz_bridge`: what was wrong, the value, what is allowed."""

from __future__ import annotations

__all__ = ["BridgeError"]


class BridgeError(Exception):
    """The bridge cannot start: a bad address, a port in use, an unknown topic type."""
