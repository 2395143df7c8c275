"""Reference values across soils, terrains, speeds, modes and vehicle sizes (the paper's next step).

A grid is a YAML map of axes (``soil``, ``terrain_class``, ``speed_kph``, ``mode``,
``vehicle_scale``, ``estimator``, ``noise_mm``, ``seed``) and scalars that apply to every
point (``duration_s``, ``rate_hz``).  An axis may be one value or a list; one left out takes
its default.  :func:`grid_points` expands the full product; :func:`evaluate` runs one point
through the same library code as the live graph (simulated corner, travel sensor, then the
observer's and the monitor's pipelines, :class:`~rz_model.pipelines.observer_pipeline.ObserverPipeline`
and :class:`~rz_model.pipelines.monitor_pipeline.MonitorPipeline`) and returns its row of reference values.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from rz_model.errors import ParameterError, SinkageError
from rz_model.estimation.input_guard import InputLimits
from rz_model.estimation.observer import EstimatorParams
from rz_model.monitoring.alarms import AlarmParams
from rz_model.monitoring.boundaries import BoundaryTable
from rz_model.parameters.params import SuspensionMode
from rz_model.physics.coupling import static_normal_reaction
from rz_model.physics.drive import drive
from rz_model.physics.scenario import Scenario, static_peak_friction
from rz_model.physics.sensor import SensorParams, TravelSensor
from rz_model.physics.terrain import TerrainParams
from rz_model.pipelines.monitor_pipeline import MonitorPipeline
from rz_model.pipelines.observer_pipeline import ObserverPipeline, grid_stamps
from rz_model.reference.metrics import excursions
from rz_model.reference.spectrum import dominant_peaks
from rz_model.soil.soils import soil_by_name

__all__ = ["AXES", "SCALARS", "evaluate", "grid_points", "scaled_scenario"]

AXES: dict[str, Any] = {
    "soil": "norfolk_sandy_loam",
    "terrain_class": "E",
    "speed_kph": 40.0,
    "mode": "passive",
    "vehicle_scale": 1.0,
    "estimator": "kalman",
    "noise_mm": 0.05,
    "seed": 0,
}
SCALARS: dict[str, Any] = {"duration_s": 10.0, "rate_hz": 1000.0}


def grid_points(grid: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Every point of the grid's full product, in a stable order.

    Raises:
        ParameterError: For a key that is neither an axis nor a scalar.
    """
    unknown = sorted(set(grid) - set(AXES) - set(SCALARS))
    if unknown:
        raise ParameterError(f"grid.{unknown[0]}", grid[unknown[0]],
                             "an axis (" + ", ".join(AXES) + ") or a scalar (" + ", ".join(SCALARS) + ")")
    axes = {k: (grid[k] if isinstance(grid.get(k), list) else [grid.get(k, default)]) for k, default in AXES.items()}
    scalars = {k: grid.get(k, default) for k, default in SCALARS.items()}
    return [dict(zip(axes, values, strict=False), **scalars) for values in itertools.product(*axes.values())]


def scaled_scenario(point: Mapping[str, Any]) -> Scenario:
    """The scenario of a grid point.

    ``vehicle_scale`` s multiplies the corner's masses, stiffnesses and dampings by s, which
    keeps every natural frequency and damping ratio; the tire's diameter and width scale
    by s^(1/3), as a tire's volume follows the load it carries.
    """
    s = float(point["vehicle_scale"])
    if not 0.05 <= s <= 20.0:
        raise ParameterError("vehicle_scale", s, "in [0.05, 20]")
    base = Scenario()
    corner = dataclasses.replace(base.corner, **{
        f.name: getattr(base.corner, f.name) * s for f in dataclasses.fields(base.corner)
        if "range" in f.metadata and f.name != "gravity"})  # the numbers; not g, not the contact model
    tire = dataclasses.replace(base.tire, diameter=base.tire.diameter * s ** (1 / 3),
                               width=base.tire.width * s ** (1 / 3))
    return dataclasses.replace(
        base, corner=corner, tire=tire, soil=soil_by_name(str(point["soil"])),
        suspension=dataclasses.replace(base.suspension, mode=SuspensionMode.parse(point["mode"])),
        terrain=TerrainParams(terrain_class=str(point["terrain_class"]), seed=int(point["seed"]),
                              length=max(2000.0, float(point["speed_kph"]) / 3.6 * float(point["duration_s"]) + 100.0)),
        speed=float(point["speed_kph"]) / 3.6, rate_hz=float(point["rate_hz"]))


def evaluate(point: Mapping[str, Any]) -> dict[str, Any]:
    """Simulate one grid point and return its row of reference values (deterministic in the point)."""
    scenario = scaled_scenario(point)
    run = drive(scenario, float(point["duration_s"]))
    traj = run.trajectory
    noise = float(point["noise_mm"]) / 1e3
    sensor = TravelSensor(SensorParams(noise_std=noise, seed=int(point["seed"]) + 1))
    estimator = EstimatorParams(name=str(point["estimator"]), noise_std=max(noise, 1e-8))
    observer = ObserverPipeline(scenario.corner, scenario.suspension.mode, estimator, scenario.rate_hz,
                                InputLimits(), "fl_suspension")
    stamps = grid_stamps(traj.travel.size, scenario.rate_hz)
    passive = scenario.suspension.mode is SuspensionMode.PASSIVE  # a passive corner sends no F_sd, as live
    estimates = observer.run(stamps, sensor.measure(traj.travel), None if passive else traj.damper_force)
    published = estimates.published
    r_z, truth = estimates.r_z[published], traj.normal_reaction[published]
    table = BoundaryTable(scenario.corner, scenario.tire, scenario.soil, scenario.traction)
    w_s: float | None
    r_min: float | None
    try:
        w_s, r_min = table.static_boundaries(static_peak_friction(scenario))
    except SinkageError:  # buried at its static load (deep snow): no static boundary exists
        w_s = r_min = None
    # mu_px as the monitor would have it: the value under the tire from each sample on.
    margins = MonitorPipeline(scenario, AlarmParams(), scenario.rate_hz).run(stamps[published], r_z, stamps,
                                                                           run.peak_friction)
    dt = 1.0 / scenario.rate_hz
    peak = dominant_peaks(r_z, scenario.rate_hz, count=1, resolution_hz=max(0.05, 1.0 / (r_z.size * dt)))[0]
    row: dict[str, Any] = dict(point)
    row.update({
        "static_reaction_n": static_normal_reaction(scenario.corner),
        "static_bearing_capacity_n": w_s, "static_minimum_reaction_n": r_min,
        **{f"r_z_p{q}_n": float(np.quantile(r_z, q / 100)) for q in (1, 5, 50, 95, 99)},
        "r_z_min_n": float(r_z.min()), "r_z_max_n": float(r_z.max()),
        "dominant_frequency_hz": peak.frequency, "dominant_amplitude_n": peak.amplitude,
        "observer_rms_error_n": float(np.sqrt(np.mean((r_z - truth) ** 2))),
    })
    for name in ("bearing", "traction", "steering"):
        ex = excursions(margins[f"{name}_margin"], dt)
        row[f"{name}_exceedance_fraction"] = ex.time / (r_z.size * dt)
        row[f"{name}_exceedance_count"] = ex.count
    if not all(math.isfinite(v) for v in row.values() if isinstance(v, float)):
        raise ParameterError("grid point", dict(point), "a point whose results are finite")
    return row
