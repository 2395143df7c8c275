"""Plots of the reference-value database (:mod:`rz_model.reference.reference_db`), for ``rz db plot``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rz_model.reference.reference_db import ReferenceDb

__all__ = ["plot"]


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
                                   ("above W_s", "below R_z^min", "below 0.2 R_z,s"), strict=True):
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
