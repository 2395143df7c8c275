"""Validated, frozen parameter sets of the corner, tire, suspension control and soil.

Defaults are the paper's: Table 1 (corner) and Table 2 (Norfolk sandy loam),
converted to SI.  Every numeric field declares its allowed range; an
out-of-range value raises :class:`~rz_model.errors.ParameterError` naming the
field, the value and the range, for example
``soil.n must be in (0, 2], got -0.8``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, ClassVar

from rz_model.errors import ParameterError

__all__ = [
    "CornerParams",
    "Range",
    "SoilParams",
    "SuspensionMode",
    "SuspensionParams",
    "TireParams",
    "TractionParams",
    "describe_ranges",
]


@dataclass(frozen=True)
class Range:
    """An interval of allowed values, open or closed at either end."""

    low: float
    high: float
    low_open: bool = False
    high_open: bool = False

    def contains(self, value: float) -> bool:
        """Return True if ``value`` is a finite number inside the interval."""
        if not math.isfinite(value):
            return False
        above = value > self.low if self.low_open else value >= self.low
        below = value < self.high if self.high_open else value <= self.high
        return above and below

    def __str__(self) -> str:
        left = "(" if self.low_open else "["
        right = ")" if self.high_open else "]"
        return f"in {left}{_fmt(self.low)}, {_fmt(self.high)}{right}"


def _fmt(value: float) -> str:
    return "inf" if math.isinf(value) else f"{value:g}"


def _num(default: float, low: float, high: float, *, low_open: bool = False, high_open: bool = False,
         unit: str = "", doc: str = "") -> Any:
    """Declare a numeric dataclass field with its allowed range, unit and description."""
    return field(default=default, metadata={"range": Range(low, high, low_open, high_open), "unit": unit, "doc": doc})


class _Validated:
    """Mixin: validate every ranged field after construction."""

    PREFIX: ClassVar[str] = ""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            rng: Range | None = f.metadata.get("range")
            if rng is None:
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(self._qualified(f.name), value, "a number")
            if not rng.contains(float(value)):
                raise ParameterError(self._qualified(f.name), value, str(rng))
            object.__setattr__(self, f.name, float(value))
        self._check()

    def _qualified(self, name: str) -> str:
        return f"{self.PREFIX}.{name}" if self.PREFIX else name

    def _check(self) -> None:
        """Cross-field checks; subclasses override."""


def describe_ranges(cls: type) -> dict[str, tuple[str, str, str]]:
    """Return ``{field: (allowed range, unit, description)}`` of a parameter class, for docs and ROS descriptors."""
    out: dict[str, tuple[str, str, str]] = {}
    for f in dataclasses.fields(cls):
        rng = f.metadata.get("range")
        if rng is not None:
            out[f.name] = (str(rng), f.metadata.get("unit", ""), f.metadata.get("doc", ""))
    return out


@dataclass(frozen=True)
class CornerParams(_Validated):
    """The two-mass vehicle corner of Fig. 1, Table 1 values in SI units.

    ``ground_damping`` is 346.67 N s/m: Table 1 prints 0.3467 kN s/m, rounded;
    K_g / 100 = 346.67 N s/m is the value that reproduces the printed
    C_tg = 0.31886 kN s/m through eq 2.  ``gravity`` is 9.81 m/s^2 because that
    is what reproduces the paper's R_z,s = 13.751 kN (9.80665 gives 13.746 kN).
    """

    PREFIX: ClassVar[str] = "corner"

    sprung_mass: float = _num(1221.7, 0.0, 1e6, low_open=True, unit="kg", doc="m_s, sprung mass")
    unsprung_mass: float = _num(180.0, 0.0, 1e5, low_open=True, unit="kg", doc="m_u, unsprung mass")
    suspension_stiffness: float = _num(200e3, 0.0, 1e8, low_open=True, unit="N/m", doc="K_s")
    suspension_damping: float = _num(50e3, 0.0, 1e7, unit="N s/m", doc="C_s of the passive damper")
    tire_stiffness: float = _num(397.45e3, 0.0, 1e9, low_open=True, unit="N/m", doc="K_t")
    tire_damping: float = _num(3974.5, 0.0, 1e7, low_open=True, unit="N s/m", doc="C_t")
    ground_stiffness: float = _num(34.667e3, 0.0, 1e9, low_open=True, unit="N/m", doc="K_g")
    ground_damping: float = _num(346.67, 0.0, 1e7, low_open=True, unit="N s/m", doc="C_g")
    gravity: float = _num(9.81, 0.0, 100.0, low_open=True, unit="m/s^2", doc="g")


@dataclass(frozen=True)
class TireParams(_Validated):
    """Tire geometry, which the paper does not give.

    D = 0.94 m and b = 0.32 m describe a 12.5R20-class off-road tire (about
    37 x 12.5 in), a common size for a light tactical vehicle whose corner
    carries the paper's 1.4 t.
    """

    PREFIX: ClassVar[str] = "tire"

    diameter: float = _num(0.94, 0.0, 5.0, low_open=True, unit="m", doc="D, unloaded tire diameter")
    width: float = _num(0.32, 0.0, 2.0, low_open=True, unit="m", doc="b, tire section width")
    enveloping_length: float = _num(
        0.0, 0.0, 5.0, unit="m", doc="length the tire averages the profile over; 0 = static contact length l_t")


class SuspensionMode(str, Enum):
    """How the suspension force between the two masses is produced."""

    PASSIVE = "passive"
    SEMI_ACTIVE = "semi_active"
    ACTIVE = "active"

    @classmethod
    def parse(cls, value: object, name: str = "suspension.mode") -> SuspensionMode:
        """Return the mode named ``value`` or raise :class:`ParameterError`."""
        try:
            return cls(value)
        except ValueError:
            allowed = "one of " + ", ".join(m.value for m in cls)
            raise ParameterError(name, value, allowed) from None


@dataclass(frozen=True)
class SuspensionParams(_Validated):
    """Suspension control: passive, semi-active (eq 16) or active (eq 20).

    ``active_force_limit`` of 0 means the ideal actuator of eq 20 without limit.
    """

    PREFIX: ClassVar[str] = "suspension"

    mode: SuspensionMode = SuspensionMode.PASSIVE
    semi_active_min_damping: float = _num(1000.0, 0.0, 1e7, unit="N s/m", doc="C_min of the semi-active damper")
    semi_active_max_damping: float = _num(50e3, 0.0, 1e7, unit="N s/m", doc="C_max of the semi-active damper")
    semi_active_velocity_deadband: float = _num(
        1e-3, 0.0, 10.0, unit="m/s", doc="|L'| below which the semi-active damper stays at C_min")
    active_force_limit: float = _num(0.0, 0.0, 1e7, unit="N", doc="|F_sd| limit of the active actuator, 0 = none")

    def __post_init__(self) -> None:
        object.__setattr__(self, "mode", SuspensionMode.parse(self.mode))
        super().__post_init__()

    def _check(self) -> None:
        if self.semi_active_max_damping < self.semi_active_min_damping:
            raise ParameterError(
                "suspension.semi_active_max_damping", self.semi_active_max_damping,
                f">= suspension.semi_active_min_damping ({self.semi_active_min_damping:g})")


@dataclass(frozen=True)
class SoilParams(_Validated):
    """Bekker pressure-sinkage and Mohr-Coulomb strength parameters, in SI.

    Units: k_c in N/m^(n+1), k_phi in N/m^(n+2), cohesion in Pa, unit weight in
    N/m^3.  The friction angle keeps the literature's degrees; its name says so.
    Defaults are Table 2 (Norfolk sandy loam).
    """

    PREFIX: ClassVar[str] = "soil"

    name: str = "norfolk_sandy_loam"
    cohesion: float = _num(15.06e3, 0.0, 1e6, unit="Pa", doc="c")
    friction_angle_deg: float = _num(8.37, 0.0, 50.0, high_open=True, unit="deg", doc="phi, internal friction angle")
    k_c: float = _num(5.27e3, 0.0, 1e9, unit="N/m^(n+1)", doc="cohesive modulus of deformation")
    k_phi: float = _num(1015.04e3, 0.0, 1e10, low_open=True, unit="N/m^(n+2)", doc="frictional modulus of deformation")
    n: float = _num(0.8, 0.0, 2.0, low_open=True, unit="1", doc="pressure-sinkage exponent")
    unit_weight: float = _num(11.8701e3, 0.0, 5e4, low_open=True, unit="N/m^3", doc="gamma, unit weight of soil")

    @property
    def friction_angle(self) -> float:
        """Internal friction angle phi [rad]."""
        return math.radians(self.friction_angle_deg)


@dataclass(frozen=True)
class TractionParams(_Validated):
    """Inputs to the motion resistance R_mSigma of eq 13 beyond compaction resistance."""

    PREFIX: ClassVar[str] = "traction"

    grade: float = _num(0.0, -0.7, 0.7, unit="rad", doc="road grade angle, uphill positive")
    longitudinal_acceleration: float = _num(0.0, -20.0, 20.0, unit="m/s^2", doc="wheel longitudinal acceleration")
    steering_fraction: float = _num(0.2, 0.0, 1.0, unit="1", doc="steerability limit as a fraction of R_z,s")
