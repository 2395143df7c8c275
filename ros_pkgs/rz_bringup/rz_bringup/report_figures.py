"""The figures of ``rz report``: one function per paper figure, each returning a matplotlib Figure.

Figures are built with :class:`matplotlib.figure.Figure` directly (Agg canvas,
no pyplot and no display), so rendering has no global state.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from rz_model.reference.spectrum import PAPER_FIG13, amplitude_spectrum, paper_curve

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from rz_bringup.report_data import ReportData, Run

__all__ = ["FIGURES", "SECTION_LENGTH", "SPECTRUM_MAX_HZ"]

SECTION_LENGTH = 10.0
"""Length of the profile section of fig 5 [m]."""
SPECTRUM_MAX_HZ = 5.0
"""Upper frequency of fig 13 [Hz]."""
_SIZE = (10.0, 5.0)
_COLOURS = {"passive": "tab:blue", "semi_active": "tab:green", "active": "tab:red"}


def _figure(rows: int = 1, cols: int = 1, size: tuple[float, float] = _SIZE) -> tuple[Figure, np.ndarray]:
    fig = Figure(figsize=size, layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False).ravel())
    for ax in axes:
        ax.grid(True, alpha=0.3)
    return fig, axes


def _colour(run: Run) -> str:
    return _COLOURS.get(run.mode, "tab:purple")


def _clip_range(values: np.ndarray, low: float = 2.0, high: float = 98.0) -> tuple[float, float]:
    finite = values[np.isfinite(values)]
    lo, hi = np.percentile(finite, [low, high])
    pad = 0.1 * (hi - lo) or 1.0
    return float(lo - pad), float(hi + pad)


# -- fig 5 ------------------------------------------------------------------------------------------------

def profile_and_friction(data: ReportData) -> Figure:
    """Fig 5: height profile [mm] and mu_px over the first 10 m of the drive."""
    fig, (top, bottom) = _figure(2, 1, (10.0, 6.0))
    sim = data.profile
    x0 = data.offset
    keep = sim.position <= x0 + SECTION_LENGTH
    top.plot(sim.position[keep], sim.height[keep] * 1e3, color="tab:brown", label="library (params.yaml), 1 kHz")
    xg, hg = data.recorded_ground
    rec = xg <= x0 + SECTION_LENGTH
    top.plot(xg[rec], hg[rec] * 1e3, "o", ms=3, color="k", label="bag ground_truth/state (ground)")
    top.set_ylabel("height z_g, z up [mm]")
    top.set_title("Height profile and peak friction coefficient (cf. paper fig 5)")
    top.legend(loc="best")
    bottom.plot(sim.position[keep], sim.peak_friction[keep], color="tab:olive", label="library mu_px, 1 kHz")
    xf, mu = data.recorded_friction
    rec = xf <= x0 + SECTION_LENGTH
    window = float(np.median(np.diff(xf))) if xf.size > 1 else 0.0  # stamps end their window
    bottom.fill_between(xf[rec], mu[rec, 0], mu[rec, 2], color="tab:gray", alpha=0.4, step="pre",
                        label="bag peak_friction min-max per window")
    bottom.plot(xf[rec] - window / 2, mu[rec, 1], ".", ms=3, color="k", label="bag peak_friction mean")
    bottom.set_xlabel("distance travelled [m]")
    bottom.set_ylabel("peak friction mu_px [-]")
    bottom.legend(loc="best")
    return fig


# -- figs 6-8 ---------------------------------------------------------------------------------------------

def _held_time(data: ReportData) -> np.ndarray:
    return np.arange(data.held_still.force.size) * data.held_still_dt


def required_semi_active(data: ReportData) -> Figure:
    """Fig 6: C_s of eq 16 that holds the sprung mass still, vs time."""
    fig, (ax,) = _figure()
    c_s = data.held_still.damping
    ax.plot(_held_time(data), c_s / 1e3, lw=0.7, color="tab:green", label="required C_s (eq 16, z_s'' = 0)")
    sp = data.scenario.suspension
    ax.axhspan(sp.semi_active_min_damping / 1e3, sp.semi_active_max_damping / 1e3, color="tab:green", alpha=0.12,
               label="semi-active damper range")
    ax.axhline(0.0, color="k", lw=0.8)
    lo, hi = _clip_range(c_s / 1e3)
    ax.set_ylim(lo, hi)
    outside = np.mean((c_s / 1e3 < lo) | (c_s / 1e3 > hi)) * 100
    ax.set_title(f"Semi-active damping to fully stabilise the sprung mass (cf. fig 6); {outside:.1f} % of samples "
                 "off scale")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("damping coefficient C_s [kN s/m]")
    ax.legend(loc="upper right")
    return fig


def required_active(data: ReportData) -> Figure:
    """Fig 7: F_sd of eq 20 that holds the sprung mass still, vs time."""
    fig, (ax,) = _figure()
    ax.plot(_held_time(data), data.held_still.force / 1e3, lw=0.8, color="tab:red",
            label="required F_sd = K_s L (eq 20)")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_title("Active suspension force to fully stabilise the sprung mass (cf. fig 7)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("suspension force F_sd [kN]")
    ax.legend(loc="upper right")
    return fig


def required_histograms(data: ReportData) -> Figure:
    """Fig 8: histograms of the required C_s (left) and F_sd (right)."""
    fig, (left, right) = _figure(1, 2)
    c_s = data.held_still.damping / 1e3
    finite = c_s[np.isfinite(c_s)]
    lo, hi = _clip_range(finite)
    shown = finite[(finite >= lo) & (finite <= hi)]
    left.hist(shown, bins=60, color="tab:green", label=f"C_s, {shown.size} of {finite.size} samples")
    left.set_xlabel("damping coefficient C_s [kN s/m]")
    left.set_ylabel("count [samples]")
    left.set_title("Semi-active damping (eq 16)")
    left.legend(loc="upper right")
    right.hist(data.held_still.force / 1e3, bins=60, color="tab:red", label="F_sd, all samples")
    right.set_xlabel("suspension force F_sd [kN]")
    right.set_ylabel("count [samples]")
    right.set_title("Active force (eq 20)")
    right.legend(loc="upper right")
    fig.suptitle("Histograms of the damping and force that hold the sprung mass still (cf. fig 8)")
    return fig


# -- figs 9-10 --------------------------------------------------------------------------------------------

def _accelerations(data: ReportData, which: str, title: str) -> Figure:
    fig, (ax,) = _figure()
    for run in data.runs:
        values = run.sprung_accel if which == "sprung" else run.unsprung_accel
        ax.plot(run.accel_time, values, lw=0.9, color=_colour(run), label=run.label,
                ls="--" if run.simulated else "-")
    ax.set_title(title)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"{which} mass acceleration, z up [m/s^2]")
    ax.legend(loc="upper right")
    return fig


def sprung_acceleration(data: ReportData) -> Figure:
    """Fig 9: sprung-mass acceleration, passive beside variable damping."""
    return _accelerations(data, "sprung", "Sprung mass acceleration (cf. fig 9)")


def unsprung_acceleration(data: ReportData) -> Figure:
    """Fig 10: unsprung-mass acceleration, passive beside variable damping."""
    return _accelerations(data, "unsprung", "Unsprung mass acceleration (cf. fig 10)")


# -- figs 11-12 -------------------------------------------------------------------------------------------

def _reaction(ax: Axes, data: ReportData, run: Run) -> None:
    if not run.simulated:
        ax.plot(run.truth_time, run.truth / 1e3, lw=0.8, color="0.55", label="ground truth R_z (eq 5)")
    name = "R_z (simulated, eq 5)" if run.simulated else "estimated R_z (eq 15/19, recorded)"
    ax.plot(run.time, run.r_z / 1e3, lw=0.9, color=_colour(run), label=name)
    ax.plot(run.time, run.bearing / 1e3, lw=1.1, color="tab:brown", label="W_s bearing capacity (eq 10)")
    ax.plot(run.time, run.minimum / 1e3, lw=1.1, color="tab:orange", label="R_z^min from recorded mu_px (eq 13)")
    ax.axhline(data.steering_limit / 1e3, color="tab:purple", ls="--", lw=1.1, label="0.2 R_z,s steering limit")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("normal reaction R_z [kN]")
    ax.legend(loc="upper right", fontsize="small", ncol=2)


def _reaction_figure(data: ReportData, run: Run, title: str) -> Figure:
    fig, (ax,) = _figure()
    _reaction(ax, data, run)
    low = min(0.0, *(r.r_z.min() for r in data.runs))
    high = max(*(r.r_z.max() for r in data.runs), *(r.bearing.max() for r in data.runs))
    ax.set_ylim(low / 1e3, 1.3 * high / 1e3)  # the same scale in figs 11 and 12, with room for the legend
    ax.set_title(f"{title}: {run.label}")
    return fig


def reaction_passive(data: ReportData) -> Figure:
    """Fig 11: R_z and its three boundaries, passive damping."""
    return _reaction_figure(data, data.passive, "Dynamic normal reaction, passive damping (cf. fig 11)")


def reaction_variable(data: ReportData) -> Figure:
    """Fig 12: R_z and its three boundaries, variable (semi-active or active) damping."""
    return _reaction_figure(data, data.variable, "Dynamic normal reaction, variable damping (cf. fig 12)")


# -- fig 13 -----------------------------------------------------------------------------------------------

def reaction_spectrum(data: ReportData) -> Figure:
    """Fig 13: amplitude spectrum of the true R_z, 0-5 Hz, with the dominant peaks annotated."""
    fig, (ax,) = _figure()
    for run in data.runs:
        freq, amp = amplitude_spectrum(run.truth, data.rate_hz)
        keep = freq <= SPECTRUM_MAX_HZ
        ax.plot(freq[keep], amp[keep] / 1e3, marker=".", lw=1.0, color=_colour(run), label=run.label)
        for rank, peak in enumerate(run.peaks):
            ax.axvline(peak.frequency, color=_colour(run), ls=":", lw=1.0)
            ax.annotate(f"{peak.frequency:.2f} Hz\n{peak.amplitude / 1e3:.2f} kN", (peak.frequency, 1.0),
                        xycoords=("data", "axes fraction"), xytext=(4, -14 - 26 * rank - 56 * (run is data.variable)),
                        textcoords="offset points", color=_colour(run), fontsize="small", va="top")
        curve = paper_curve(run.mode)
        paper = PAPER_FIG13[curve]
        ax.plot([p.frequency for p in paper], [p.amplitude / 1e3 for p in paper], ls="none", marker="x", ms=8,
                mew=2, color=_colour(run), label=f"the paper's fig 13, {curve} (its 10 s record)")
    ax.set_xlim(0.0, SPECTRUM_MAX_HZ)
    ax.set_yscale("log")
    ax.set_ylim(bottom=1e-2)
    ax.set_title("Normal reaction, frequency domain (cf. fig 13); the 0 Hz bin is the mean")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("amplitude of R_z [kN]")
    ax.legend(loc="upper right")
    return fig


FIGURES: dict[str, tuple[Callable[[ReportData], Figure], str]] = {
    "fig05_profile_friction": (profile_and_friction,
        ("Height profile and peak friction mu_px over the first 10 m of the drive: lines regenerated with the "
        "library from params.yaml (the terrain under the tire, 1 kHz); markers and band from the bag "
        "(ground_truth/state ground height and peak_friction at 100 Hz, placed by the speed from params.yaml).")),
    "fig06_required_damping": (required_semi_active,
        ("Semi-active damping coefficient C_s of eq 16 that holds the sprung mass still (z_s'' = 0), simulated with "
        "the library from params.yaml in ideal active mode over the same terrain, 10 s; the band is the "
        "semi-active damper's range, values beyond the 2-98 % percentiles are off scale (L' near 0).")),
    "fig07_required_force": (required_active,
        ("Active suspension force F_sd of eq 20 that holds the sprung mass still, simulated with the library from "
        "params.yaml in ideal active mode over the same terrain, 10 s.")),
    "fig08_required_histograms": (required_histograms,
        "Histograms of the required C_s (left, within its 2-98 % percentiles) and F_sd (right) of figs 6 and 7."),
    "fig09_sprung_acceleration": (sprung_acceleration,
        ("Sprung-mass acceleration (z up): the bag's mode from its ground_truth/state (100 Hz), the other mode "
        "simulated with the library from params.yaml over the same terrain (1 kHz, dashed).")),
    "fig10_unsprung_acceleration": (unsprung_acceleration,
        ("Unsprung-mass acceleration (z up): the bag's mode from its ground_truth/state (100 Hz), the other mode "
        "simulated with the library from params.yaml over the same terrain (1 kHz, dashed).")),
    "fig11_reaction_passive": (reaction_passive,
        ("R_z with passive damping and its boundaries W_s (at each R_z), R_z^min (from the recorded mu_px, the "
        "window minimum) and 0.2 R_z,s; recorded if the bag is passive (estimate and ground truth), else simulated.")),
    "fig12_reaction_variable": (reaction_variable,
        ("R_z with variable (semi-active or active) damping and the same three boundaries; recorded if the bag is "
        "in that mode (estimate and ground truth), else simulated with the library in active mode (with the "
        "params.yaml force limit; 0 = ideal).")),
    "fig13_reaction_spectrum": (reaction_spectrum,
        ("Amplitude spectrum of the true R_z (bag ground truth, or simulated), 0-5 Hz, log scale; the dotted "
        "lines are the two dominant peaks from rz_model.reference.spectrum.dominant_peaks (Welch RMS-equivalent "
        "amplitude); the crosses are the peaks the paper reads off its fig 13. An amplitude spectrum's peaks fall "
        "as 1/sqrt(record length) on a random road and grow as sqrt(roughness): the summary table reads the first "
        "10 s as the paper does, and docs/performance.md (fig13) compares at a roughness calibrated on the paper.")),
}
