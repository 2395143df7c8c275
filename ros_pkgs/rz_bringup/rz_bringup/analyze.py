"""``rz analyze``: rerun the observer and the monitor over a recorded drive, offline, with any parameters.

The live nodes' own pipelines run over the bag: :class:`~rz_model.pipelines.observer_pipeline.ObserverPipeline`
takes every travel message as the observer node does (the same input checks, restarts and
plausibility check, so a NaN, a dropout or a malformed message is refused or restarts the
estimate exactly as live) and :class:`~rz_model.pipelines.monitor_pipeline.MonitorPipeline` reads its
output against the boundaries.  A bag can so be re-read as if it had been driven on another
soil or with another estimator.

Any rosbag2 bag can be read (:mod:`rz_bag.reader`: MCAP or sqlite3), and its topics need not
carry the graph's names: a :class:`~rz_bringup.topic_selection.TopicSelection` says which topic
plays which role (travel, ground truth, friction), for which corner, and which JointState entry
holds the travel.

The parameters are the bag's scenario (:func:`rz_bag.scenario.bag_scenario`: ``params.yaml``
in the directory, else the copy in the MCAP), then ``--params`` over it. A bag without a
scenario is refused unless ``--params`` or ``assume_defaults`` says what to analyse it with:
the defaults are another drive (passive, not the active one recorded, say), not a guess.
"""

from __future__ import annotations

import itertools
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from rz_bag.columns import Columns, JointStates, Undecodable, read_columns, read_drive, read_joint_states
from rz_bag.errors import BagReadError
from rz_bag.reader import BagContents, DamagedChunk, open_bag
from rz_bag.scenario import bag_scenario
from rz_bag.series import load_series
from rz_bag.storage import summaries_read_once
from rz_bringup.topic_selection import CORNER, ROLES, TopicSelection, chosen_topics
from rz_cdr.codec import CdrError, decode_joint_state
from rz_model.config import build_group, corner_values, load_parameters, parse_parameters, scenario_from_parameters
from rz_model.estimation.fusion import FusionParams
from rz_model.estimation.identification import IdentificationParams
from rz_model.estimation.input_guard import InputLimits
from rz_model.estimation.observer import EstimatorParams
from rz_model.levels import Level
from rz_model.monitoring.alarms import BOUNDARIES, AlarmParams
from rz_model.physics.coupling import static_normal_reaction
from rz_model.physics.scenario import Scenario
from rz_model.pipelines.monitor_pipeline import MonitorPipeline
from rz_model.pipelines.observer_pipeline import Estimates, ObserverPipeline
from rz_model.reference.metrics import detection_quality, excursions
from rz_model.reference.reference_db import reference_warn_fractions
from rz_model.reference.spectrum import dominant_peaks

_NAMES_FROM = 100  # a vehicle bag's joint names come from the first of its first messages that decodes

__all__ = ["analysis_values", "analyze_bag", "observer_output", "observer_sigma_output", "print_summary", "write_json"]


def analysis_values(contents: BagContents, params: Path | None, soil: str | None, estimator: str | None,
                    assume_defaults: bool = False, corner: str | None = None) -> tuple[dict[str, Any], str]:
    """The parameter values ``rz analyze`` reruns a bag (or one ``corner`` of it) with, and where they came from.

    The bag's scenario (``params.yaml`` in the directory, else the copy in the MCAP), then
    ``params`` over it; ``soil`` replaces the soil whole (its other ``soil.*`` values are
    dropped), ``estimator`` the estimator's name. With ``corner``, each file's ``/<corner>/**``
    section (``rz vehicle``'s per-corner values) applies over its ``/**``.

    Raises:
        BagReadError: The bag has no scenario and neither ``params`` nor ``assume_defaults`` is given.
    """
    recorded = bag_scenario(contents)
    values: dict[str, Any] = {}
    if recorded is not None:
        values = parse_parameters(recorded.text, str(recorded.source), corner=corner)
        source = (f"params.yaml from the MCAP {recorded.source} (the bag directory has none)" if recorded.embedded
                  else f"params.yaml in {contents.directory}")
        source += f", recorded by {recorded.code_version}" if recorded.code_version else ""
    elif params is not None:
        source = f"{params} only: the bag has no scenario"
    elif assume_defaults:
        source = "the defaults (--assume-defaults): the bag has no scenario"
    else:
        raise BagReadError(f"bag {contents.directory} has no scenario (params.yaml in the directory or in the MCAP); "
                           "`--params FILE` or `--assume-defaults` analyses it anyway")
    if params is not None:
        values.update(load_parameters(params, corner=corner))
        source += f", then {params}" if recorded is not None else ""
    if soil:
        values["soil.name"] = soil
        for key in [k for k in values if k.startswith("soil.") and k != "soil.name"]:
            del values[key]  # the new soil comes whole
    if estimator:
        values["estimator.name"] = estimator
    return values, source


def _accel_at(imu: Columns, stamps_ns: np.ndarray) -> np.ndarray:
    """The accelerometer's f_z at each travel stamp (the sample of the same stamp, as the live pairing takes it)."""
    out = np.full(stamps_ns.size, np.nan)
    if imu.count == 0:
        return out
    order = np.argsort(imu.stamps_ns, kind="stable")
    at = imu.stamps_ns[order]
    i = np.minimum(np.searchsorted(at, stamps_ns), at.size - 1)
    found = at[i] == stamps_ns
    out[found] = imu.fields["accel_z"][order][i[found]]
    return out


#: The travel input status's static-load values (rz_model.pipelines.observer_pipeline), printed on a line of their own.
_STATIC_KEYS = ("static load [N]", "static load 1-sigma [N]", "payload [kg]", "static load converged")


def _observe(blocks: list[JointStates | Undecodable], joint: str, values: dict[str, Any], scenario: Scenario,
             estimator: EstimatorParams, imu: Columns | None = None,
             body_imu: Columns | None = None) -> tuple[np.ndarray, Estimates, dict[str, float | int], dict[str, Any]]:
    """Every message of a travel topic (:func:`~rz_bag.columns.read_joint_states`) through the observer's
    pipeline, as the live node takes them; with ``fusion.enabled``, paired with the ``imu`` samples by stamp,
    with ``identification.enabled`` with the ``body_imu`` samples.

    Returns:
        (each message's stamp [ns], -1 for one that does not decode; what was published for
        each; the input's counts, as the node's status lists them; the suspension identification's
        values at the end, as its status lists them, empty without identification).
    """
    fusion = build_group(FusionParams, "fusion", values) if values.get("fusion.enabled") is True else None
    identification = (build_group(IdentificationParams, "identification", values)
                      if values.get("identification.enabled") is True else None)
    pipeline = ObserverPipeline(scenario.corner, scenario.suspension.mode, estimator, scenario.rate_hz,
                                build_group(InputLimits, "input", values), joint, fusion, identification)
    stamps: list[np.ndarray] = []
    parts: list[Estimates] = []
    for block in blocks:
        if isinstance(block, Undecodable):
            pipeline.malformed(block.reason, 0.0)
            stamps.append(np.full(1, -1, dtype=np.int64))
            parts.append(Estimates(np.zeros(1, dtype=bool), np.full(1, np.nan)))
        else:
            at = block.sec * 1_000_000_000 + block.nanosec
            stamps.append(at)
            accel = _accel_at(imu, at) if fusion is not None and imu is not None else None
            body = _accel_at(body_imu, at) if identification is not None and body_imu is not None else None
            parts.append(pipeline.run_block(*block, accel=accel, body_accel=body))
    counts = pipeline.status(0.0)[2]
    identified = {k: (v if np.isfinite(v) else None)  # a 1-sigma before the first solve is inf: JSON has no inf
                  for k, v in (pipeline.identification_status(0.0)[2] if identification is not None else {}).items()}
    return ((np.concatenate(stamps) if stamps else np.zeros(0, dtype=np.int64)), Estimates.concatenate(parts), counts,
            identified)


def observer_output(bag: Path, corner: str = "fl", params: Path | None = None, soil: str | None = None,
                    estimator: str | None = None, *, assume_defaults: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(stamps [ns], R_z [N]) of what the live observer of ``corner`` publishes for the bag's travel."""
    stamps, estimates = _observed(bag, corner, params, soil, estimator, assume_defaults)
    return stamps[estimates.published], estimates.r_z[estimates.published]


def observer_sigma_output(bag: Path, corner: str = "fl", params: Path | None = None, soil: str | None = None,
                          estimator: str | None = None, *,
                          assume_defaults: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(stamps [ns], 1-sigma [N]) of what the live observer of ``corner`` publishes on ``normal_reaction_sigma``."""
    stamps, estimates = _observed(bag, corner, params, soil, estimator, assume_defaults)
    sigma = estimates.sigmas
    keep = estimates.published & np.isfinite(sigma)
    return stamps[keep], sigma[keep]


def _observed(bag: Path, corner: str, params: Path | None, soil: str | None, estimator: str | None,
              assume_defaults: bool) -> tuple[np.ndarray, Estimates]:
    """What ``corner``'s observer publishes for the bag: from its own travel topic, or a vehicle bag's joint."""
    with summaries_read_once():
        return _observed_once(bag, corner, params, soil, estimator, assume_defaults)


def _observed_once(bag: Path, corner: str, params: Path | None, soil: str | None, estimator: str | None,
                   assume_defaults: bool) -> tuple[np.ndarray, Estimates]:
    contents = open_bag(bag)
    values, _ = analysis_values(contents, params, soil, estimator, assume_defaults)
    travel = f"/{corner}/suspension/travel"
    joint = str(values.get("joint_name") or f"{corner}_suspension")
    if travel not in {t.name for t in contents.info.topics}:
        of_vehicle, _ = analysis_values(contents, params, soil, estimator, assume_defaults, corner="vehicle")
        vehicle = _vehicle_streams(contents, of_vehicle)
        if vehicle is not None and corner in vehicle[1]:
            (travel, joints), options = vehicle, (params, soil, estimator, assume_defaults)
            joint, values = joints[corner], _vehicle_corner_values(contents, options, of_vehicle, corner)
    imu_topic = ROLES["imu"][0].replace(CORNER, corner)
    imu = read_columns(contents, [imu_topic]).get(imu_topic) if values.get("fusion.enabled") is True else None
    body_topic = ROLES["body_imu"][0].replace(CORNER, corner)
    body = (read_columns(contents, [body_topic]).get(body_topic) if values.get("identification.enabled") is True
            else None)
    stamps, estimates, _, _ = _observe(read_joint_states(contents, travel), joint, values,
                                       scenario_from_parameters(values),
                                       build_group(EstimatorParams, "estimator", values), imu, body)
    return stamps, estimates


def _corner(corner: str, travel: list[JointStates | Undecodable], joint: str, cols: dict[str, Columns],
            values: dict[str, Any], scenario: Scenario, estimator: EstimatorParams) -> dict[str, Any]:
    all_stamps, estimates, counts, identified = _observe(travel, joint, values, scenario, estimator,
                                                         cols.get(ROLES["imu"][0].replace(CORNER, corner)),
                                                         cols.get(ROLES["body_imu"][0].replace(CORNER, corner)))
    stamps, r_z = all_stamps[estimates.published], estimates.r_z[estimates.published]
    sigma = estimates.sigmas[estimates.published]  # what the live observer publishes beside each R_z
    out: dict[str, Any] = {"samples": int(all_stamps.size), "estimated": int(r_z.size), "input": counts}
    if identified:
        out["identification"] = identified
    if not r_z.size:
        return out
    truth = cols.get(f"/{corner}/ground_truth/normal_reaction")
    friction = cols.get(f"/{corner}/peak_friction")
    f_stamps, f_min = (friction.stamps_ns, friction.fields["x"]) if friction is not None else (None, None)
    if values.get("reference_db"):  # the WARN margins the live monitor takes from the database
        values = {**values, **reference_warn_fractions(str(values["reference_db"]), scenario)}
    alarm = build_group(AlarmParams, "alarm", values)

    def monitor(at: np.ndarray, reaction: np.ndarray, sigmas: np.ndarray | None = None) -> dict[str, np.ndarray]:
        # A bulk run publishes no windows, so their rate plays no part: one per sample is always valid.
        return MonitorPipeline(scenario, alarm, scenario.rate_hz, float(values.get("peak_friction_default", 0.0))
                               ).run(at, reaction, f_stamps, f_min, sigmas)

    r_zs = static_normal_reaction(scenario.corner)
    dt = 1.0 / scenario.rate_hz
    run = monitor(stamps, r_z, sigma)
    out.update({
        "r_z": {"mean_n": float(r_z.mean()), "std_n": float(r_z.std()), "min_n": float(r_z.min()),
                "max_n": float(r_z.max()), "p1_n": float(np.quantile(r_z, 0.01)),
                "p99_n": float(np.quantile(r_z, 0.99))},
        "excursions": {b: excursions(run[f"{b}_margin"], dt).as_dict() for b in BOUNDARIES},
        "alarm_samples": {b: {Level(v).name: int(np.sum(run[f"{b}_level"] == v)) for v in range(3)}
                          for b in BOUNDARIES},
        "dominant": [{"frequency_hz": p.frequency, "amplitude_n": p.amplitude}
                     for p in dominant_peaks(r_z, scenario.rate_hz, count=3,
                                             resolution_hz=max(0.05, 1.0 / (r_z.size * dt)))],
    })
    if truth is not None and truth.count:
        _, i, j = np.intersect1d(stamps, truth.stamps_ns, return_indices=True)
        err = r_z[i] - truth.fields["force_z"][j]
        out["error"] = {"rms_n": float(np.sqrt(np.mean(err**2))), "peak_n": float(np.max(np.abs(err))),
                        "rms_percent": float(100 * np.sqrt(np.mean(err**2)) / r_zs),
                        "peak_percent": float(100 * np.max(np.abs(err)) / r_zs)}
        true_run = monitor(stamps[i], truth.fields["force_z"][j])
        out["detection"] = {b: detection_quality(true_run[f"{b}_margin"], run[f"{b}_level"][i] == Level.ERROR,
                                                 dt).as_dict() for b in BOUNDARIES}
    return out


def analyze_bag(bag: Path, params: Path | None = None, soil: str | None = None,
                estimator: str | None = None, topics: TopicSelection | None = None, *,
                assume_defaults: bool = False) -> dict[str, Any]:
    """The analysis of a bag as a JSON-ready dict.

    Raises:
        BagReadError: The bag cannot be read, the selected topics are missing or of the wrong
            type, or the bag has no scenario and neither ``params`` nor ``assume_defaults`` is given.
    """
    with summaries_read_once():  # the bag is opened once per stream and corner: its summaries are read once
        return _analyze_bag(bag, params, soil, estimator, topics, assume_defaults)


def _analyze_bag(bag: Path, params: Path | None, soil: str | None, estimator: str | None,
                 topics: TopicSelection | None, assume_defaults: bool) -> dict[str, Any]:
    selection = topics or TopicSelection()
    contents = open_bag(bag)
    values, source = analysis_values(contents, params, soil, estimator, assume_defaults)
    scenario = scenario_from_parameters(values)
    estimator_params = build_group(EstimatorParams, "estimator", values)
    chosen = chosen_topics(contents, selection)
    if not any("travel" in names for names in chosen.values()) and not selection.explicit():
        # rz graph or rz vehicle --streams vehicle: every corner in one message per stream, and in the
        # recorded /vehicle/** section (rz vehicle's) each corner's joint and own corner.*/suspension.* values.
        of_vehicle, _ = analysis_values(contents, params, soil, estimator, assume_defaults, corner="vehicle")
        vehicle = _vehicle_streams(contents, of_vehicle)
        if vehicle is not None:
            return _analyze_vehicle(bag, contents, vehicle, of_vehicle, values, source,
                                    (params, soil, estimator, assume_defaults))
    damaged: list[DamagedChunk] = []
    cols, travel = read_drive(  # one pass over the bag for every corner and role
        contents, {t for names in chosen.values() for role, t in names.items() if role != "travel"},
        [names["travel"] for names in chosen.values() if "travel" in names], damaged=damaged)
    # _corner reads each role under its graph name
    by_corner = {c: {ROLES[role][0].replace(CORNER, c): cols[t] for role, t in names.items() if t in cols}
                 for c, names in chosen.items()}
    corners = {}
    for c in (c for c in chosen if "travel" in chosen[c]):
        own, _ = analysis_values(contents, params, soil, estimator, assume_defaults, corner=c)  # its /<c>/** too
        # The joint as the live observer takes it: --joint, else the scenario's joint_name, else its default.
        corners[c] = _corner(c, travel[chosen[c]["travel"]],
                             selection.joint_of(c) or str(own.get("joint_name") or f"{c}_suspension"),
                             by_corner[c], own, scenario_from_parameters(own),
                             build_group(EstimatorParams, "estimator", own))
    unique = {(d.file, d.offset): d for d in damaged}.values()  # each read that crosses a chunk reports it
    return {
        "bag": str(bag),
        "scenario": {"mode": scenario.suspension.mode.value, "soil": scenario.soil.name,
                     "speed_kph": scenario.speed * 3.6, "rate_hz": scenario.rate_hz,
                     "estimator": estimator_params.name, "source": source},
        "read_with_rosbags": [str(f) for f in contents.files if f in contents.general],
        "truncations": [{"file": str(t.file), "offset": t.offset, "messages_recovered": t.messages_recovered,
                         "bytes_unread": t.bytes_unread, "reason": t.reason} for t in contents.truncations],
        "damaged_chunks": [{"file": str(d.file), "offset": d.offset, "length": d.length,
                            "message_start_ns": d.message_start_ns, "message_end_ns": d.message_end_ns,
                            "start_s": (d.message_start_ns - contents.info.starting_time_ns) / 1e9,
                            "end_s": (d.message_end_ns - contents.info.starting_time_ns) / 1e9,
                            "reason": d.reason} for d in sorted(unique, key=lambda d: (str(d.file), d.offset))],
        "topics": chosen,
        "corners": corners,
    }


def _vehicle_streams(contents: BagContents, of_vehicle: dict[str, Any]) -> tuple[str, dict[str, str]] | None:
    """A vehicle-stream bag's travel topic and each corner's joint in it, or None (not such a bag).

    The vehicle nodes' recorded ``travel_topic``, ``corners`` and ``joint_names`` where the bag's
    scenario has them (``rz vehicle --streams vehicle``), else ``/joint_states`` and every
    ``<corner>_suspension`` joint of its first message (``rz graph --streams vehicle``).
    """
    topic = str(of_vehicle.get("travel_topic") or "/joint_states")
    types = {t.name: t.type for t in contents.info.topics}
    if types.get(topic) != "sensor_msgs/msg/JointState":
        return None
    corners, joints = of_vehicle.get("corners"), of_vehicle.get("joint_names")
    if corners and joints and len(corners) == len(joints):
        return topic, {str(c): str(j) for c, j in zip(corners, joints, strict=True)}
    found: dict[str, str] = {}
    for message in itertools.islice(contents.messages([topic]), _NAMES_FROM):  # the first that decodes
        try:
            names = decode_joint_state(message.data)[2]
        except CdrError:
            continue
        found = {n.removesuffix("_suspension"): n for n in names if n.endswith("_suspension")}
        break
    return (topic, found) if found else None


def _analyze_vehicle(bag: Path, contents: BagContents, vehicle: tuple[str, dict[str, str]], of_vehicle: dict[str, Any],
                     values: dict[str, Any], source: str,
                     options: tuple[Path | None, str | None, str | None, bool]) -> dict[str, Any]:
    """:func:`analyze_bag` for a vehicle-stream bag: each corner's joint taken from the travel topic by name, with
    its own ``corner.*`` and ``suspension.*`` values as the vehicle observer took them; its ground truth and
    friction from the vehicle messages (:mod:`rz_bag.vehicle_split`); the same per-corner path."""
    scenario = scenario_from_parameters(values)
    topic, joints = vehicle
    travel = read_joint_states(contents, topic)
    series, _ = load_series(contents, [t for t in ("/vehicle/ground_truth/normal_reaction", "/vehicle/peak_friction")
                                       if t in {i.name for i in contents.info.topics}])
    fields = {"ground_truth/normal_reaction": ("force_z",), "peak_friction": ("x", "y", "z")}
    recorded = {i.name for i in contents.info.topics}
    accelerometers = read_columns(contents, [t for c in joints for role in ("imu", "body_imu")
                                             if (t := ROLES[role][0].replace(CORNER, c)) in recorded])
    out = {}
    for c, joint in joints.items():
        cols = {t: accelerometers[t] for role in ("imu", "body_imu")  # each corner's own, as the vehicle observer's
                if (t := ROLES[role][0].replace(CORNER, c)) in accelerometers}
        for name, columns in fields.items():
            found = series.get(f"/{c}/{name}")
            if found is not None:
                cols[f"/{c}/{name}"] = Columns(found.topic, found.type, found.stamps_ns,
                                               {n: found.values[:, i] for i, n in enumerate(columns)})
        own = _vehicle_corner_values(contents, options, of_vehicle, c)
        out[c] = _corner(c, travel, joint, cols, own, scenario_from_parameters(own),
                         build_group(EstimatorParams, "estimator", own))
    streams = {"travel": topic, "truth": "/vehicle/ground_truth/normal_reaction",
               "friction": "/vehicle/peak_friction"}
    return {
        "bag": str(bag),
        "scenario": {"mode": scenario.suspension.mode.value, "soil": scenario.soil.name,
                     "speed_kph": scenario.speed * 3.6, "rate_hz": scenario.rate_hz,
                     "estimator": build_group(EstimatorParams, "estimator", values).name, "source": source},
        "read_with_rosbags": [str(f) for f in contents.files if f in contents.general],
        "truncations": [{"file": str(t.file), "offset": t.offset, "messages_recovered": t.messages_recovered,
                         "bytes_unread": t.bytes_unread, "reason": t.reason} for t in contents.truncations],
        "damaged_chunks": [],
        "topics": {c: dict(streams) for c in joints},
        "corners": out,
    }


def _vehicle_corner_values(contents: BagContents, options: tuple[Path | None, str | None, str | None, bool],
                           of_vehicle: dict[str, Any], corner: str) -> dict[str, Any]:
    """A corner's values as the vehicle observer took them: its own section, under the vehicle nodes' (``/vehicle/**``:
    ``fusion.*``, ``identification.*``, ... and its ``<corner>.*``)."""
    own, _ = analysis_values(contents, *options, corner=corner)
    return corner_values({**own, **of_vehicle}, corner)


def print_summary(result: dict[str, Any], out: Any = None) -> None:
    """A short human-readable summary of :func:`analyze_bag`'s result."""
    out = sys.stdout if out is None else out  # at call time, so that a redirected stdout is used
    s = result["scenario"]
    print(f"{result['bag']}: {s['mode']}, {s['soil']}, {s['speed_kph']:.0f} km/h, estimator {s['estimator']}", file=out)
    print(f"  scenario: {s['source']}", file=out)
    for file in result.get("read_with_rosbags", []):
        print(f"  read with rosbags (not written by rz_bag): {file}", file=out)
    for t in result["truncations"]:
        print(f"  truncated: {t['file']} at byte {t['offset']} ({t['bytes_unread']} bytes unread); "
              f"{t['messages_recovered']} messages recovered; {t['reason']}", file=out)
    for d in result.get("damaged_chunks", []):
        print(f"  damaged chunk skipped: {d['file']} at byte {d['offset']} ({d['length']} bytes, "
              f"{d['start_s']:.3f}-{d['end_s']:.3f} s into the bag); {d['reason']}", file=out)
    for corner, c in result["corners"].items():
        refused = {k: v for k, v in c["input"].items() if v and k not in ("accepted", "published", *_STATIC_KEYS)}
        if "r_z" not in c:
            print(f"  {corner}: 0/{c['samples']} samples estimated; input: {refused}", file=out)
            continue
        r = c["r_z"]
        print(f"  {corner}: {c['estimated']}/{c['samples']} samples; R_z mean {r['mean_n']:.0f} N, "
              f"std {r['std_n']:.0f}, "
              f"min {r['min_n']:.0f}, max {r['max_n']:.0f}", file=out)
        if refused:
            print("      input: " + ", ".join(f"{k} {v}" for k, v in refused.items()), file=out)
        if "static load [N]" in c["input"]:
            i = c["input"]
            print(f"      static load: {i['static load [N]']:.0f} N +- {i['static load 1-sigma [N]']:.1f} (1-sigma), "
                  f"payload {i['payload [kg]']:+.1f} kg, {'converged' if i['static load converged'] else 'converging'}",
                  file=out)
        if "identification" in c:
            i = c["identification"]
            names = [k for k in i if f"{k} 1-sigma" in i]
            sigma = {k: "-" if i[f"{k} 1-sigma"] is None else f"{i[f'{k} 1-sigma']:.3g}" for k in names}
            print("      identified: " + ", ".join(f"{k} {i[k]:.6g} +- {sigma[k]}" for k in names)
                  + f" (1-sigma, SI); {i['samples learnt']} samples learnt, "
                  + ("converged, in use" if i["converged"] else "not converged: the nominal suspension used"),
                  file=out)
        print("      beyond: "
              + ", ".join(f"{b} {e['time_s']:.3f} s in {e['count']}" for b, e in c["excursions"].items()),
              file=out)
        print("      peaks: "
              + ", ".join(f"{p['frequency_hz']:.2f} Hz {p['amplitude_n']:.0f} N" for p in c["dominant"]),
              file=out)
        if "error" in c:
            e = c["error"]
            print(f"      error vs truth: RMS {e['rms_n']:.1f} N ({e['rms_percent']:.2f} %), peak {e['peak_n']:.1f} N",
                  file=out)
            for b, d in c["detection"].items():
                if d["true_crossings"] or d["alarms"]:
                    delay = "-" if d["delay_median_s"] is None else f"{1e3 * d['delay_median_s']:.1f} ms"
                    print(f"      {b} alarms: recall {d['recall']:.2f}, precision {d['precision']:.2f}, "
                          f"median delay {delay}", file=out)


def write_json(result: dict[str, Any], path: Path) -> None:
    """Write the result as indented JSON."""
    path.write_text(json.dumps(result, indent=2))
