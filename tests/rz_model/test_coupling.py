"""Table 1 derived values, to the paper's digits."""

from __future__ import annotations

import pytest

from rz_model.parameters.params import CornerParams
from rz_model.physics.coupling import static_normal_reaction, tire_ground_damping, tire_ground_stiffness

pytestmark = pytest.mark.offline


def test_series_stiffness_matches_table_1() -> None:
    assert round(tire_ground_stiffness(CornerParams()) / 1e3, 3) == 31.886  # kN/m


def test_series_damping_matches_table_1() -> None:
    assert round(tire_ground_damping(CornerParams()) / 1e3, 5) == 0.31886  # kN s/m


def test_static_reaction_matches_fig_13() -> None:
    assert round(static_normal_reaction(CornerParams()) / 1e3, 3) == 13.751  # kN
