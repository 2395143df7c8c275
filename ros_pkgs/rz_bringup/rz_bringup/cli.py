"""The ``rz`` command."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from rz_bringup.blas import one_blas_thread

one_blas_thread()  # before numpy loads, here and in every node `rz graph` starts (rz_bringup.blas)

from rz_bag.errors import BagError  # noqa: E402
from rz_bridge.errors import BridgeError  # noqa: E402
from rz_bringup.topic_selection import topic_option  # noqa: E402
from rz_model.config import load_parameters, scenario_from_parameters  # noqa: E402
from rz_model.errors import ModelError  # noqa: E402

__all__ = ["main"]


def _demo(args: argparse.Namespace) -> int:
    from rz_bringup.demo import run_demo

    params = load_parameters(args.params) if args.params else {}
    overrides = dict(params)
    if args.soil:
        overrides["soil.name"] = args.soil
    if args.terrain_class:
        overrides["terrain.terrain_class"] = args.terrain_class
    if args.speed is not None:
        overrides["speed"] = args.speed / 3.6
    if args.seed is not None:
        overrides["terrain.seed"] = args.seed
    print(run_demo(scenario_from_parameters(overrides), args.duration))
    return 0


def _graph(args: argparse.Namespace) -> int:
    from pathlib import Path

    from rz_bringup.graph import GraphOptions, run_graph

    opts = GraphOptions(
        duration=args.duration, bag=Path(args.bag) if args.bag else None,
        corners=tuple(c.strip() for c in args.corners.split(",") if c.strip()), mode=args.mode, soil=args.soil,
        speed_kph=args.speed, terrain_class=args.terrain_class, noise_mm=args.noise_mm, seed=args.seed,
        params=Path(args.params) if args.params else None, real_time_factor=args.real_time_factor,
        max_bag_size=args.max_bag_size, max_bag_duration=args.max_bag_duration, foxglove=args.foxglove,
        quiet=args.quiet, domain_id=args.domain_id, layout=args.layout, lockstep=args.lockstep,
        streams=args.streams)
    return run_graph(opts)


def _vehicle(args: argparse.Namespace) -> int:
    from pathlib import Path

    from rz_bringup.vehicle import VehicleOptions, run_vehicle
    from rz_bringup.vehicle_params import corners_of

    opts = VehicleOptions(
        params=Path(args.params), corners=corners_of(args.corners), record=Path(args.record) if args.record else None,
        duration=args.duration, travel_topic=args.travel_topic, joint=args.joint, rate_hz=args.rate,
        max_bag_size=args.max_bag_size, max_bag_duration=args.max_bag_duration, quiet=args.quiet,
        domain_id=args.domain_id, streams=args.streams, layout=args.layout)
    return run_vehicle(opts)


def _check_params(args: argparse.Namespace) -> int:
    from pathlib import Path

    from rz_bringup.check_params import check_params
    from rz_bringup.vehicle_params import corners_of

    return check_params(Path(args.file), corners_of(args.corner, "--corner") if args.corner else None)


def _bridge(args: argparse.Namespace) -> int:
    from rz_bridge import bridge_node
    from rz_bridge.address import parse_address
    from rz_bringup.packages import param_yaml

    address = parse_address(args.address, "--address")
    ros_args = ["--ros-args", "-p", f"host:={param_yaml(address.host)}", "-p", f"port:={address.port}"]
    if args.topics:
        ros_args += ["-p", f"topics:={param_yaml(list(args.topics))}"]
    return bridge_node.main([sys.argv[0], *ros_args])


def _node(args: argparse.Namespace) -> int:
    import importlib

    from rz_bringup.packages import EXECUTABLES

    modules = {exe: module for (_, exe), module in EXECUTABLES.items()}
    if args.name not in modules:
        print(f"rz: error: unknown node {args.name!r}; one of {', '.join(sorted(modules))}", file=sys.stderr)
        return 2
    main_function = importlib.import_module(modules[args.name]).main
    return int(main_function([sys.argv[0], *args.ros_args]) or 0)


def _analyze(args: argparse.Namespace) -> int:
    from pathlib import Path

    from rz_bringup.analyze import analyze_bag, print_summary, write_json
    from rz_bringup.topic_selection import TopicSelection

    topics = TopicSelection(dict(args.topic), args.corner, args.joint)
    result = analyze_bag(Path(args.bag), params=Path(args.params) if args.params else None, soil=args.soil,
                         estimator=args.estimator, topics=topics, assume_defaults=args.assume_defaults)
    print_summary(result)
    if args.json:
        write_json(result, Path(args.json))
    return 0


def _sweep(args: argparse.Namespace) -> int:
    import os
    from pathlib import Path

    from rz_bringup.sweep import run_sweep

    workers = args.workers or os.cpu_count() or 1
    if args.scheduler:
        from distributed import Client  # a Dask cluster through its concurrent.futures executor

        with Client(args.scheduler) as client:
            workers = max(1, sum(client.nthreads().values()))
            added = run_sweep(Path(args.grid), Path(args.db), workers, limit=args.limit, filters=args.where,
                              executor=client.get_executor())
    else:
        added = run_sweep(Path(args.grid), Path(args.db), workers, limit=args.limit, filters=args.where)
    print(f"rz sweep: {added} rows added to {args.db}")
    return 0


def _db(args: argparse.Namespace) -> int:
    from pathlib import Path

    from rz_bringup.reference_plots import plot
    from rz_model.reference.reference_db import ReferenceDb, interpolate_limits, query

    if not Path(args.db).is_file():
        print(f"rz: error: no database at {args.db}", file=sys.stderr)
        return 2
    db = ReferenceDb(args.db, read_only=True)
    try:
        if args.db_command == "query":
            filters = {"soil": args.soil, "speed_kph": args.speed, "mode": args.mode,
                       "terrain_class": args.terrain_class, "vehicle_scale": args.vehicle_scale}
            rows = query(db, filters)
            columns = ["soil", "terrain_class", "speed_kph", "mode", "vehicle_scale", "seed", "r_z_p1_n",
                       "r_z_p99_n", "static_bearing_capacity_n", "bearing_exceedance_fraction",
                       "dominant_frequency_hz"]
            print(" ".join(f"{c:>14.14}" for c in columns))
            for row in rows:
                print(" ".join(f"{row[c]:>14.6g}" if isinstance(row[c], float) else f"{row[c]!s:>14.14}"
                               for c in columns))
            print(f"{len(rows)} rows")
        elif args.db_command == "limits":
            fixed = {"terrain_class": args.terrain_class, "vehicle_scale": args.vehicle_scale}
            limits = interpolate_limits(db, args.soil, args.speed, args.mode,
                                        {k: v for k, v in fixed.items() if v is not None})
            for key, value in limits.items():
                print(f"{key:<32}{value:.6g}")
        else:
            for path in plot(db, Path(args.out)):
                print(path)
    finally:
        db.close()
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``rz`` and its subcommands."""
    parser = argparse.ArgumentParser(prog="rz", description="Wheel normal reaction and its limits on soft soil.")
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="simulate the paper's corner in every suspension mode and print R_z vs limits")
    demo.add_argument("--duration", type=float, default=20.0, help="simulated seconds (default 20)")
    demo.add_argument("--params", help="ros__parameters YAML file")
    demo.add_argument("--soil", help="soil name from the library")
    demo.add_argument("--terrain-class", help="ISO 8608 class A..H")
    demo.add_argument("--speed", type=float, help="speed [km/h] (default 40)")
    demo.add_argument("--seed", type=int, help="terrain seed")
    demo.set_defaults(func=_demo)

    graph = sub.add_parser("graph", help="run corner_sim, observer, monitor, the recorder and, with 4 "
                           "corners, the load balance; summarise the bag")
    graph.add_argument("--duration", type=float, default=20.0, help="simulated seconds (default 20)")
    graph.add_argument("--bag", help="bag directory to create (default bags/rz_<UTC time>)")
    graph.add_argument("--corners", default="fl", help="comma-separated corners: fl,fr,rl,rr (default fl)")
    graph.add_argument("--mode", choices=["passive", "semi_active", "active"], help="suspension mode (default passive)")
    graph.add_argument("--soil", help="soil name from the library (default norfolk_sandy_loam)")
    graph.add_argument("--speed", type=float, help="speed [km/h] (default 40)")
    graph.add_argument("--terrain-class", help="ISO 8608 class A..H (default E)")
    graph.add_argument("--noise-mm", type=float, help="travel sensor noise sigma_L [mm] (default 0.05)")
    graph.add_argument("--seed", type=int, help="terrain seed (default 0)")
    graph.add_argument("--params", help="ros__parameters YAML applied before these options")
    graph.add_argument("--real-time-factor", type=float, default=1.0,
                       help="simulated seconds per wall second (default 1; >1 runs faster with /clock); with "
                       "--lockstep a cap, 0 = none")
    graph.add_argument("--lockstep", action="store_true",
                       help="the simulator publishes a sample only once every node has finished with the ones "
                       "before it: nothing is lost at any CPU speed, the drive runs as fast as the slowest node "
                       "(docs/commands.md \"Lockstep\")")
    graph.add_argument("--max-bag-size", "-b", type=int, default=0,
                       help="split the bag when a file reaches this many bytes (default 0: no splitting)")
    graph.add_argument("--max-bag-duration", "-d", type=float, default=0.0,
                       help="split the bag when a file spans more than this many seconds (default 0: no splitting)")
    graph.add_argument("--foxglove", metavar="[HOST:]PORT",
                       help="also serve the live graph to Foxglove on this address (default host 127.0.0.1; "
                       "the protocol has no authentication)")
    graph.add_argument("--layout", choices=["processes", "composed"], default="processes",
                       help="processes: one process per role (default); composed: every role in one process, "
                       "about half the CPU at 4 corners, at most one core (docs/topics.md \"Message budget\")")
    graph.add_argument("--streams", choices=["corner", "vehicle"], default="corner",
                       help="corner: each corner's topics in its namespace (default); vehicle: one message per "
                       "stream and sample for the whole vehicle (/joint_states, /vehicle/*), one process per "
                       "role for any number of corners (docs/topics.md \"Topics\")")
    graph.add_argument("--quiet", "-q", action="store_true",
                       help="no live status line (by default one line a second on a terminal, every 10 s otherwise)")
    graph.add_argument("--domain-id", type=int, metavar="N",
                       help="ROS_DOMAIN_ID of every node, 0..232 (default: the environment's, else 0); discovery "
                       "stays on this computer unless ROS_AUTOMATIC_DISCOVERY_RANGE is set")
    graph.set_defaults(func=_graph)

    vehicle = sub.add_parser("vehicle", help="run observer, monitor and (--record) the recorder on a real vehicle's "
                             "own travel sensors; no simulator")
    vehicle.add_argument("--params", required=True, help="the vehicle's ros__parameters YAML: a /** section and "
                         "optional /<corner>/** sections (template: config/vehicle_template.yaml)")
    vehicle.add_argument("--corners", default="fl,fr,rl,rr", help="comma-separated corners (default fl,fr,rl,rr)")
    vehicle.add_argument("--record", metavar="DIR", help="record into this new bag directory (default: no recording)")
    vehicle.add_argument("--duration", type=float, default=0.0,
                         help="stop after this many wall seconds (default 0: run until Ctrl-C)")
    vehicle.add_argument("--travel-topic", metavar="TOPIC", help="the driver's JointState topic, {corner} for the "
                         "corner, e.g. '/driver/{corner}/travel' (default: the file's travel_topic, else "
                         "/<corner>/suspension/travel)")
    vehicle.add_argument("--joint", metavar="NAME", help="JointState entry holding the travel, {corner} allowed "
                         "(default: the file's joint_name, else <corner>_suspension)")
    vehicle.add_argument("--rate", type=float, metavar="HZ",
                         help="the driver's sample rate [Hz] (default: the file's rate_hz, else 1000)")
    vehicle.add_argument("--max-bag-size", "-b", type=int, default=0,
                         help="split the bag when a file reaches this many bytes (default 0: no size limit)")
    vehicle.add_argument("--max-bag-duration", "-d", type=float, default=600.0,
                         help="split the bag when a file spans more than this many seconds (default 600; "
                         "0: no splitting)")
    vehicle.add_argument("--streams", choices=["corner", "vehicle"], default="corner",
                         help="corner: an observer and monitor per corner on each corner's travel topic (default); "
                         "vehicle: the vehicle observer and monitor on one JointState carrying every corner's joint "
                         "(--travel-topic, default /joint_states), one process each "
                         "(docs/vehicle.md \"On your vehicle\")")
    vehicle.add_argument("--layout", choices=["processes", "composed"], default="processes",
                         help="processes: one process per role (default); composed: the observer, the monitor and "
                         "the recorder in one process, R_z and the margins handed over in process "
                         "(docs/topics.md \"Message budget\")")
    vehicle.add_argument("--quiet", "-q", action="store_true",
                         help="no live status line (by default one line a second on a terminal, every 10 s otherwise)")
    vehicle.add_argument("--domain-id", type=int, metavar="N",
                         help="ROS_DOMAIN_ID of every node, 0..232 (default: the environment's, else 0); discovery "
                         "reaches the subnet (the vehicle's other computers) unless ROS_AUTOMATIC_DISCOVERY_RANGE "
                         "is set")
    vehicle.set_defaults(func=_vehicle)

    check = sub.add_parser("check-params", help="validate a vehicle's parameter file as the nodes do and print "
                           "R_z,s, W_s, R_z^min, the steering limit and the body and wheel-hop frequencies")
    check.add_argument("file", help="ros__parameters YAML (/** and /<corner>/** sections)")
    check.add_argument("--corner", help="check these corners, comma-separated (default: each corner the file "
                       "has a section for, else fl)")
    check.set_defaults(func=_check_params)

    bridge = sub.add_parser("bridge", help="serve a running graph's topics to Foxglove (WebSocket, as foxglove_bridge)")
    bridge.add_argument("--address", default="127.0.0.1:8765", metavar="[HOST:]PORT",
                        help="where to listen (default 127.0.0.1:8765; the protocol has no authentication)")
    bridge.add_argument("--topics", nargs="+", metavar="TOPIC", help="serve only these topics (default: every topic)")
    bridge.set_defaults(func=_bridge)

    analyze = sub.add_parser("analyze", help="rerun the observer and monitor over a bag, offline; print and write JSON")
    analyze.add_argument("bag", help="bag directory (or .mcap or .db3 file), MCAP or sqlite3")
    analyze.add_argument("--params", help="ros__parameters YAML applied over the bag's own params.yaml "
                         "(the whole scenario if the bag has none)")
    analyze.add_argument("--assume-defaults", action="store_true",
                         help="analyse a bag without a scenario (params.yaml) with the default parameters")
    analyze.add_argument("--soil", help="re-read the drive as if on this library soil")
    analyze.add_argument("--estimator", help="kalman, kalman_kinematic, super_twisting or finite_difference")
    analyze.add_argument("--corner", help="analyse only this corner (default: every corner with a travel topic; "
                         "fl when --topic travel= names one topic)")
    analyze.add_argument("--topic", action="append", default=[], type=topic_option, metavar="ROLE=TOPIC",
                         help="read ROLE (travel, truth or friction) from TOPIC instead of the graph's "
                         "/<corner>/suspension/travel, /<corner>/ground_truth/normal_reaction, "
                         "/<corner>/peak_friction; {corner} in TOPIC stands for the corner (repeatable)")
    analyze.add_argument("--joint", help="JointState entry holding the travel ({corner} allowed; "
                         "default: the scenario's joint_name, else <corner>_suspension, as the live observer)")
    analyze.add_argument("--json", help="write the full result here")
    analyze.set_defaults(func=_analyze)

    sweep = sub.add_parser("sweep", help="evaluate a grid of scenarios into the SQLite reference-value database")
    sweep.add_argument("grid", help="grid YAML: axes soil, terrain_class, speed_kph, mode, vehicle_scale, "
                       "estimator, noise_mm, seed; scalars duration_s, rate_hz")
    sweep.add_argument("--db", default="reference_values.sqlite",
                       help="database file (default reference_values.sqlite)")
    sweep.add_argument("--workers", type=int, default=0, help="local worker processes (default: all cores)")
    sweep.add_argument("--limit", type=int, help="run at most this many missing points")
    sweep.add_argument("--where", action="append", default=[], help="key=value filter on grid points (repeatable)")
    sweep.add_argument("--scheduler", help="Dask scheduler address (tcp://host:port) to run the points on")
    sweep.set_defaults(func=_sweep)

    db = sub.add_parser("db", help="query, interpolate and plot the reference-value database")
    db_sub = db.add_subparsers(dest="db_command", required=True)
    for name, text in (("query", "print the matching rows"),
                       ("limits", "interpolate the reference values at a speed (linear between grid speeds)"),
                       ("plot", "exceedance against speed per soil, R_z quantiles against vehicle scale (PNG)")):
        cmd = db_sub.add_parser(name, help=text)
        cmd.add_argument("--db", default="reference_values.sqlite", help="database file")
        if name == "plot":
            cmd.add_argument("--out", default="reference_plots", help="output directory")
            continue
        cmd.add_argument("--soil", required=name == "limits")
        cmd.add_argument("--speed", type=float, required=name == "limits", help="[km/h]")
        cmd.add_argument("--mode", required=name == "limits")
        cmd.add_argument("--terrain-class")
        cmd.add_argument("--vehicle-scale", type=float)
    db.set_defaults(func=_db)

    from rz_bringup.bag_cli import add_bag_parser
    from rz_bringup.replay_cli import add_replay_parser
    from rz_bringup.report_cli import add_report_parser

    add_replay_parser(sub)
    add_report_parser(sub)
    add_bag_parser(sub)

    node = sub.add_parser("node", help="run one node: corner_sim, observer, monitor, load_balance, "
                          "vehicle_observer, vehicle_monitor, recorder or bridge")
    node.add_argument("name", help="node executable")
    node.add_argument("ros_args", nargs=argparse.REMAINDER, help="--ros-args ... as for ros2 run")
    node.set_defaults(func=_node)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``rz`` console script."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except (ModelError, BagError, BridgeError) as exc:
        print(f"rz: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
