"""Queries of the reference-value database: rows, interpolated limits, plots."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from rz_bringup.sweep_db import RESULT_COLUMNS, ReferenceDb
from rz_model.errors import ParameterError

__all__ = ["interpolate_limits", "plot", "query", "warn_fractions"]

_NUMERIC = [c for c, t in RESULT_COLUMNS.items() if t in ("REAL", "INTEGER")]


def query(db: ReferenceDb, filters: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Rows whose key columns equal every filter value (numbers compared as floats)."""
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
    any axis not fixed by ``fixed`` (terrain class, vehicle scale, ...).

    Raises:
        ParameterError: If no rows match, or the speed lies outside the grid's speeds.
    """
    rows = query(db, {"soil": soil, "mode": mode, **(fixed or {})})
    if not rows:
        raise ParameterError("--soil/--mode", f"{soil}/{mode}", "a soil and mode present in the database")
    speeds = np.array(sorted({float(r["speed_kph"]) for r in rows}))
    if not speeds[0] <= speed_kph <= speeds[-1]:
        raise ParameterError("--speed", speed_kph, f"inside the grid's hull [{speeds[0]:g}, {speeds[-1]:g}] km/h")
    out: dict[str, float] = {"speed_kph": float(speed_kph)}
    for column in _NUMERIC:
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
    below p1 (their margins then fall below p1 - R_z^min and p1 - 0.2 R_z,s).
    """
    r_zs = limits["static_reaction_n"]

    def clip(x: float) -> float:
        return float(min(max(x / r_zs, 0.01), 1.0))

    return {
        "alarm.bearing_warn_fraction": clip(limits["static_bearing_capacity_n"] - limits["r_z_p99_n"]),
        "alarm.traction_warn_fraction": clip(limits["r_z_p1_n"] - limits["static_minimum_reaction_n"]),
        "alarm.steering_warn_fraction": clip(limits["r_z_p1_n"] - 0.2 * r_zs),
    }


def plot(db: ReferenceDb, out: Path) -> list[Path]:
    """Exceedance fraction against speed per soil, and R_z quantiles against vehicle scale (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    rows = db.rows()
    paths = []
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5), sharey=True)
    for ax, boundary, label in zip(axes, ("bearing", "traction", "steering"),
                                   ("above W_s", "below R_z^min", "below 0.2 R_z,s")):
        for soil in sorted({r["soil"] for r in rows}):
            for mode in sorted({r["mode"] for r in rows}):
                sel = [r for r in rows if r["soil"] == soil and r["mode"] == mode]
                speeds = sorted({r["speed_kph"] for r in sel})
                frac = [np.mean([r[f"{boundary}_exceedance_fraction"] for r in sel if r["speed_kph"] == s])
                        for s in speeds]
                ax.plot(speeds, frac, marker="o", label=f"{soil}, {mode}")
        ax.set_xlabel("speed [km/h]")
        ax.set_title(f"time fraction {label}")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("fraction of time [-]")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    paths.append(out / "exceedance_vs_speed.png")
    fig.savefig(paths[-1], dpi=100)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    scales = sorted({r["vehicle_scale"] for r in rows})
    for q in (1, 5, 50, 95, 99):
        values = [np.mean([r[f"r_z_p{q}_n"] / r["static_reaction_n"] for r in rows if r["vehicle_scale"] == s])
                  for s in scales]
        ax.plot(scales, values, marker="o", label=f"R_z {q} % quantile")
    ax.set_xlabel("vehicle scale (corner mass / 1401.7 kg)")
    ax.set_ylabel("R_z / R_z,s [-]")
    ax.set_title("R_z quantiles against vehicle size")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    paths.append(out / "quantiles_vs_scale.png")
    fig.savefig(paths[-1], dpi=100)
    plt.close(fig)
    return paths
