"""``rz vehicle``: the observer, the monitor and the recorder on a real vehicle, fed by its own sensor driver.

No simulator: the observer of each corner subscribes to the driver's travel topic. The run's
parameter file (the user's ``/**`` and ``/<corner>/**`` sections, with the command-line options
written into each corner's section) goes to ``vehicle.launch.yaml``, and the nodes run on the
same process runner as ``rz graph``; with ``--layout composed`` every role runs in one process
(``vehicle_composed.launch.yaml``), its own data topics handed over in process. It runs until
SIGINT or SIGTERM (or ``--duration`` wall seconds), then stops every node the way ``ros2 launch``
does, which finalizes the bag.

Discovery (:mod:`rz_bringup.discovery`): a vehicle's computers often share one graph (the
driver on one, the observer on another), so unless ``ROS_AUTOMATIC_DISCOVERY_RANGE`` is set
the nodes run with ``SUBNET``, the ROS default; on one computer, set it to ``LOCALHOST``.
``--domain-id`` sets ``ROS_DOMAIN_ID``. The banner prints both. While it runs, the live status
line of ``rz graph`` (:mod:`rz_bringup.live_status`) shows samples, losses and alarm levels per
corner and the bag's size; ``--quiet`` turns it off.
"""

from __future__ import annotations

import json
import os
import sys
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from rz_bag.writer import MAX_BAG_SIZE, MIN_BAG_SIZE
from rz_bringup.discovery import discovery_environment
from rz_bringup.graph import load_balance_specs
from rz_bringup.launch_yaml import parse_launch
from rz_bringup.live_status import LiveStatus
from rz_bringup.packages import find_package_share
from rz_bringup.processes import ProcessGroup, failed_nodes, supervise
from rz_bringup.status_line import LEGEND
from rz_bringup.vehicle_params import (
    CORNERS,
    check_corner,
    corner_section,
    corner_values,
    placeholders,
    read_vehicle_file,
    travel_topic,
)
from rz_model.config import nest
from rz_model.errors import ParameterError
from rz_model.monitoring.load_balance import GEOMETRY, geometry_from_static
from rz_model.parameters.param_yaml import dump_parameter_yaml
from rz_model.physics.coupling import static_normal_reaction

__all__ = ["DEFAULT_RANGE", "DEFAULT_SPLIT_S", "VehicleOptions", "record_topics", "run_vehicle", "vehicle_section"]

DEFAULT_SPLIT_S = 600.0
"""A recording on the vehicle starts a new file every 10 minutes unless told otherwise."""
DEFAULT_RANGE = "SUBNET"
"""The vehicle's discovery range when the user has set none: a multi-computer vehicle's graph."""
_OUTPUTS = ("normal_reaction", "normal_reaction_sigma", "peak_friction", "margins", "limits")
_ACCELEROMETERS = ("unsprung/imu", "body/imu")  # recorded once the vehicle publishes them


@dataclass(frozen=True)
class VehicleOptions:
    """The command-line options of ``rz vehicle``."""

    params: Path
    corners: tuple[str, ...] = ("fl", "fr", "rl", "rr")
    record: Path | None = None
    duration: float = 0.0  # wall seconds; 0 = until SIGINT or SIGTERM
    travel_topic: str | None = None  # {corner} stands for the corner
    joint: str | None = None  # {corner} stands for the corner
    rate_hz: float | None = None
    max_bag_size: int = 0
    max_bag_duration: float = DEFAULT_SPLIT_S
    quiet: bool = False  # no live status line
    domain_id: int | None = None  # ROS_DOMAIN_ID of every node, or keep the environment's
    streams: str = "corner"  # "vehicle": every corner from one JointState, by the vehicle observer and monitor
    layout: str = "processes"  # "composed": every role in one process (vehicle_composed.launch.yaml)


def record_topics(corner_params: dict[str, dict[str, Any]]) -> list[str]:
    """What the recorder takes: each corner's travel (the driver's topic), R_z, mu_px, margins, limits, and its
    accelerometers where the vehicle publishes them (so that ``rz analyze`` fuses as live); /diagnostics."""
    topics = [travel_topic(values, c) for c, values in corner_params.items()]
    topics += [f"/{c}/{t}" for c in corner_params for t in (*_OUTPUTS, *_ACCELEROMETERS)]
    return [*topics, "/diagnostics"]


def _corner_parameters(opts: VehicleOptions) -> tuple[dict[str, dict[str, Any]], dict[str, Any]]:
    """Each corner's dotted parameters (the file's sections and the options), and the file's shared section."""
    sections = read_vehicle_file(opts.params)
    topics, joints = placeholders(opts.travel_topic, opts.corners), placeholders(opts.joint, opts.corners)
    out: dict[str, dict[str, Any]] = {}
    for corner in opts.corners:
        values = corner_values(sections, corner)
        if corner in topics:
            values["travel_topic"] = topics[corner]
        if corner in joints:
            values["joint_name"] = joints[corner]
        if opts.rate_hz is not None:
            values["rate_hz"] = float(opts.rate_hz)
        out[corner] = values
    return out, dict(sections.get("/**", {}))


def _check(opts: VehicleOptions) -> None:
    if not 0.0 <= opts.duration <= 1e9:
        raise ParameterError("--duration", opts.duration, "0 (until stopped) or (0, 1e9] s")
    if not (opts.max_bag_size == 0 or MIN_BAG_SIZE <= opts.max_bag_size <= MAX_BAG_SIZE):
        raise ParameterError("--max-bag-size", opts.max_bag_size, f"0 (no size limit) or in [{MIN_BAG_SIZE}, "
                             f"{MAX_BAG_SIZE}] bytes")
    if not 0.0 <= opts.max_bag_duration <= 1e9:
        raise ParameterError("--max-bag-duration", opts.max_bag_duration, "0 (no splitting) or (0, 1e9] s")
    if opts.record is not None and opts.record.exists():
        raise ParameterError("--record", str(opts.record), "a directory that does not exist yet")
    if opts.layout not in ("processes", "composed"):
        raise ParameterError("--layout", opts.layout, "processes or composed")


def _run_file(corner_params: dict[str, dict[str, Any]], shared: dict[str, Any]) -> str:
    """The run's parameter file: ``/**`` as the user wrote it, then each corner's full, checked section.

    The load balance (``/vehicle``) reads ``/**`` only; with four corners and none of its
    :data:`~rz_model.monitoring.load_balance.GEOMETRY` given, ``/**`` gets the split of the corners' own
    R_z,s, so that corners with masses of their own are not flagged for them.
    """
    scenarios = {corner: check_corner(values, corner) for corner, values in corner_params.items()}
    shared = dict(shared)
    if set(scenarios) == set(CORNERS) and not any(k in shared for k in GEOMETRY):
        corners = [scenarios[c].corner for c in CORNERS]
        shared.update(geometry_from_static([static_normal_reaction(c) for c in corners], corners[0].gravity))
    doc: dict[str, Any] = {"/**": {"ros__parameters": nest(shared)}}
    for corner, values in corner_params.items():
        own = {k: v for k, v in values.items() if k not in shared or shared[k] != v}
        if own:
            doc[corner_section(corner)] = {"ros__parameters": nest(own)}
    return dump_parameter_yaml(doc)


#: What a vehicle-stream run records besides the driver's JointState topic.
_VEHICLE_OUTPUTS = ("/vehicle/normal_reaction", "/vehicle/margins", "/vehicle/peak_friction", "/diagnostics")
_PER_CORNER_GROUPS = ("corner.", "suspension.")  # what a corner may set for itself with vehicle streams
_OWN_SETTINGS = ("joint_name", "travel_topic")


def vehicle_section(corner_params: dict[str, dict[str, Any]], shared: dict[str, Any]) -> tuple[str, dict[str, Any]]:
    """``--streams vehicle``: the driver's one JointState topic, and the ``/vehicle/**`` section of the vehicle nodes.

    Every corner reads the same topic (``travel_topic``, default ``/joint_states``); its joint
    (``joint_name``) goes into ``joint_names``; a ``corner.*`` or ``suspension.*`` value of its own
    becomes ``<corner>.<name>``. Anything else a corner sets for itself is refused: the vehicle
    nodes share it.
    """
    topics = {c: travel_topic(v, c) if "travel_topic" in v else "/joint_states" for c, v in corner_params.items()}
    if len(set(topics.values())) != 1:
        raise ParameterError("travel_topic", sorted(set(topics.values())), "one JointState topic for every corner "
                             "with --streams vehicle")
    section: dict[str, Any] = {"corners": list(corner_params), "travel_topic": next(iter(topics.values())),
                               "joint_names": [str(v.get("joint_name", f"{c}_suspension"))
                                               for c, v in corner_params.items()]}
    for corner, values in corner_params.items():
        for key, value in values.items():
            if key in _OWN_SETTINGS or (key in shared and shared[key] == value):
                continue
            if not key.startswith(_PER_CORNER_GROUPS):
                raise ParameterError(f"{corner_section(corner)}: {key}", value, "shared by every corner with "
                                     "--streams vehicle (in /**), or a corner.* or suspension.* value of its own")
            section[f"{corner}.{key}"] = value
    return section["travel_topic"], section


def run_vehicle(opts: VehicleOptions, out: Any = None) -> int:
    """Run the vehicle's nodes until SIGINT, SIGTERM or ``opts.duration``; 0 if every node ended cleanly."""
    out = sys.stdout if out is None else out  # at call time, so that a redirected stdout is used
    _check(opts)
    discovery = discovery_environment(os.environ, DEFAULT_RANGE, opts.domain_id)
    corner_params, shared = _corner_parameters(opts)
    text = _run_file(corner_params, shared)  # checks every corner before anything starts
    vehicle = opts.streams == "vehicle"
    if vehicle:  # the vehicle nodes read /** and their own /vehicle/** section
        if opts.rate_hz is not None:  # --rate: every corner's, so the vehicle nodes' shared one
            shared = {**shared, "rate_hz": float(opts.rate_hz)}
        joint_states, section = vehicle_section(corner_params, shared)
        text = dump_parameter_yaml({"/**": {"ros__parameters": nest(shared)},
                                    "/vehicle/**": {"ros__parameters": nest(section)}})
        corner_params = {c: {**v, "travel_topic": joint_states} for c, v in corner_params.items()}
    stamp = datetime.now(UTC).strftime("%Y_%m_%d-%H_%M_%S")
    work = (opts.record.parent / f".{opts.record.name}.run") if opts.record else Path(f".rz_vehicle_{stamp}.run")
    params_file = work / "params.yaml"
    try:
        work.mkdir(parents=True, exist_ok=True)
        params_file.write_text(text, encoding="utf-8")
    except OSError as err:
        raise ParameterError("--record", str(opts.record or work), f"a location where a directory can be written "
                             f"({work}: {err.strerror or err})") from err
    topics = ([joint_states, *_VEHICLE_OUTPUTS, *(f"/{c}/{t}" for c in corner_params for t in _ACCELEROMETERS)]
              if vehicle else record_topics(corner_params))
    arguments = {"params_file": str(params_file.resolve()), "corners": ",".join(opts.corners),
                 "record": "true" if opts.record else "false",
                 "record_topics": json.dumps(topics),
                 "max_bag_size": str(int(opts.max_bag_size)), "max_bag_duration": repr(float(opts.max_bag_duration))}
    if opts.record:
        arguments["bag"] = str(opts.record)
    if opts.layout == "composed":  # one process: the recorder is a role of it
        roles = "observer,monitor" + (",recorder" if opts.record else "")
        arguments = {**{k: v for k, v in arguments.items() if k != "record"}, "roles": roles,
                     "streams": opts.streams}
        launch = "vehicle_composed.launch.yaml"
    else:
        if vehicle:
            del arguments["corners"]
        launch = "vehicle_streams.launch.yaml" if vehicle else "vehicle.launch.yaml"
    specs = parse_launch(find_package_share("rz_bringup") / "launch" / launch, arguments, find_package_share)
    if not vehicle and set(opts.corners) == set(CORNERS):  # the load-balance check needs all four corners
        specs += load_balance_specs(params_file.resolve())
    # The listener joins the graph's domain first, so that it has met the nodes when they start.
    live = LiveStatus(opts.corners, out, discovery, duration=opts.duration or None, bag=opts.record,
                      quiet=opts.quiet)
    until = f"{opts.duration:g} s" if opts.duration else "until Ctrl-C"
    hosted = f"{len(specs)} nodes"
    if opts.layout == "composed":  # the one process, and the load-balance node's own with four corners
        hosted = f"1 process ({arguments['roles'].replace(',', ', ')})" + (
            f" and {len(specs) - 1} node{'s' if len(specs) > 2 else ''}" if len(specs) > 1 else "")
    print(f"rz vehicle: {hosted}, corners {','.join(opts.corners)}, {until}"
          f"{f' -> {opts.record}' if opts.record else ', not recording'}; logs in {work / 'logs'}", file=out)
    for corner, values in corner_params.items():
        print(f"  {corner}: travel {travel_topic(values, corner)} joint "
              f"{values.get('joint_name', f'{corner}_suspension')} at {float(values.get('rate_hz', 1000.0)):g} Hz",
              file=out)
    print(f"rz vehicle: {discovery.banner()}" + ("" if opts.quiet else f"; {LEGEND}"), file=out, flush=True)
    group = ProcessGroup(logs_dir=work / "logs", env={**os.environ, **discovery.environment})
    deadline = time.monotonic() + opts.duration if opts.duration else float("inf")

    def finished(status: dict[str, int | None]) -> bool:
        # An observer or monitor that ended by itself leaves nothing estimating.
        return time.monotonic() >= deadline or any(code is not None for name, code in status.items()
                                                   if not name.endswith("/recorder"))

    endings, _ = supervise(group, specs, finished, live.wait, live.close)
    failed = failed_nodes(endings)
    for name, ending in failed.items():
        print(f"rz vehicle: {name} exited with {ending.returncode}; log: {group.log_path(name)}", file=out)
    if opts.record:
        finalized = (opts.record / "metadata.yaml").is_file()
        files = sorted(p.name for p in opts.record.glob("*.mcap")) if opts.record.is_dir() else []
        state = "finalized" if finalized else f"NOT finalized; `rz bag repair {opts.record}` rewrites what was recorded"
        print(f"rz vehicle: bag {opts.record}: {len(files)} file(s), {state}", file=out)
        if not finalized:
            return 1
    return 1 if failed else 0
