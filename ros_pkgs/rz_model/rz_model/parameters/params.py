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
from enum import StrEnum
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
    "ValidatedParams",
    "choice",
    "describe_ranges",
    "ranged",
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


def ranged(default: float, low: float, high: float, *, low_open: bool = False, high_open: bool = False,
           unit: str = "", doc: str = "") -> Any:
    """A numeric dataclass field with its allowed range, unit and description.

    Use it for the fields of a :class:`ValidatedParams` dataclass: the range is checked on
    construction, and :func:`describe_ranges` (the docs' parameter tables, the ROS parameter
    descriptors) reads the range, unit and description back from the field's metadata.

    Args:
        default: The default value.
        low: The low end of the allowed interval.
        high: The high end of the allowed interval.
        low_open: Whether the low end is excluded.
        high_open: Whether the high end is excluded.
        unit: SI unit, as shown to users (``"N s/m"``, ``"1"`` for dimensionless).
        doc: One-line description.

    Returns:
        A :func:`dataclasses.field` with ``default`` and the metadata ``range``, ``unit`` and ``doc``.
    """
    return field(default=default, metadata={"range": Range(low, high, low_open, high_open), "unit": unit, "doc": doc})


def choice(default: str, allowed: tuple[str, ...], doc: str = "") -> Any:
    """A string dataclass field with a fixed set of allowed values, checked like a :func:`ranged` one.

    Returns:
        A :func:`dataclasses.field` with ``default`` and the metadata ``choices`` and ``doc``.
    """
    return field(default=default, metadata={"choices": allowed, "doc": doc})


class ValidatedParams:
    """Base of the frozen parameter dataclasses: every :func:`ranged` field is checked after construction.

    A value that is not a number, or outside its field's range, raises
    :class:`~rz_model.errors.ParameterError` with the field's name (prefixed by
    :attr:`PREFIX` and a dot, if set), the value and the range; in-range ints become floats.
    A :func:`choice` field must hold one of its allowed strings.
    Then :meth:`cross_check` runs, for the checks that involve several fields.
    """

    PREFIX: ClassVar[str] = ""
    """The group's ROS parameter prefix (``"soil"`` names ``soil.n``), or empty."""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            choices: tuple[str, ...] | None = f.metadata.get("choices")
            if choices is not None and value not in choices:
                raise ParameterError(self._qualified(f.name), value, "one of " + ", ".join(choices))
            rng: Range | None = f.metadata.get("range")
            if rng is None:
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(self._qualified(f.name), value, "a number")
            if not rng.contains(float(value)):
                raise ParameterError(self._qualified(f.name), value, str(rng))
            object.__setattr__(self, f.name, float(value))
        self.cross_check()

    def _qualified(self, name: str) -> str:
        return f"{self.PREFIX}.{name}" if self.PREFIX else name

    def cross_check(self) -> None:
        """Checks across fields, after each field passed its own range; subclasses override it.

        Raises:
            ParameterError: A combination of values is not allowed.
        """


def describe_ranges(cls: type) -> dict[str, tuple[str, str, str]]:
    """Return ``{field: (allowed range, unit, description)}`` of a parameter class, for docs and ROS descriptors."""
    out: dict[str, tuple[str, str, str]] = {}
    for f in dataclasses.fields(cls):
        rng = f.metadata.get("range")
        if rng is not None:
            out[f.name] = (str(rng), f.metadata.get("unit", ""), f.metadata.get("doc", ""))
        elif "choices" in f.metadata:
            out[f.name] = ("one of " + ", ".join(f.metadata["choices"]), "", f.metadata.get("doc", ""))
    return out


@dataclass(frozen=True)
class CornerParams(ValidatedParams):
    """The two-mass vehicle corner of Fig. 1, Table 1 values in SI units.

    ``ground_damping`` is 346.67 N s/m: Table 1 prints 0.3467 kN s/m, rounded;
    K_g / 100 = 346.67 N s/m is the value that reproduces the printed
    C_tg = 0.31886 kN s/m through eq 2.  ``gravity`` is 9.81 m/s^2 because that
    is what reproduces the paper's R_z,s = 13.751 kN (9.80665 gives 13.746 kN).

    ``contact`` is how the ground holds the tire: ``unilateral`` (the default) can only push,
    so the wheel lifts off and R_z >= 0; ``linear`` is the paper's eq 5 as it stands, a
    bilateral spring and damper that also pulls (R_z < 0 on rough ground).  Only the simulated
    plant reads it (:mod:`rz_model.physics.dynamics`); the observer needs no tire model.
    """

    PREFIX: ClassVar[str] = "corner"

    sprung_mass: float = ranged(1221.7, 0.0, 1e6, low_open=True, unit="kg", doc="m_s, sprung mass")
    unsprung_mass: float = ranged(180.0, 0.0, 1e5, low_open=True, unit="kg", doc="m_u, unsprung mass")
    suspension_stiffness: float = ranged(200e3, 0.0, 1e8, low_open=True, unit="N/m", doc="K_s")
    suspension_damping: float = ranged(50e3, 0.0, 1e7, unit="N s/m", doc="C_s of the passive damper (the mean of "
                                       "its compression and rebound coefficients)")
    damping_rebound_ratio: float = ranged(1.0, 0.1, 10.0, unit="1", doc="C_rebound / C_compression of the passive "
                                          "damper, whose mean is C_s; 1 = symmetric")
    sprung_mass_tolerance: float = ranged(0.0, 0.0, 1.0, unit="1", doc="+- tolerance of m_s (95 %, a fraction), "
                                          "in the published sigma; 0 = known exactly")
    unsprung_mass_tolerance: float = ranged(0.0, 0.0, 1.0, unit="1", doc="+- tolerance of m_u, alike")
    suspension_stiffness_tolerance: float = ranged(0.0, 0.0, 1.0, unit="1", doc="+- tolerance of K_s, alike")
    suspension_damping_tolerance: float = ranged(0.0, 0.0, 1.0, unit="1", doc="+- tolerance of C_s, alike")
    tire_stiffness: float = ranged(397.45e3, 0.0, 1e9, low_open=True, unit="N/m", doc="K_t")
    tire_damping: float = ranged(3974.5, 0.0, 1e7, low_open=True, unit="N s/m", doc="C_t")
    ground_stiffness: float = ranged(34.667e3, 0.0, 1e9, low_open=True, unit="N/m", doc="K_g")
    ground_damping: float = ranged(346.67, 0.0, 1e7, low_open=True, unit="N s/m", doc="C_g")
    gravity: float = ranged(9.81, 0.0, 100.0, low_open=True, unit="m/s^2", doc="g")
    contact: str = choice("unilateral", ("unilateral", "linear"),
                          doc="tire-ground contact: unilateral (lifts off) or linear (eq 5)")

    def damper_coefficients(self, ratio: float = 1.0) -> tuple[float, float]:
        """(C_compression, C_rebound) [N s/m] of the passive damper, mean C_s, in the ratio 1 :
        ``damping_rebound_ratio`` x ``ratio`` (a plant's departure from it): C_c = 2 C_s / (1 + r), C_r = r C_c.

        From a datasheet's two coefficients: C_s = (C_c + C_r) / 2 and ``damping_rebound_ratio`` = C_r / C_c.
        """
        r = self.damping_rebound_ratio * ratio
        compression = 2.0 * self.suspension_damping / (1.0 + r)
        return compression, r * compression


@dataclass(frozen=True)
class TireParams(ValidatedParams):
    """Tire geometry, which the paper does not give.

    D = 0.94 m and b = 0.32 m describe a 12.5R20-class off-road tire (about
    37 x 12.5 in), a common size for a light tactical vehicle whose corner
    carries the paper's 1.4 t.
    """

    PREFIX: ClassVar[str] = "tire"

    diameter: float = ranged(0.94, 0.0, 5.0, low_open=True, unit="m", doc="D, unloaded tire diameter")
    width: float = ranged(0.32, 0.0, 2.0, low_open=True, unit="m", doc="b, tire section width")
    enveloping_length: float = ranged(
        0.0, 0.0, 5.0, unit="m", doc="length the tire averages the profile over; 0 = static contact length l_t")


class SuspensionMode(StrEnum):
    """How the suspension force between the two masses is produced."""

    PASSIVE = "passive"
    SEMI_ACTIVE = "semi_active"
    ACTIVE = "active"

    @classmethod
    def parse(cls, value: object, name: str = "suspension.mode") -> SuspensionMode:
        """Return the mode named ``value`` or raise :class:`ParameterError`."""
        if isinstance(value, str):  # every mode's value is a string
            try:
                return cls(value)
            except ValueError:
                pass
        allowed = "one of " + ", ".join(m.value for m in cls)
        raise ParameterError(name, value, allowed)


@dataclass(frozen=True)
class SuspensionParams(ValidatedParams):
    """Suspension control: passive, semi-active (eq 16) or active (eq 20).

    ``active_force_limit``: the active actuator's |F_sd| limit, 10 kN by default (about a production active
    suspension's per wheel, docs/model.md); 0 is the paper's ideal actuator, eq 20 without limit.
    """

    PREFIX: ClassVar[str] = "suspension"

    mode: SuspensionMode = SuspensionMode.PASSIVE
    semi_active_min_damping: float = ranged(1000.0, 0.0, 1e7, unit="N s/m", doc="C_min of the semi-active damper")
    semi_active_max_damping: float = ranged(50e3, 0.0, 1e7, unit="N s/m", doc="C_max of the semi-active damper")
    semi_active_velocity_deadband: float = ranged(
        1e-3, 0.0, 10.0, unit="m/s", doc="|L'| below which the semi-active damper stays at C_min")
    active_force_limit: float = ranged(10e3, 0.0, 1e7, unit="N",
                                       doc="|F_sd| limit of the active actuator, 0 = none (eq 20's ideal actuator)")

    def __post_init__(self) -> None:
        object.__setattr__(self, "mode", SuspensionMode.parse(self.mode))
        super().__post_init__()

    def cross_check(self) -> None:
        """Refuse a semi-active damping range whose maximum is below its minimum."""
        if self.semi_active_max_damping < self.semi_active_min_damping:
            raise ParameterError(
                "suspension.semi_active_max_damping", self.semi_active_max_damping,
                f">= suspension.semi_active_min_damping ({self.semi_active_min_damping:g})")


@dataclass(frozen=True)
class SoilParams(ValidatedParams):
    """Bekker pressure-sinkage and Mohr-Coulomb strength parameters, in SI.

    Units: k_c in N/m^(n+1), k_phi in N/m^(n+2), cohesion in Pa, unit weight in
    N/m^3.  The friction angle keeps the literature's degrees; its name says so.
    Defaults are Table 2 (Norfolk sandy loam).
    """

    PREFIX: ClassVar[str] = "soil"

    name: str = "norfolk_sandy_loam"
    cohesion: float = ranged(15.06e3, 0.0, 1e6, unit="Pa", doc="c")
    friction_angle_deg: float = ranged(8.37, 0.0, 50.0, high_open=True, unit="deg", doc="phi, internal friction angle")
    k_c: float = ranged(5.27e3, 0.0, 1e9, unit="N/m^(n+1)", doc="cohesive modulus of deformation")
    k_phi: float = ranged(1015.04e3, 0.0, 1e10, low_open=True, unit="N/m^(n+2)",
                          doc="frictional modulus of deformation")
    n: float = ranged(0.8, 0.0, 2.0, low_open=True, unit="1", doc="pressure-sinkage exponent")
    unit_weight: float = ranged(11.8701e3, 0.0, 5e4, low_open=True, unit="N/m^3", doc="gamma, unit weight of soil")

    @property
    def friction_angle(self) -> float:
        """Internal friction angle phi [rad]."""
        return math.radians(self.friction_angle_deg)


@dataclass(frozen=True)
class TractionParams(ValidatedParams):
    """Inputs to the motion resistance R_mSigma of eq 13 beyond compaction resistance, and the lower limits.

    ``contact_load_fraction``: a wheel in the air (R_z = 0) develops no circumferential or
    lateral force at all, yet eq 13 gives R_z^min = 0 there (no sinkage, no compaction
    resistance), a traction margin of exactly 0, never crossed.  Both lower limits are
    therefore at least ``contact_load_fraction`` x R_z,s (the default 0.05 is 688 N for the
    paper's corner): in flight the traction margin is -0.05 R_z,s and the steering margin
    -0.2 R_z,s, both crossed, deeper than the alarms' confidence band (1.28 sigma, ~390 N).
    """

    PREFIX: ClassVar[str] = "traction"

    grade: float = ranged(0.0, -0.7, 0.7, unit="rad", doc="road grade angle, uphill positive")
    longitudinal_acceleration: float = ranged(0.0, -20.0, 20.0, unit="m/s^2", doc="wheel longitudinal acceleration")
    steering_fraction: float = ranged(0.2, 0.0, 1.0, unit="1", doc="steerability limit as a fraction of R_z,s")
    contact_load_fraction: float = ranged(
        0.05, 0.0, 1.0, unit="1",
        doc="least load for any traction or steering force, x R_z,s: both limits are at least this (0 = off)")
