"""The reference-value database: one SQLite file, one row per grid point, and its queries.

``rz sweep`` fills it, ``rz db`` prints and plots it, and the monitor node takes its WARN
margins from it; all of them go through this module (stdlib ``sqlite3`` and numpy only).

Schema (table ``reference_values``): the grid point's parameters (``soil``,
``terrain_class``, ``speed_kph``, ``mode``, ``vehicle_scale``, ``estimator``,
``noise_mm``, ``seed``, ``duration_s``, ``rate_hz``) with a unique index over them, then
the results of :func:`rz_model.reference.sweep.evaluate` and ``code_version``.  Each row is
committed on its own in WAL mode, so a killed sweep loses at most the rows in flight and
never leaves a corrupt file; a rerun skips the rows already present.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rz_model.errors import ParameterError

if TYPE_CHECKING:
    from rz_model.physics.scenario import Scenario

__all__ = [
    "KEY_COLUMNS",
    "NUMERIC_COLUMNS",
    "RESULT_COLUMNS",
    "ReferenceDb",
    "interpolate_limits",
    "query",
    "reference_warn_fractions",
    "warn_fractions",
]

KEY_COLUMNS = {
    "soil": "TEXT", "terrain_class": "TEXT", "speed_kph": "REAL", "mode": "TEXT", "vehicle_scale": "REAL",
    "estimator": "TEXT", "noise_mm": "REAL", "seed": "INTEGER", "duration_s": "REAL", "rate_hz": "REAL",
}
RESULT_COLUMNS = {
    "static_reaction_n": "REAL", "static_bearing_capacity_n": "REAL", "static_minimum_reaction_n": "REAL",
    **{f"r_z_p{q}_n": "REAL" for q in (1, 5, 50, 95, 99)}, "r_z_min_n": "REAL", "r_z_max_n": "REAL",
    "bearing_exceedance_fraction": "REAL", "bearing_exceedance_count": "INTEGER",
    "traction_exceedance_fraction": "REAL", "traction_exceedance_count": "INTEGER",
    "steering_exceedance_fraction": "REAL", "steering_exceedance_count": "INTEGER",
    "dominant_frequency_hz": "REAL", "dominant_amplitude_n": "REAL", "observer_rms_error_n": "REAL",
    "code_version": "TEXT",
}
NUMERIC_COLUMNS = [c for c, t in RESULT_COLUMNS.items() if t in ("REAL", "INTEGER")]
"""The result columns that :func:`interpolate_limits` interpolates."""


def _key(point: Mapping[str, Any]) -> tuple[Any, ...]:
    return tuple(float(point[k]) if KEY_COLUMNS[k] == "REAL" else point[k] for k in KEY_COLUMNS)


class ReferenceDb:
    """An open reference-value database.

    Args:
        path: The SQLite file; created with its table if missing, unless ``read_only``.
        read_only: Open an existing file for reading only (``mode=ro``): what a reader
            such as the monitor or ``rz db`` needs, so that it never creates, migrates or
            locks a database that a sweep may be writing.
    """

    def __init__(self, path: str | Path, read_only: bool = False) -> None:
        self.path = Path(path)
        self.read_only = read_only
        if read_only:
            self.connection = sqlite3.connect(f"{self.path.resolve().as_uri()}?mode=ro", uri=True)
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.connection = sqlite3.connect(self.path)
        self.connection.execute("PRAGMA journal_mode=WAL")
        columns = ", ".join(f"{n} {t} NOT NULL" for n, t in KEY_COLUMNS.items())
        results = ", ".join(f"{n} {t}" for n, t in RESULT_COLUMNS.items())
        self.connection.execute(f"CREATE TABLE IF NOT EXISTS reference_values ({columns}, {results})")
        self.connection.execute(
            f"CREATE UNIQUE INDEX IF NOT EXISTS reference_point ON reference_values ({', '.join(KEY_COLUMNS)})")
        self.connection.commit()

    def present(self) -> set[tuple[Any, ...]]:
        """Keys of the rows already stored."""
        return {tuple(r) for r in self.connection.execute(f"SELECT {', '.join(KEY_COLUMNS)} FROM reference_values")}

    def missing(self, points: Iterable[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
        """The points not yet stored, in order."""
        done = self.present()
        return [p for p in points if _key(p) not in done]

    def add(self, row: Mapping[str, Any]) -> None:
        """Store one row and commit it (a duplicate point is ignored)."""
        names = [*KEY_COLUMNS, *RESULT_COLUMNS]
        values = [*_key(row), *(row.get(n) for n in RESULT_COLUMNS)]
        self.connection.execute(
            f"INSERT OR IGNORE INTO reference_values ({', '.join(names)}) VALUES ({', '.join('?' * len(names))})",
            values)
        self.connection.commit()

    def rows(self) -> list[dict[str, Any]]:
        """Every row as a dict, in key order."""
        cursor = self.connection.execute(f"SELECT * FROM reference_values ORDER BY {', '.join(KEY_COLUMNS)}")
        names = [d[0] for d in cursor.description]
        return [dict(zip(names, r, strict=True)) for r in cursor]

    def close(self) -> None:
        """Close the connection."""
        self.connection.close()


def query(db: ReferenceDb, filters: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Rows whose key columns equal every filter value (numbers compared as floats; None matches all)."""
    out = []
    for row in db.rows():
        if all(_equal(row[k], v) for k, v in filters.items() if v is not None):
            out.append(row)
    return out


def _equal(stored: Any, wanted: Any) -> bool:
    if isinstance(stored, (int, float)) and not isinstance(stored, bool):
        return float(stored) == float(wanted)
    return str(stored) == str(wanted)


def interpolate_limits(db: ReferenceDb, soil: str, speed_kph: float, mode: str,
                       fixed: Mapping[str, Any] | None = None) -> dict[str, float]:
    """Reference values at ``speed_kph``, linear in speed between the grid's speeds.

    At each grid speed the value is the mean over the matching rows: over the seeds, and over
    any axis not fixed by ``fixed`` (terrain class, vehicle scale, ...).  A column is left out
    if it is NULL in every matching row at one of the grid's speeds.

    Raises:
        ParameterError: If no rows match, or the speed lies outside the grid's speeds.
    """
    rows = query(db, {"soil": soil, "mode": mode, **(fixed or {})})
    if not rows:
        raise ParameterError("soil/mode", f"{soil}/{mode}", "a soil and mode present in the database")
    speeds = np.array(sorted({float(r["speed_kph"]) for r in rows}))
    if not speeds[0] <= speed_kph <= speeds[-1]:
        raise ParameterError("speed_kph", speed_kph, f"inside the grid's hull [{speeds[0]:g}, {speeds[-1]:g}] km/h")
    out: dict[str, float] = {"speed_kph": float(speed_kph)}
    for column in NUMERIC_COLUMNS:
        means = []
        for s in speeds:
            values = [r[column] for r in rows if float(r["speed_kph"]) == s and r[column] is not None]
            means.append(float(np.mean(values)) if values else np.nan)
        means_arr = np.array(means)
        if np.all(np.isfinite(means_arr)):
            out[column] = float(np.interp(speed_kph, speeds, means_arr))
    return out


def warn_fractions(limits: Mapping[str, float]) -> dict[str, float]:
    """WARN margins (x R_z,s) that warn when R_z leaves its reference 1-99 % band.

    Bearing warns once the margin is below W_s - p99; traction and steering once R_z is
    below p1 (their margins then fall below p1 - R_z^min and p1 - 0.2 R_z,s).  Each is
    clipped to [0.01, 1], the range of the ``alarm.*_warn_fraction`` parameters.
    """
    r_zs = limits["static_reaction_n"]

    def clip(x: float) -> float:
        return float(min(max(x / r_zs, 0.01), 1.0))

    return {
        "alarm.bearing_warn_fraction": clip(limits["static_bearing_capacity_n"] - limits["r_z_p99_n"]),
        "alarm.traction_warn_fraction": clip(limits["r_z_p1_n"] - limits["static_minimum_reaction_n"]),
        "alarm.steering_warn_fraction": clip(limits["r_z_p1_n"] - 0.2 * r_zs),
    }


def reference_warn_fractions(path: str | Path, scenario: Scenario) -> dict[str, float]:
    """The monitor's WARN margins from the database at ``path``, for the scenario's soil, speed and mode.

    Raises:
        ParameterError: Named ``reference_db`` (the monitor's parameter): no file at ``path``, or
            the database does not cover the soil, mode and speed.
    """
    if not Path(path).is_file():
        raise ParameterError("reference_db", str(path), "an existing rz sweep database")
    db = ReferenceDb(path, read_only=True)
    try:
        limits = interpolate_limits(db, scenario.soil.name, scenario.speed * 3.6, scenario.suspension.mode.value)
    except ParameterError as err:
        raise ParameterError("reference_db", str(path),
                             f"a database covering this soil, mode and speed ({err})") from None
    finally:
        db.close()
    return warn_fractions(limits)
