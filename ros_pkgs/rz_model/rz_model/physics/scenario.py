"""One simulated run of one corner: its parameters, speed and rate, and what follows from them statically.

The :class:`Scenario` is the data type the whole library shares; the terrain the tire feels
(:func:`terrain_for`), the static peak friction and a four-wheeled vehicle's corners derive
from it here.  Driving it is elsewhere: :mod:`rz_model.physics.stream` block by block (the live
simulator), :mod:`rz_model.physics.drive` in one go (the batch path), both over the same
:class:`~rz_model.physics.stream.CornerStream`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from rz_model.errors import ParameterError, SinkageError
from rz_model.parameters.params import CornerParams, SoilParams, SuspensionParams, TireParams, TractionParams
from rz_model.physics.coupling import static_normal_reaction
from rz_model.physics.terrain import TerrainParams, TerrainProfile, generate_terrain
from rz_model.soil.sinkage import contact_length as contact_length_for_deflection
from rz_model.soil.sinkage import solve_sinkage, tire_deflection
from rz_model.soil.traction import mohr_coulomb_peak_friction

__all__ = ["Scenario", "corner_scenario", "static_contact_length", "static_peak_friction", "terrain_for"]


def contact_length_on_rigid_ground(load: float, tire: TireParams, tire_stiffness: float) -> float:
    """l_t [m] of the tire deflected by ``load`` (eq 9 with delta_t = R_z / K_t)."""
    return contact_length_for_deflection(tire_deflection(load, tire_stiffness), tire)


@dataclass(frozen=True)
class Scenario:
    """Everything that defines one simulated run of one corner."""

    corner: CornerParams = field(default_factory=CornerParams)
    tire: TireParams = field(default_factory=TireParams)
    suspension: SuspensionParams = field(default_factory=SuspensionParams)
    soil: SoilParams = field(default_factory=SoilParams)
    traction: TractionParams = field(default_factory=TractionParams)
    terrain: TerrainParams = field(default_factory=TerrainParams)
    speed: float = 40.0 / 3.6
    rate_hz: float = 1000.0

    def __post_init__(self) -> None:
        if not 0.0 < self.speed <= 60.0:
            raise ParameterError("speed", self.speed, "in (0, 60] m/s")


def static_contact_length(scenario: Scenario) -> float:
    """l_t [m] at the static load R_z,s: on the soil (eqs 6-9), or on rigid ground where the soil buries the tire."""
    static = static_normal_reaction(scenario.corner)
    try:
        return solve_sinkage(static, scenario.soil, scenario.tire, scenario.corner.tire_stiffness).contact_length
    except SinkageError:  # buried in this soil: the tire's own footprint on rigid ground still bounds it
        return contact_length_on_rigid_ground(static, scenario.tire, scenario.corner.tire_stiffness)


def static_peak_friction(scenario: Scenario) -> float:
    """The soil's Mohr-Coulomb peak friction at the static load, unless ``terrain.friction_mean`` sets it."""
    if scenario.terrain.friction_mean:
        return scenario.terrain.friction_mean
    static = static_normal_reaction(scenario.corner)
    return mohr_coulomb_peak_friction(scenario.soil, static_contact_length(scenario) * scenario.tire.width, static)


def terrain_for(scenario: Scenario, enveloped: bool = True) -> TerrainProfile:
    """Generate the scenario's terrain as the tire feels it.

    A friction mean of 0 takes the soil's Mohr-Coulomb estimate at the static
    load.  With ``enveloped`` the profile is averaged over the tire's
    enveloping length (the static contact length l_t unless set).
    """
    profile = generate_terrain(scenario.terrain, static_peak_friction(scenario))
    if not enveloped:
        return profile
    return profile.enveloped(scenario.tire.enveloping_length or static_contact_length(scenario))


def corner_scenario(scenario: Scenario, corner: str, wheelbase: float) -> tuple[Scenario, float]:
    """The scenario and track offset of one corner of a four-wheeled vehicle.

    Left (``*l``) and right (``*r``) wheels run on their own tracks (terrain seed
    + 0 and + 1); a rear wheel (``r*``) runs on its front wheel's track,
    ``wheelbase`` metres behind, so it meets each bump wheelbase / speed later.

    Returns:
        (the corner's scenario, its track position at t = 0 [m]).
    """
    side = 1 if corner.endswith("r") else 0
    terrain = dataclasses.replace(scenario.terrain, seed=scenario.terrain.seed + side)
    return dataclasses.replace(scenario, terrain=terrain), (-wheelbase if corner.startswith("r") else 0.0)
