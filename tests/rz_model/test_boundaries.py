"""The boundary table used per sample by the monitor and the offline analysis."""

from __future__ import annotations

import numpy as np
import pytest

from rz_model.monitoring.boundaries import BoundaryTable, margins
from rz_model.parameters.params import CornerParams, TireParams, TractionParams
from rz_model.soil.sinkage import solve_sinkage
from rz_model.soil.soils import SOILS, soil_by_name
from rz_model.soil.traction import compaction_resistance

pytestmark = pytest.mark.offline


def _table(soil: str = "norfolk_sandy_loam") -> BoundaryTable:
    return BoundaryTable(CornerParams(), TireParams(), soil_by_name(soil), TractionParams())


def test_minimum_reaction_follows_the_current_sinkage() -> None:
    table = _table()
    for load, mu in ((6000.0, 0.25), (13751.0, 0.3), (20000.0, 0.2)):
        state = solve_sinkage(load, table.soil, table.tire, table.corner.tire_stiffness)
        expected = compaction_resistance(state.sinkage, table.soil, table.tire) / mu
        assert float(table.boundaries(load, mu).minimum_reaction) == pytest.approx(expected, rel=3e-3)


def test_margins_are_signed_distances() -> None:
    table = _table()
    r = np.array([2000.0, 13751.0, 25000.0])
    m = margins(r, table.boundaries(r, np.full(3, 0.27)))
    assert m.steering[0] < 0 < m.steering[1]
    assert m.bearing[1] > 0 > m.bearing[2]
    assert np.all(m.traction[1:] > 0)


def test_bearing_capacity_grows_with_load() -> None:
    table = _table()
    assert np.all(np.diff(table.bearing) > 0)
    assert table.buried_load is None and bool(table.covers(3 * table.static_reaction))


def test_snow_marks_where_the_wheel_is_buried() -> None:
    table = _table("snow_us")
    assert table.buried_load is not None and table.buried_load < table.static_reaction
    assert not bool(table.covers(table.static_reaction))
    assert np.all(np.isfinite(table.bearing))


@pytest.mark.parametrize("soil", sorted(SOILS))
def test_every_library_soil_builds_a_finite_table(soil: str) -> None:
    table = _table(soil)
    assert np.all(np.isfinite(table.bearing)) and np.all(np.isfinite(table.resistance))
