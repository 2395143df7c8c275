"""The flexible-tire sinkage solution (eqs 6-9)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from rz_model.errors import NonPhysicalInputError, SinkageError
from rz_model.parameters.params import CornerParams, TireParams
from rz_model.soil.sinkage import (
    contact_length,
    curved_portion_reaction,
    ground_pressure,
    solve_sinkage,
    solve_sinkage_grid,
)
from rz_model.soil.soils import SOILS

pytestmark = pytest.mark.offline

K_T = CornerParams().tire_stiffness
TIRE = TireParams()


@pytest.mark.parametrize("soil_name", sorted(SOILS))
@pytest.mark.parametrize("load", [100.0, 5000.0, 13751.0, 30000.0])
def test_solution_satisfies_eq_7(soil_name: str, load: float) -> None:
    soil = SOILS[soil_name]
    try:
        state = solve_sinkage(load, soil, TIRE, K_T)
    except SinkageError:
        assert soil_name.startswith("snow") and load >= 5000.0  # the paper's corner sinks through deep snow
        return
    length = contact_length(state.deflection, TIRE)
    carried = ground_pressure(state.sinkage, soil, TIRE) * length * TIRE.width + curved_portion_reaction(
        state.sinkage, state.deflection, length, soil, TIRE)
    assert abs(carried - load) / load <= 1e-6  # eq 7 substituted back
    assert state.deflection == pytest.approx(load / K_T)
    assert 0.0 < state.sinkage < 0.5 * TIRE.diameter


def test_sinkage_grows_monotonically_with_load() -> None:
    soil = SOILS["norfolk_sandy_loam"]
    sinkage = [solve_sinkage(load, soil, TIRE, K_T).sinkage for load in np.linspace(100.0, 50000.0, 200)]
    assert np.all(np.diff(sinkage) > 0)


def test_non_physical_input_is_an_error() -> None:
    soil = SOILS["norfolk_sandy_loam"]
    for bad in (-1.0, float("nan"), float("inf")):
        with pytest.raises(NonPhysicalInputError):
            solve_sinkage(bad, soil, TIRE, K_T)
    with pytest.raises(SinkageError, match="reaches the tire radius"):
        solve_sinkage(1e6, soil, TIRE, K_T)
    with pytest.raises(SinkageError, match="buried"):
        solve_sinkage(60000.0, SOILS["snow_us"], TIRE, K_T)


def test_zero_load_touches_without_sinking() -> None:
    state = solve_sinkage(0.0, SOILS["norfolk_sandy_loam"], TIRE, K_T)
    assert (state.sinkage, state.contact_length) == (0.0, 0.0)


@pytest.mark.parametrize("soil_name", sorted(SOILS))
def test_the_grid_bisection_is_brents_root_to_the_rounding_of_eq_7(soil_name: str) -> None:
    """The boundary table's grid solve against scipy's brentq on eq 7 written from the module's own terms.

    The two evaluate eq 7 differently: the grid with numpy's array powers (within 4 ulp where numpy
    dispatches them to AVX-512, else about 1), brentq with scalar ones. A relative error e in the
    pressure term p ~ z^n moves the root by about e / n, so the roots agree to a few ulp over
    min(n, 1): on an AVX-512 machine up to 6.8 eps / n (heavy clay, n = 0.13: 1.2e-14), without it 3.4.
    """
    soil, radius = SOILS[soil_name], 0.5 * TIRE.diameter
    rel = 16 * np.finfo(float).eps / min(soil.n, 1.0)
    loads = np.linspace(0.0, 4 * 13751.0, 801)
    grid = solve_sinkage_grid(loads, soil, TIRE, K_T)
    buried = None
    for i, load in enumerate(loads[1:], start=1):
        deflection = load / K_T
        length = contact_length(deflection, TIRE)

        def eq7(z: float, load: float = load, deflection: float = deflection, length: float = length) -> float:
            return (ground_pressure(z, soil, TIRE) * length * TIRE.width
                    + curved_portion_reaction(z, deflection, length, soil, TIRE) - load)

        if deflection >= radius or eq7(radius) < 0.0:
            buried = i
            break
        z = brentq(eq7, 0.0, radius, xtol=1e-300, rtol=1e-15, maxiter=500)
        assert grid.sinkage[i] == pytest.approx(z, rel=rel, abs=0.0), load
        assert grid.contact_length[i] == length
    assert grid.buried == (loads.size if buried is None else buried)
    assert grid.sinkage[0] == 0.0 and grid.contact_length[0] == 0.0
    assert solve_sinkage_grid(loads[:1], soil, TIRE, K_T).sinkage.tolist() == [0.0]


def test_the_grid_refuses_loads_it_cannot_bisect() -> None:
    soil = SOILS["norfolk_sandy_loam"]
    for bad in ([-1.0, 2.0], [1.0, float("nan")], [2.0, 1.0], [[1.0]]):
        with pytest.raises(NonPhysicalInputError, match="finite, >= 0 N and increasing"):
            solve_sinkage_grid(np.array(bad), soil, TIRE, K_T)
