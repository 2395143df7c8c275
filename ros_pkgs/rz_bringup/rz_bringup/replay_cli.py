"""``rz replay BAG``: republish a bag with its recorded timing and QoS, like ``ros2 bag play``.

The player node (:mod:`rz_bag.player_node`) runs in this process; the options become its
parameters. Invalid options exit with status 2 (argparse), a bag that cannot be played
with status 1, a finished replay with 0.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from rclpy.parameter import Parameter

__all__ = ["add_replay_parser", "player_parameters", "replay"]


def add_replay_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> argparse.ArgumentParser:
    """Register ``replay`` on the ``rz`` subparsers; the handler is ``args.func``."""
    parser = subparsers.add_parser("replay", help="republish a bag with its recorded timing and QoS",
                                   description="Republish the recorded topics of a rosbag2 MCAP bag with their "
                                   "original timing and offered QoS, as raw CDR.")
    parser.add_argument("bag", metavar="BAG", help="bag directory or .mcap file")
    parser.add_argument("--rate", type=_positive, default=1.0, help="bag seconds per wall second (default 1)")
    parser.add_argument("--clock", action="store_true", help="publish the bag time on /clock (for use_sim_time)")
    parser.add_argument("--loop", action="store_true", help="repeat forever (until Ctrl-C)")
    parser.add_argument("--topics", nargs="+", metavar="T", default=[], help="play only these topics")
    parser.add_argument("--start-offset", type=_non_negative, default=0.0, metavar="S",
                        help="skip the first S bag seconds")
    parser.add_argument("--remap", nargs="+", type=_remap, default=[], metavar="FROM:=TO",
                        help="publish topic FROM as TO")
    parser.add_argument("--wait-for-subscribers", type=_count, default=0, metavar="N",
                        help="start once every reliable output topic has N subscribers, or after "
                        "--wait-timeout (default 0: start at once)")
    parser.add_argument("--wait-timeout", type=_non_negative, default=10.0, metavar="S",
                        help="longest wait for those subscribers [s] (default 10)")
    parser.set_defaults(func=replay)
    return parser


def player_parameters(args: argparse.Namespace) -> list[Parameter]:
    """The player node's parameters for parsed ``replay`` options."""
    from rclpy.parameter import Parameter

    params = [Parameter("bag", Parameter.Type.STRING, str(args.bag)),
              Parameter("rate", Parameter.Type.DOUBLE, float(args.rate)),
              Parameter("start_offset", Parameter.Type.DOUBLE, float(args.start_offset)),
              Parameter("loop", Parameter.Type.BOOL, bool(args.loop)),
              Parameter("clock", Parameter.Type.BOOL, bool(args.clock)),
              Parameter("wait_for_subscribers", Parameter.Type.INTEGER, int(args.wait_for_subscribers)),
              Parameter("wait_timeout", Parameter.Type.DOUBLE, float(args.wait_timeout))]
    if args.topics:
        params.append(Parameter("topics", Parameter.Type.STRING_ARRAY, list(args.topics)))
    if args.remap:
        params.append(Parameter("remaps", Parameter.Type.STRING_ARRAY, [f"{a}:={b}" for a, b in args.remap]))
    return params


def replay(args: argparse.Namespace) -> int:
    """Run the player in this process until the bag is played (or Ctrl-C); return the exit status."""
    from rz_bag.player_node import main

    return main([sys.argv[0]], overrides=player_parameters(args))


def _positive(text: str) -> float:
    value = _float(text)
    if not value > 0.0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return value


def _non_negative(text: str) -> float:
    value = _float(text)
    if value < 0.0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
    return value


def _float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text}")
    return value


def _count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text}")
    return value


def _remap(text: str) -> tuple[str, str]:
    from rz_bag.errors import BagError
    from rz_bag.playback import parse_remap

    try:
        return parse_remap(text)
    except BagError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
