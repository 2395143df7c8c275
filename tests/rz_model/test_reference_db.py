"""The reference-value database and its queries, on hand-made rows with hand-computed answers."""

from __future__ import annotations

import dataclasses
import sqlite3
from pathlib import Path
from typing import Any

import pytest

from rz_model.errors import ParameterError
from rz_model.physics.scenario import Scenario
from rz_model.reference.reference_db import (
    KEY_COLUMNS,
    NUMERIC_COLUMNS,
    RESULT_COLUMNS,
    ReferenceDb,
    interpolate_limits,
    query,
    reference_warn_fractions,
    warn_fractions,
)

pytestmark = pytest.mark.offline

POINT = {"soil": "norfolk_sandy_loam", "terrain_class": "E", "speed_kph": 20.0, "mode": "passive",
         "vehicle_scale": 1.0, "estimator": "kalman", "noise_mm": 0.05, "seed": 0, "duration_s": 10.0,
         "rate_hz": 1000.0}


def row(**values: Any) -> dict[str, Any]:
    """A row: the point above with ``values`` replacing keys and results (other results NULL)."""
    return {**POINT, **values}


@pytest.fixture
def db(tmp_path: Path) -> ReferenceDb:
    db = ReferenceDb(tmp_path / "sub" / "ref.sqlite")
    # Two seeds at 20 and at 60 km/h: means 1000 / 3000 (p1) and 14000 / 16000 (p99).
    for speed, seed, p1, p99 in [(20, 0, 900, 13900), (20, 1, 1100, 14100), (60, 0, 2900, 15800),
                                 (60, 1, 3100, 16200)]:
        db.add(row(speed_kph=speed, seed=seed, r_z_p1_n=p1, r_z_p99_n=p99, static_reaction_n=10000.0,
                   bearing_exceedance_count=seed, code_version="test"))
    db.add(row(soil="dry_sand", seed=0, r_z_p1_n=5.0))
    yield db
    db.close()


def test_rows_round_trip_and_duplicates_are_ignored(db: ReferenceDb) -> None:
    assert set(KEY_COLUMNS) | set(RESULT_COLUMNS) == set(db.rows()[0])
    before = db.rows()
    db.add(row(speed_kph=20, seed=0, r_z_p1_n=-1.0))  # same point: ignored
    assert db.rows() == before
    assert db.missing([row(seed=0), row(seed=7)]) == [row(seed=7)]
    assert len(db.present()) == 5


def test_query_compares_numbers_as_floats_and_skips_none(db: ReferenceDb) -> None:
    assert {r["seed"] for r in query(db, {"soil": "norfolk_sandy_loam", "speed_kph": 60})} == {0, 1}
    assert len(query(db, {"soil": "norfolk_sandy_loam", "speed_kph": 60.0, "mode": None})) == 2
    assert [r["soil"] for r in query(db, {"seed": 0, "speed_kph": "20"})] == ["dry_sand", "norfolk_sandy_loam"]
    assert query(db, {"mode": "active"}) == []


def test_interpolate_limits_means_over_seeds_then_linear_in_speed(db: ReferenceDb) -> None:
    at20 = interpolate_limits(db, "norfolk_sandy_loam", 20.0, "passive")
    at50 = interpolate_limits(db, "norfolk_sandy_loam", 50.0, "passive")
    assert (at20["r_z_p1_n"], at20["r_z_p99_n"]) == pytest.approx((1000.0, 14000.0))
    assert (at50["r_z_p1_n"], at50["r_z_p99_n"]) == pytest.approx((2500.0, 15500.0))  # 3/4 of the way
    assert at50["bearing_exceedance_count"] == pytest.approx(0.5)
    assert at50["speed_kph"] == 50.0
    assert "r_z_p5_n" not in at50 and "code_version" not in at50  # NULL everywhere, and not a number
    assert set(at50) - {"speed_kph"} <= set(NUMERIC_COLUMNS)


def test_interpolate_limits_refuses_what_the_grid_does_not_cover(db: ReferenceDb) -> None:
    with pytest.raises(ParameterError, match=r"^speed_kph must be inside the grid's hull \[20, 60\] km/h, got 61"):
        interpolate_limits(db, "norfolk_sandy_loam", 61.0, "passive")
    with pytest.raises(ParameterError, match=r"^soil/mode must be a soil and mode present in the database, got "
                                             r"'norfolk_sandy_loam/active'"):
        interpolate_limits(db, "norfolk_sandy_loam", 40.0, "active")
    with pytest.raises(ParameterError, match="present in the database"):
        interpolate_limits(db, "norfolk_sandy_loam", 40.0, "passive", {"terrain_class": "D"})


def test_warn_fractions_from_the_band() -> None:
    limits = {"static_reaction_n": 10000.0, "static_bearing_capacity_n": 15000.0, "r_z_p99_n": 14000.0,
              "r_z_p1_n": 5000.0, "static_minimum_reaction_n": 3000.0}
    assert warn_fractions(limits) == pytest.approx({
        "alarm.bearing_warn_fraction": 0.1, "alarm.traction_warn_fraction": 0.2, "alarm.steering_warn_fraction": 0.3})
    clipped = warn_fractions({**limits, "r_z_p99_n": 16000.0, "r_z_p1_n": 40000.0})
    assert clipped["alarm.bearing_warn_fraction"] == 0.01 and clipped["alarm.steering_warn_fraction"] == 1.0


def test_reference_warn_fractions_for_a_scenario(db: ReferenceDb, tmp_path: Path) -> None:
    for column, value in (("static_bearing_capacity_n", 15000.0), ("static_minimum_reaction_n", 0.0)):
        db.connection.execute(f"UPDATE reference_values SET {column} = ?", (value,))
    db.connection.commit()
    scenario = Scenario(speed=40.0 / 3.6)  # norfolk_sandy_loam, passive: p1 2000, p99 15000 at 40 km/h
    assert reference_warn_fractions(db.path, scenario) == pytest.approx({
        "alarm.bearing_warn_fraction": 0.01, "alarm.traction_warn_fraction": 0.2, "alarm.steering_warn_fraction": 0.01})
    with pytest.raises(ParameterError, match=r"^reference_db must be a database covering this soil, mode and speed "
                                             r"\(speed_kph must be inside the grid's hull"):
        reference_warn_fractions(db.path, dataclasses.replace(scenario, speed=70.0 / 3.6))
    missing = tmp_path / "none.sqlite"
    with pytest.raises(ParameterError, match=r"^reference_db must be an existing rz sweep database"):
        reference_warn_fractions(missing, scenario)
    assert not missing.exists()  # looking did not create it


def test_a_reader_opens_the_database_read_only(db: ReferenceDb, tmp_path: Path) -> None:
    """The monitor and ``rz db`` read a database a sweep may be writing: they never write or create one."""
    before = db.path.read_bytes()
    reader = ReferenceDb(db.path, read_only=True)
    try:
        assert reader.rows() == db.rows()
        with pytest.raises(sqlite3.OperationalError, match="readonly"):
            reader.add(row(seed=42))
    finally:
        reader.close()
    assert db.path.read_bytes() == before
    with pytest.raises(sqlite3.OperationalError):
        ReferenceDb(tmp_path / "none.sqlite", read_only=True)
    assert not (tmp_path / "none.sqlite").exists()
