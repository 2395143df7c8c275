"""``rz graph``: start the node graph from the YAML launch file, record it, and summarise the drive."""

from __future__ import annotations

import json
import signal
import sys
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from types import FrameType
from typing import Any

from rz_bag.series import load_series
from rz_bag.writer import MAX_BAG_SIZE, MIN_BAG_SIZE
from rz_bridge.address import parse_address
from rz_bringup.launch_yaml import NodeSpec, parse_launch
from rz_bringup.packages import find_package_share
from rz_bringup.processes import ProcessGroup
from rz_bringup.summary import DriveSummary, summarise
from rz_model.config import load_parameters, scenario_from_parameters
from rz_model.errors import ParameterError
from rz_model.param_yaml import dump_parameter_yaml, load_parameter_yaml
from rz_model.scenario import Scenario

__all__ = ["CORNERS", "LAYOUTS", "GraphOptions", "corner_topics", "run_graph"]

CORNERS = ("fl", "fr", "rl", "rr")
LAYOUTS = {"processes": "graph.launch.yaml", "composed": "graph_composed.launch.yaml"}
"""``--layout``: one process per role, or every role in one process (README "Message budget")."""
_CORNER_TOPICS = ("suspension/travel", "ground_truth/normal_reaction", "ground_truth/state", "peak_friction",
                  "normal_reaction", "margins", "limits")
_STARTUP_ALLOWANCE = 30.0  # wall seconds for processes to start and discover each other
_DRAIN = 2.0  # wall seconds between the last sample and the shutdown


@dataclass(frozen=True)
class GraphOptions:
    """The command-line options of ``rz graph``."""

    duration: float = 20.0
    bag: Path | None = None
    corners: tuple[str, ...] = ("fl",)
    mode: str | None = None
    soil: str | None = None
    speed_kph: float | None = None
    terrain_class: str | None = None
    noise_mm: float | None = None
    seed: int | None = None
    params: Path | None = None
    real_time_factor: float = 1.0
    max_bag_size: int = 0
    max_bag_duration: float = 0.0
    foxglove: str | None = None  # [HOST:]PORT of the live Foxglove bridge, or no bridge
    layout: str = "processes"  # a key of LAYOUTS


def corner_topics(corners: tuple[str, ...]) -> list[str]:
    """Every topic the graph publishes for ``corners``, plus /diagnostics."""
    return [f"/{c}/{t}" for c in corners for t in _CORNER_TOPICS] + ["/diagnostics"]


def _user_parameters(path: Path) -> dict[str, Any]:
    """The ``/**`` section of the user's file; a node-specific section is refused rather than ignored."""
    doc = load_parameter_yaml(Path(path).read_text(encoding="utf-8"), str(path))
    others = [str(k) for k in (doc or {}) if str(k) not in ("/**", "**")]
    if others:
        raise ParameterError("--params", str(path), f"a file whose only section is /** (found {', '.join(others)})")
    return load_parameters(path)


def _parameters(opts: GraphOptions) -> dict[str, Any]:
    values: dict[str, Any] = _user_parameters(opts.params) if opts.params else {}
    noise = None if opts.noise_mm is None else opts.noise_mm / 1e3
    overrides = {
        "suspension.mode": opts.mode, "soil.name": opts.soil, "terrain.terrain_class": opts.terrain_class,
        "terrain.seed": opts.seed, "speed": None if opts.speed_kph is None else opts.speed_kph / 3.6,
        "sensor.noise_std": noise,
    }
    values.update({k: v for k, v in overrides.items() if v is not None})
    if "estimator.noise_std" not in values:
        # The observer assumes the sensor's noise: white noise plus quantisation (variance step^2 / 12).
        sigma = float(values.get("sensor.noise_std", 5e-5))
        step = float(values.get("sensor.resolution", 0.0))
        values["estimator.noise_std"] = max((sigma**2 + step**2 / 12.0) ** 0.5, 1e-8)
    values["duration"] = float(opts.duration)
    values["real_time_factor"] = float(opts.real_time_factor)
    if opts.real_time_factor != 1.0:  # off wall-clock time: every node follows the simulator's /clock
        values["publish_clock"] = True
        values["use_sim_time"] = True
    return values


def _nest(flat: dict[str, Any]) -> dict[str, Any]:
    tree: dict[str, Any] = {}
    for name, value in flat.items():
        node = tree
        *parents, leaf = name.split(".")
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = value
    return tree


def _check(opts: GraphOptions, values: dict[str, Any]) -> Scenario:
    bad = [c for c in opts.corners if c not in CORNERS]
    if bad or not opts.corners:
        raise ParameterError("--corners", ",".join(opts.corners), "a comma-separated subset of fl,fr,rl,rr")
    if not opts.duration > 0:
        raise ParameterError("--duration", opts.duration, "> 0 s")
    if not (opts.max_bag_size == 0 or MIN_BAG_SIZE <= opts.max_bag_size <= MAX_BAG_SIZE):
        raise ParameterError("--max-bag-size", opts.max_bag_size,
                             f"0 (no splitting) or [{MIN_BAG_SIZE}, {MAX_BAG_SIZE}] bytes")
    if opts.layout not in LAYOUTS:
        raise ParameterError("--layout", opts.layout, " or ".join(LAYOUTS))
    if not 0.0 <= opts.max_bag_duration <= 1e9:
        raise ParameterError("--max-bag-duration", opts.max_bag_duration, "0 (no splitting) or (0, 1e9] s")
    return scenario_from_parameters(values)


def run_graph(opts: GraphOptions, out: Any = sys.stdout) -> int:
    """Run the graph for ``opts.duration`` simulated seconds (or until SIGINT/SIGTERM) and print the summary."""
    values = _parameters(opts)
    scenario = _check(opts, values)
    bridge = parse_address(opts.foxglove) if opts.foxglove is not None else None
    stamp = datetime.now(UTC).strftime("%Y_%m_%d-%H_%M_%S")
    bag = Path(opts.bag) if opts.bag else Path("bags") / f"rz_{stamp}"
    if bag.exists():
        raise ParameterError("--bag", str(bag), "a directory that does not exist yet")
    work = bag.parent / f".{bag.name}.run"
    params_file = work / "params.yaml"
    try:
        work.mkdir(parents=True, exist_ok=True)
        params_file.write_text(dump_parameter_yaml({"/**": {"ros__parameters": _nest(values)}}), encoding="utf-8")
    except OSError as err:  # an unwritable bag location: say so before any node starts
        raise ParameterError("--bag", str(bag), f"a location where a directory can be written ({work}: "
                             f"{err.strerror or err})") from err
    arguments = {"bag": str(bag), "params_file": str(params_file.resolve()),
                 "record_topics": json.dumps(corner_topics(opts.corners))}
    arguments["corners"] = ",".join(opts.corners)
    arguments["max_bag_size"] = str(int(opts.max_bag_size))
    arguments["max_bag_duration"] = repr(float(opts.max_bag_duration))
    specs = parse_launch(find_package_share("rz_bringup") / "launch" / LAYOUTS[opts.layout], arguments,
                         find_package_share)
    if bridge is not None:  # a failed bridge stops only itself, as a failed recorder does
        specs.append(NodeSpec("rz_bridge", "bridge", "foxglove_bridge", output="screen",
                              params={"host": bridge.host, "port": bridge.port}))
    stop: dict[str, int | None] = {"signal": None}

    def request_stop(signum: int, frame: FrameType | None) -> None:
        stop["signal"] = signum

    previous = {s: signal.signal(s, request_stop) for s in (signal.SIGINT, signal.SIGTERM)}
    print(f"rz graph: {len(specs)} nodes, corners {','.join(opts.corners)}, {opts.duration:g} s -> {bag}", file=out)
    group = ProcessGroup(logs_dir=work / "logs")
    try:
        group.start(specs)
        sims = [n for n in group.names if n.endswith(("/corner_sim", "/composed"))]  # they end with the drive
        deadline = time.monotonic() + opts.duration / max(opts.real_time_factor, 1e-3) + _STARTUP_ALLOWANCE
        while stop["signal"] is None and time.monotonic() < deadline:
            status = group.poll()
            # A failed recorder stops only the recording: the nodes that raise alarms keep running.
            if any(code not in (None, 0) for name, code in status.items()
                   if not name.endswith(("/recorder", "/foxglove_bridge"))):
                break
            if all(status[n] is not None for n in sims):
                time.sleep(_DRAIN)  # let the observer, monitor and recorder work off their queues
                break
            time.sleep(0.1)
    finally:
        endings = group.shutdown()
        for s, handler in previous.items():
            signal.signal(s, handler)
    failed = {n: e for n, e in endings.items()
              if e.returncode not in (0, None) and (e.how == "exited" or n.endswith("/recorder"))}
    for name, ending in failed.items():
        print(f"rz graph: {name} exited with {ending.returncode}; log: {group.log_path(name)}", file=out)
        if name.endswith("/recorder"):
            print(f"rz graph: recorder failed: {_last_error(group.log_path(name))}", file=out)
    if not (bag / "metadata.yaml").is_file():
        repair = f"; `rz bag repair {bag}` rewrites what was recorded" if any(bag.glob("*.mcap")) else ""
        print(f"rz graph: no finalized bag at {bag}{repair}; logs in {work / 'logs'}", file=out)
        return 1
    series, events = load_series(bag)
    finished = stop["signal"] is None  # a stopped drive is short by design, not by loss
    expected = round(opts.duration * scenario.rate_hz) if finished else None
    summary = summarise(series, events, scenario, list(opts.corners), expected)
    _print(summary, bag, out)
    return 1 if failed else 0


def _last_error(log: Path | None) -> str:
    """The recorder's last error line, for the summary."""
    if log is None or not log.is_file():
        return "see its log"
    lines = [ln for ln in log.read_text(errors="replace").splitlines() if "ERROR" in ln or ln.startswith("error:")]
    return lines[-1].split("]: ", 1)[-1] if lines else "see its log"


def _print(summary: DriveSummary, bag: Path, out: Any) -> None:
    print(f"bag: {bag}", file=out)
    for line in summary.lines():
        print(line, file=out)
