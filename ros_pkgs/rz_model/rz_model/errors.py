"""Errors raised by the model library.

Each message names what was wrong, the offending value and what is allowed.
"""

from __future__ import annotations

__all__ = ["ModelError", "NonPhysicalInputError", "ParameterError", "SinkageError"]


class ModelError(Exception):
    """Base class of every error raised by :mod:`rz_model`."""


class ParameterError(ModelError, ValueError):
    """A parameter is outside its allowed range or has the wrong type.

    Attributes:
        name: Dotted parameter name, for example ``soil.n``.
        value: The rejected value.
        allowed: Human-readable allowed range, for example ``(0, 2]``.
    """

    def __init__(self, name: str, value: object, allowed: str) -> None:
        self.name = name
        self.value = value
        self.allowed = allowed
        super().__init__(f"{name} must be {allowed}, got {value!r}")


class NonPhysicalInputError(ModelError, ValueError):
    """An input to a model function has no physical meaning (negative load, NaN, ...)."""


class SinkageError(ModelError):
    """The flexible-tire sinkage equations (eqs 6-9) have no acceptable solution."""
