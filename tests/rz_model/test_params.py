"""Parameter validation and ros__parameters loading."""

from __future__ import annotations

from pathlib import Path

import pytest

from rz_model.config import load_parameters, scenario_from_parameters, scenario_to_parameters
from rz_model.errors import ParameterError
from rz_model.parameters.params import CornerParams, SoilParams, SuspensionMode, SuspensionParams, TireParams
from rz_model.physics.scenario import Scenario
from rz_model.soil.soils import SOILS, soil_by_name

pytestmark = pytest.mark.offline


@pytest.mark.parametrize(
    ("factory", "message"),
    [
        (lambda: SoilParams(n=-0.8), "soil.n must be in (0, 2], got -0.8"),
        (lambda: SoilParams(friction_angle_deg=50.0), "soil.friction_angle_deg must be in [0, 50), got 50.0"),
        (lambda: CornerParams(sprung_mass=-1.0), "corner.sprung_mass must be in (0, 1e+06], got -1.0"),
        (lambda: TireParams(width=0.0), "tire.width must be in (0, 2], got 0.0"),
        (lambda: SuspensionParams(mode="magic"), "suspension.mode must be one of passive, semi_active, active"),
        (lambda: CornerParams(sprung_mass=float("nan")), "corner.sprung_mass must be in (0, 1e+06], got nan"),
        (lambda: CornerParams(sprung_mass="heavy"), "corner.sprung_mass must be a number, got 'heavy'"),
    ],
)
def test_invalid_value_names_field_value_and_range(factory, message: str) -> None:
    with pytest.raises(ParameterError) as err:
        factory()
    assert str(err.value).startswith(message)


def test_semi_active_limits_must_be_ordered() -> None:
    with pytest.raises(ParameterError, match="semi_active_max_damping"):
        SuspensionParams(semi_active_min_damping=5e3, semi_active_max_damping=1e3)


def test_defaults_are_the_papers_tables() -> None:
    c, s = CornerParams(), SoilParams()
    assert (c.sprung_mass, c.unsprung_mass) == (1221.7, 180.0)
    assert (c.suspension_stiffness, c.suspension_damping) == (200e3, 50e3)
    assert (c.tire_stiffness, c.ground_stiffness) == (397.45e3, 34.667e3)
    assert (s.cohesion, s.friction_angle_deg, s.k_c, s.k_phi, s.n, s.unit_weight) == (
        15.06e3, 8.37, 5.27e3, 1015.04e3, 0.8, 11.8701e3)


def test_soil_library_has_the_required_soils() -> None:
    assert soil_by_name("norfolk_sandy_loam") == SoilParams()
    assert {"dry_sand", "heavy_clay_40", "snow_us"} <= set(SOILS)
    assert len(SOILS) >= 5
    with pytest.raises(ParameterError, match=r"soil\.name must be one of"):
        soil_by_name("moon_dust")


def test_scenario_loads_from_ros_parameters_file(tmp_path: Path) -> None:
    path = tmp_path / "params.yaml"
    path.write_text(
        "/**:\n  ros__parameters:\n    soil:\n      name: dry_sand\n      cohesion: 2000.0\n"
        "    suspension:\n      mode: active\n    speed: 5.0\n"
        "observer:\n  ros__parameters:\n    speed: 7.0\n    corner:\n      sprung_mass: 1000.0\n")
    scenario = scenario_from_parameters(load_parameters(path, node_name="observer"))
    assert scenario.soil.name == "dry_sand"
    assert scenario.soil.cohesion == 2000.0
    assert scenario.soil.n == SOILS["dry_sand"].n
    assert scenario.suspension.mode is SuspensionMode.ACTIVE
    assert scenario.speed == 7.0
    assert scenario.corner.sprung_mass == 1000.0
    assert scenario_from_parameters(load_parameters(path)).speed == 5.0


def test_unknown_or_invalid_file_parameter_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "params.yaml"
    path.write_text("/**:\n  ros__parameters:\n    soil:\n      nn: 0.5\n")
    with pytest.raises(ParameterError, match=r"soil\.nn"):
        scenario_from_parameters(load_parameters(path))
    path.write_text("/**:\n  ros__parameters:\n    soil:\n      n: 3.0\n")
    with pytest.raises(ParameterError, match=r"soil.n must be in \(0, 2\], got 3.0"):
        scenario_from_parameters(load_parameters(path))
    path.write_text("just a string\n")
    with pytest.raises(ParameterError, match="params_file"):
        load_parameters(path)


def test_parameters_round_trip() -> None:
    scenario = Scenario(suspension=SuspensionParams(mode="semi_active"), soil=soil_by_name("snow_us"))
    assert scenario_from_parameters(scenario_to_parameters(scenario)) == scenario
