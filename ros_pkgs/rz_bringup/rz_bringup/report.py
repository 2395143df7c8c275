"""``rz report BAG --out DIR``: the paper's figs 5-13 from a recorded drive, as PNGs and one HTML page.

The bag holds one drive in one suspension mode.  What the paper compares
(passive beside variable damping, the damping that holds the sprung mass still)
needs the other mode too: it is simulated with the library from the bag's
``params.yaml`` (in the directory, else the copy in the MCAP) over the same terrain, and
labelled "simulated" wherever it is shown.  The boundaries are recomputed with
:class:`~rz_model.monitoring.boundaries.BoundaryTable` from the recorded R_z and mu_px, as the monitor does.
"""

from __future__ import annotations

import base64
import dataclasses
import html
from pathlib import Path

import numpy as np

from rz_bag.errors import BagReadError
from rz_bag.reader import open_bag
from rz_bag.scenario import bag_scenario
from rz_bag.series import Series, load_series
from rz_bringup.report_data import ReportData, Run
from rz_model.config import parse_parameters, scenario_from_parameters
from rz_model.monitoring.boundaries import BoundaryTable
from rz_model.parameters.params import SuspensionMode
from rz_model.physics.drive import Drive, drive
from rz_model.physics.inverse import required_damping
from rz_model.physics.scenario import Scenario, corner_scenario, static_peak_friction
from rz_model.reference.spectrum import PAPER_FIG13, Peak, dominant_peaks, fig13_reading, paper_curve

__all__ = ["load_report_data", "render_report"]

HELD_STILL_DURATION = 10.0
"""Length of the simulated active drive of figs 6-8 [s], as in the paper."""
DEFAULT_WHEELBASE = 3.0
"""corner_sim's default wheelbase [m] (rear corners run on the front track this far behind)."""


def _series(series: dict[str, Series], topic: str, bag: Path) -> Series:
    found = series.get(topic)
    if found is None or found.count == 0:
        raise BagReadError(f"{bag}: topic {topic} is missing or empty; a report needs it (topics: "
                           f"{', '.join(sorted(series)) or 'none'})")
    return found


def _find_corner(series: dict[str, Series], bag: Path) -> str:
    corners = sorted(t.split("/")[1] for t in series if t.endswith("/ground_truth/state"))
    if not corners:
        raise BagReadError(f"{bag}: no /<corner>/ground_truth/state topic; topics: {', '.join(sorted(series))}")
    return "fl" if "fl" in corners else corners[0]


def _with_mode(scenario: Scenario, mode: SuspensionMode) -> Scenario:
    return dataclasses.replace(scenario, suspension=dataclasses.replace(scenario.suspension, mode=mode))


def _simulated_run(scenario: Scenario, table: BoundaryTable, sim: Drive, mu_time: np.ndarray,
                   mu: np.ndarray) -> Run:
    traj = sim.trajectory
    t = traj.time
    mu_t = np.interp(t, mu_time, mu)
    bounds = table.boundaries(traj.normal_reaction, mu_t)
    return Run(scenario.suspension.mode.value, True, t, traj.normal_reaction, t, traj.normal_reaction, t,
               -traj.a_s, -traj.a_u, bounds.bearing_capacity, bounds.minimum_reaction)  # paper z down -> z up


def load_report_data(bag: Path, corner: str | None = None) -> ReportData:
    """Read the bag and its ``params.yaml``, and simulate what the bag does not hold.

    Raises:
        BagReadError: If the scenario (``params.yaml`` in the directory or in the MCAP) or a
            needed topic is missing.
    """
    ran = bag_scenario(open_bag(bag))
    if ran is None:
        raise BagReadError(f"{bag}: no scenario (params.yaml in the directory or in the MCAP); "
                           "a report needs the scenario the graph ran")
    params = parse_parameters(ran.text, str(ran.source), "corner_sim")
    series, _ = load_series(bag)
    corner = corner or _find_corner(series, bag)
    scenario, offset = corner_scenario(scenario_from_parameters(params), corner,
                                       float(params.get("wheelbase", DEFAULT_WHEELBASE)))
    truth = _series(series, f"/{corner}/ground_truth/normal_reaction", bag)
    est = series.get(f"/{corner}/normal_reaction") or truth
    state = _series(series, f"/{corner}/ground_truth/state", bag)
    friction = _series(series, f"/{corner}/peak_friction", bag)
    t0 = int(truth.stamps_ns[0])

    def seconds(s: Series) -> np.ndarray:
        t: np.ndarray = (s.stamps_ns - t0) * 1e-9
        return t

    rate = scenario.rate_hz
    duration = truth.count / rate
    table = BoundaryTable(scenario.corner, scenario.tire, scenario.soil, scenario.traction)
    mu_time, mu = seconds(friction), friction.values[:, 0]  # the worst (lowest) mu_px of each window, as the monitor
    t_est, r_est = seconds(est), est.values[:, 0]
    bounds = table.boundaries(r_est, np.interp(t_est, mu_time, mu))
    mode = scenario.suspension.mode
    recorded = Run(mode.value, False, t_est, r_est, seconds(truth), truth.values[:, 0], seconds(state),
                   state.values[:, 6], state.values[:, 7], bounds.bearing_capacity, bounds.minimum_reaction)
    profile = drive(scenario, duration, offset)
    other_mode = SuspensionMode.ACTIVE if mode is SuspensionMode.PASSIVE else SuspensionMode.PASSIVE
    other_scenario = _with_mode(scenario, other_mode)
    other = _simulated_run(other_scenario, table, drive(other_scenario, duration, offset), mu_time, mu)
    recorded, other = (_with_peaks(r, rate) for r in (recorded, other))
    passive, variable = (recorded, other) if mode is SuspensionMode.PASSIVE else (other, recorded)

    active = dataclasses.replace(scenario, suspension=dataclasses.replace(
        scenario.suspension, mode=SuspensionMode.ACTIVE, active_force_limit=0.0))
    still = drive(active, HELD_STILL_DURATION, offset).trajectory
    _, common_est, common_truth = np.intersect1d(est.stamps_ns, truth.stamps_ns, return_indices=True)
    err = est.values[common_est, 0] - truth.values[common_truth, 0]
    distance = offset + scenario.speed * seconds(state)
    static_mu = static_peak_friction(scenario)
    w_s, r_min = table.static_boundaries(static_mu)
    return ReportData(
        bag=bag, corner=corner, scenario=scenario, rate_hz=rate, offset=offset, profile=profile,
        recorded_ground=(distance, state.values[:, 2]),
        recorded_friction=(offset + scenario.speed * mu_time, friction.values[:, :3]),
        passive=passive, variable=variable,
        held_still=required_damping(scenario.corner, still.travel, still.travel_rate), held_still_dt=still.dt,
        static_bearing=w_s, static_minimum=r_min, steering_limit=table.steering,
        static_reaction=table.static_reaction,
        estimator_rms=float(np.sqrt(np.mean(err**2))) if err.size and est is not truth else float("nan"),
        replay_error=float(np.max(np.abs(profile.trajectory.normal_reaction[: truth.count] - truth.values[:, 0]))))


def _with_peaks(run: Run, rate_hz: float) -> Run:
    """The run with the dominant peaks of its true R_z and the paper's reading of it (fig 13)."""
    seconds, paper = fig13_reading(run.truth, rate_hz, run.mode)
    return dataclasses.replace(run, peaks=tuple(dominant_peaks(run.truth, rate_hz, count=2)), paper_peaks=tuple(paper),
                               paper_seconds=seconds)


def _peak_text(peaks: tuple[Peak, ...]) -> str:
    return "; ".join(f"{p.frequency:.2f} Hz: {p.amplitude / 1e3:.2f} kN" for p in peaks)


# -- summary table --------------------------------------------------------------------------------------

def _run_rows(data: ReportData) -> list[tuple[str, ...]]:
    dt = 1.0 / data.rate_hz
    rows: list[tuple[str, ...]] = []
    for run in data.runs:
        r = run.r_z
        rows.append((
            html.escape(run.label) + ("" if run.simulated else " estimate"),
            f"{r.mean() / 1e3:.3f}", f"{r.std() / 1e3:.3f}", f"{r.min() / 1e3:.3f}", f"{r.max() / 1e3:.3f}",
            f"{np.sum(r > run.bearing) * dt:.3f}", f"{np.sum(r < run.minimum) * dt:.3f}",
            f"{np.sum(r < data.steering_limit) * dt:.3f}", _peak_text(run.peaks),
            f"{_peak_text(run.paper_peaks) or 'none in the band'} ({run.paper_seconds:g} s)",
            _peak_text(PAPER_FIG13[paper_curve(run.mode)])))
    return rows


def summary_html(data: ReportData) -> str:
    """The summary tables as HTML."""
    head = ("run", "mean [kN]", "std [kN]", "min [kN]", "max [kN]", "time above W_s [s]",
            "time below R_z^min [s]", "time below 0.2 R_z,s [s]", "dominant peaks of true R_z",
            "true R_z read as the paper's fig 13 (its first 10 s; amplitudes compare at 10 s only)",
            "the paper's fig 13")
    rows = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in _run_rows(data))
    statics = [
        ("static normal reaction R_z,s", f"{data.static_reaction / 1e3:.3f} kN"),
        ("bearing capacity W_s at R_z,s (eq 10)", f"{data.static_bearing / 1e3:.3f} kN"),
        ("R_z^min at R_z,s and the static mu_px (eq 13)", f"{data.static_minimum / 1e3:.3f} kN"),
        ("steering limit 0.2 R_z,s", f"{data.steering_limit / 1e3:.3f} kN"),
        ("estimator RMS error vs ground truth",
         f"{data.estimator_rms:.1f} N ({100 * data.estimator_rms / data.static_reaction:.2f} % of R_z,s)"),
        ("library replay vs bag ground truth (max |dR_z|)", f"{data.replay_error:.3g} N"),
    ]
    static_rows = "".join(f"<tr><th>{html.escape(k)}</th><td>{v}</td></tr>" for k, v in statics)
    return (f'<table class="summary"><tr>{"".join(f"<th>{h}</th>" for h in head)}</tr>{rows}</table>\n'
            f'<table class="static">{static_rows}</table>')


def _html_page(data: ReportData, figures: list[tuple[Path, str]]) -> str:
    sc = data.scenario
    blocks = []
    for path, caption in figures:
        b64 = base64.b64encode(path.read_bytes()).decode("ascii")
        blocks.append(f'<figure id="{path.stem}"><img alt="{path.stem}" src="data:image/png;base64,{b64}">'
                      f"<figcaption><b>{path.stem}</b>: {html.escape(caption)}</figcaption></figure>")
    title = f"rz report: {data.bag.name}, corner {data.corner}"
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>body{{font-family:sans-serif;max-width:1100px;margin:auto}} table{{border-collapse:collapse;margin:1em 0}}
td,th{{border:1px solid #999;padding:3px 6px;text-align:right}} img{{max-width:100%}} figure{{margin:1.5em 0}}</style>
</head><body><h1>{html.escape(title)}</h1>
<p>Recorded mode: {html.escape(sc.suspension.mode.value)}; soil {html.escape(sc.soil.name)}; speed
{sc.speed * 3.6:.1f} km/h; terrain class {html.escape(str(sc.terrain.terrain_class))}, seed {sc.terrain.seed};
{data.passive.truth_time.size / data.rate_hz:.1f} s at {data.rate_hz:g} Hz.
Runs marked "simulated" are the library driven from the bag's params.yaml over the same terrain.</p>
<h2>Summary</h2>
{summary_html(data)}
<h2>Figures</h2>
{"".join(blocks)}
</body></html>
"""


def render_report(bag: Path, out: Path, corner: str | None = None) -> list[Path]:
    """Write figs 5-13 as PNGs and ``index.html`` into ``out``; return their paths (the HTML last).

    Raises:
        BagReadError: If the bag lacks ``params.yaml`` or a needed topic.
    """
    from rz_bringup.report_figures import FIGURES  # matplotlib (0.4 s) only when drawing, not on every `rz`

    data = load_report_data(Path(bag), corner)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    figures = []
    for name, (draw, caption) in FIGURES.items():
        path = out / f"{name}.png"
        draw(data).savefig(path, dpi=100)
        figures.append((path, caption))
    index = out / "index.html"
    index.write_text(_html_page(data, figures), encoding="utf-8")
    return [p for p, _ in figures] + [index]
