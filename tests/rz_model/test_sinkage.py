"""The flexible-tire sinkage solution (eqs 6-9)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from rz_model.errors import NonPhysicalInputError, SinkageError
from rz_model.parameters.params import CornerParams, SoilParams, TireParams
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


def _condition(z: float, load: float, deflection: float, length: float, soil: SoilParams) -> float:
    """How much a relative rounding of eq 7's terms moves its root z, relatively: the sum of the terms'
    magnitudes over z |dF/dz|. Large for a low exponent n (the flat term ~ z^n: 1/n) and where eq 8's
    bracket cancels, (3 - n)(z + delta)^1.5 against (3 - n) delta^1.5 for z << delta (heavy clay: ~95)."""
    n, modulus, d = soil.n, ground_pressure(1.0, soil, TIRE), TIRE.diameter
    total = z + deflection
    curved = length * modulus * math.sqrt(d) * total ** (n - 1.0) / 3.0
    size = (ground_pressure(z, soil, TIRE) * length * TIRE.width + load
            + curved * ((3.0 - n) * total**1.5 + (3.0 - n) * deflection**1.5 + 3.0 * z * math.sqrt(deflection)))

    def reaction(x: float) -> float:
        return ground_pressure(x, soil, TIRE) * length * TIRE.width + curved_portion_reaction(x, deflection, length,
                                                                                               soil, TIRE)

    h = 1e-5 * z
    return size / (z * (reaction(z + h) - reaction(z - h)) / (2.0 * h))


@pytest.mark.parametrize("soil_name", sorted(SOILS))
def test_the_grid_bisection_is_brents_root_to_the_rounding_of_eq_7(soil_name: str) -> None:
    """The boundary table's grid solve against scipy's brentq on eq 7 written from the module's own terms.

    The two evaluate eq 7 differently, the grid with numpy's array powers (within a few ulp, and not
    the same bits where numpy dispatches them to AVX-512), brentq with scalar ones, so the roots agree
    to a few eps times eq 7's condition at the root (:func:`_condition`): measured at most 1.24 eps x the
    condition on every soil, with AVX-512 or without (heavy clay 25 there: 0.65, 1.2e-14 relative).
    """
    soil, radius = SOILS[soil_name], 0.5 * TIRE.diameter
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
        rel = 4.0 * np.finfo(float).eps * _condition(z, load, deflection, length, soil)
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
