"""The ``rz`` command."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from rz_model.config import load_parameters, scenario_from_parameters
from rz_model.errors import ModelError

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
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``rz`` console script."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except ModelError as exc:
        print(f"rz: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
