"""Traction (eq 13) and steering limits."""

from __future__ import annotations

import numpy as np
import pytest

from rz_model.parameters.params import CornerParams, SoilParams, TireParams, TractionParams
from rz_model.physics.coupling import static_normal_reaction
from rz_model.soil.traction import (
    compaction_resistance,
    minimum_normal_reaction,
    mohr_coulomb_peak_friction,
    motion_resistance,
    steering_limit,
)

pytestmark = pytest.mark.offline

SOIL, TIRE = SoilParams(), TireParams()


def test_compaction_resistance_is_bekkers_formula() -> None:
    z = 0.04
    expected = TIRE.width * (SOIL.k_c / TIRE.width + SOIL.k_phi) * z ** (SOIL.n + 1) / (SOIL.n + 1)
    assert compaction_resistance(z, SOIL, TIRE) == pytest.approx(expected)
    assert compaction_resistance(0.0, SOIL, TIRE) == 0.0


def test_minimum_reaction_is_resistance_over_peak_friction() -> None:
    assert minimum_normal_reaction(900.0, 0.3) == pytest.approx(3000.0)
    assert np.allclose(minimum_normal_reaction(np.array([900.0, -50.0]), np.array([0.45, 0.3])), [2000.0, 0.0])


def test_grade_and_inertia_add_to_the_resistance() -> None:
    mass, g = 1401.7, 9.81
    flat = motion_resistance(0.03, SOIL, TIRE, TractionParams(), mass, g)
    hill = motion_resistance(0.03, SOIL, TIRE, TractionParams(grade=0.1, longitudinal_acceleration=0.5), mass, g)
    assert hill - flat == pytest.approx(mass * (g * np.sin(0.1) + 0.5))


def test_steering_limit_is_a_fifth_of_the_static_reaction() -> None:
    r_zs = static_normal_reaction(CornerParams())
    assert steering_limit(r_zs, TractionParams()) == pytest.approx(0.2 * r_zs)


def test_mohr_coulomb_friction_of_a_cohesionless_soil_is_tan_phi() -> None:
    sand = SoilParams(cohesion=0.0, friction_angle_deg=30.0)
    assert mohr_coulomb_peak_friction(sand, 0.1, 10000.0) == pytest.approx(np.tan(np.radians(30.0)))
