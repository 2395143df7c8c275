"""``rz bag repair BAG [--output OUT]``: rewrite what survives of a damaged bag as a finalized one."""

from __future__ import annotations

import argparse
import sys
from typing import Any

__all__ = ["add_bag_parser", "bag_command"]


def add_bag_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> argparse.ArgumentParser:
    """Register ``bag`` (subcommand ``repair``) on the ``rz`` subparsers; the handler is ``args.func``."""
    parser = subparsers.add_parser("bag", help="bag maintenance: repair")
    commands = parser.add_subparsers(dest="bag_command", required=True)
    repair = commands.add_parser("repair", help="rewrite every complete chunk of a damaged bag as a new, "
                                 "finalized bag with a fresh metadata.yaml",
                                 description="Rewrite what survives of a bag (a killed recorder, a full disk) "
                                 "into a new bag directory.")
    repair.add_argument("bag", metavar="BAG", help="damaged bag directory or .mcap file")
    repair.add_argument("--output", "-o", metavar="OUT", help="new bag directory (default BAG_repaired)")
    parser.set_defaults(func=bag_command)
    return parser


def bag_command(args: argparse.Namespace, out: Any = None) -> int:
    """Run ``rz bag repair``; errors (rz_bag.errors.BagError) are reported by ``rz`` with status 2."""
    out = sys.stdout if out is None else out  # at call time, so that a redirected stdout is used
    from rz_bag.repair import repair_bag

    report = repair_bag(args.bag, args.output)
    for t in report.truncations:
        print(f"{t.file}: {t.reason} at byte {t.offset}; {t.messages_recovered} messages recovered, "
              f"{t.bytes_unread} bytes dropped", file=out)
    for d in report.damaged_chunks:
        print(f"{d.file}: damaged chunk at byte {d.offset} ({d.length} bytes) left out; {d.reason}", file=out)
    kept = "no scenario (params.yaml)" if report.scenario is None else f"scenario from {report.scenario}"
    print(f"rz bag repair: {report.messages} messages in {len(report.topics)} topics, {kept} -> {report.output}",
          file=out)
    return 0
