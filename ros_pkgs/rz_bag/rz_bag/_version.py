"""The package version, kept apart so that modules need not import the package ``__init__``."""

from __future__ import annotations

__all__ = ["__version__"]

__version__ = "0.1.0"
