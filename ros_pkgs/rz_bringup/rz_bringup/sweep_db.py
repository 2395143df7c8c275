"""The reference-value database: one SQLite file, one row per grid point.

Schema (table ``reference_values``): the grid point's parameters (``soil``,
``terrain_class``, ``speed_kph``, ``mode``, ``vehicle_scale``, ``estimator``,
``noise_mm``, ``seed``, ``duration_s``, ``rate_hz``) with a unique index over them, then
the results of :func:`rz_model.sweep.evaluate` and ``code_version``.  Each row is
committed on its own in WAL mode, so a killed sweep loses at most the rows in flight and
never leaves a corrupt file; a rerun skips the rows already present.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

__all__ = ["KEY_COLUMNS", "RESULT_COLUMNS", "ReferenceDb"]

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


def _key(point: Mapping[str, Any]) -> tuple[Any, ...]:
    return tuple(float(point[k]) if KEY_COLUMNS[k] == "REAL" else point[k] for k in KEY_COLUMNS)


class ReferenceDb:
    """An open reference-value database (created if missing)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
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
        return [dict(zip(names, r)) for r in cursor]

    def close(self) -> None:
        """Close the connection."""
        self.connection.close()
