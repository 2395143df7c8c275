"""Grid expansion and one grid point's reference values."""

from __future__ import annotations

import pytest

from rz_model.errors import ParameterError
from rz_model.reference.sweep import evaluate, grid_points, scaled_scenario

pytestmark = pytest.mark.offline


def test_full_product_with_defaults_and_scalars() -> None:
    points = grid_points({"soil": ["dry_sand", "snow_us"], "mode": ["passive", "active"], "seed": [0, 1, 2],
                          "duration_s": 4})
    assert len(points) == 12
    assert {p["speed_kph"] for p in points} == {40.0} and {p["duration_s"] for p in points} == {4}
    assert points == grid_points({"soil": ["dry_sand", "snow_us"], "mode": ["passive", "active"],
                                  "seed": [0, 1, 2], "duration_s": 4})
    with pytest.raises(ParameterError, match=r"grid\.spede"):
        grid_points({"spede": [1]})


def test_vehicle_scale_keeps_frequencies_and_scales_the_load() -> None:
    point = grid_points({"vehicle_scale": [1.0, 3.0], "mode": "active", "duration_s": 20})
    small, big = evaluate(point[0]), evaluate(point[1])
    assert big["static_reaction_n"] == pytest.approx(3 * small["static_reaction_n"])
    assert big["dominant_frequency_hz"] == pytest.approx(small["dominant_frequency_hz"], abs=0.15)
    assert scaled_scenario(point[1]).tire.width == pytest.approx(0.32 * 3 ** (1 / 3))


def test_a_point_is_deterministic_and_complete() -> None:
    point = grid_points({"soil": "snow_us", "duration_s": 5})[0]
    a, b = evaluate(point), evaluate(point)
    assert a == b
    assert a["static_bearing_capacity_n"] is None  # buried at its static load: no static boundary
    for key in ("r_z_p1_n", "r_z_p99_n", "bearing_exceedance_fraction", "dominant_frequency_hz",
                "observer_rms_error_n"):
        assert key in a
    assert a["bearing_exceedance_fraction"] == 1.0  # the wheel sinks through deep snow throughout
