"""Terzaghi factors and the bearing capacity of the default tire."""

from __future__ import annotations

import itertools
import re
from pathlib import Path

import pytest

from rz_model.monitoring.boundaries import BoundaryTable
from rz_model.parameters.params import CornerParams, SoilParams, TireParams, TractionParams
from rz_model.physics.coupling import static_normal_reaction
from rz_model.soil.bearing import bearing_capacity, terzaghi_factors
from rz_model.soil.sinkage import solve_sinkage

pytestmark = pytest.mark.offline

# Terzaghi's general-shear factors as tabulated in Das, Principles of Foundation Engineering (N_c, N_q)
# and Bowles, Foundation Analysis and Design, Table 4-2 (N_gamma, from Terzaghi's chart), one decimal.
TEXTBOOK = {0: (5.7, 1.0, 0.0), 10: (9.6, 2.7, 1.2), 20: (17.7, 7.4, 5.0), 30: (37.2, 22.5, 19.7)}


@pytest.mark.parametrize("phi", sorted(TEXTBOOK))
def test_terzaghi_factors_match_the_textbook(phi: int) -> None:
    got = terzaghi_factors(float(phi))
    for value, expected in zip(got, TEXTBOOK[phi], strict=True):
        # The table prints one decimal; a value agrees when within 3 % or when it rounds to the printed digit.
        assert value == pytest.approx(expected, rel=0.03) or round(value, 1) == expected


def test_closed_forms_at_23_degrees() -> None:
    f = terzaghi_factors(23.0)
    assert f.n_c == pytest.approx(21.75, abs=0.01)
    assert f.n_q == pytest.approx(10.23, abs=0.01)


def test_factors_grow_with_friction_angle() -> None:
    values = [terzaghi_factors(p) for p in range(0, 50, 2)]
    for a, b in itertools.pairwise(values):
        assert all(y > x for x, y in zip(a[:2], b[:2], strict=True)) and b.n_gamma >= a.n_gamma


def _static_capacity() -> float:
    corner, soil, tire = CornerParams(), SoilParams(), TireParams()
    state = solve_sinkage(static_normal_reaction(corner), soil, tire, corner.tire_stiffness)
    return float(bearing_capacity(state.contact_length, state.sinkage, soil, tire))


def test_static_bearing_capacity_is_plausible() -> None:
    w_s = _static_capacity()
    r_zs = static_normal_reaction(CornerParams())
    assert r_zs < w_s < 1.5 * r_zs  # above the static load, within reach of the dynamic peaks


def test_readme_prints_the_static_figures() -> None:
    page = (Path(__file__).parents[2] / "docs" / "model.md").read_text(encoding="utf-8")
    match = re.search(r"static W_s = ([0-9.]+) kN", page)
    assert match, "docs/model.md must print the static W_s"
    assert float(match.group(1)) == pytest.approx(_static_capacity() / 1e3, abs=0.005)


def test_table_interpolation_matches_the_direct_solve() -> None:
    corner, tire, soil, traction = CornerParams(), TireParams(), SoilParams(), TractionParams()
    table = BoundaryTable(corner, tire, soil, traction)
    for load in (700.0, 5000.0, 13751.0, 21000.0, 40000.0):
        state = solve_sinkage(load, soil, tire, corner.tire_stiffness)
        direct = bearing_capacity(state.contact_length, state.sinkage, soil, tire)
        interpolated = float(table.boundaries(load, 0.3).bearing_capacity)
        assert interpolated == pytest.approx(direct, rel=2e-3)
