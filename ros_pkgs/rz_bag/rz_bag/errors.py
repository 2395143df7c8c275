"""Errors raised by :mod:`rz_bag`.

Each message says what was wrong and with which value or path.
"""

from __future__ import annotations

__all__ = ["BagError", "BagReadError", "BagWriteError"]


class BagError(Exception):
    """Base class of every error raised by :mod:`rz_bag` (also: invalid metadata values)."""


class BagWriteError(BagError):
    """A bag cannot be created or written (directory exists, not writable, bad option, ...)."""


class BagReadError(BagError):
    """A bag cannot be read (missing files, malformed or unsafe metadata, not MCAP, ...)."""
