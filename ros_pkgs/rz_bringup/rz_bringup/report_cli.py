"""``rz report``: its parser, and a handler that loads :mod:`rz_bringup.report` (the model, matplotlib) to run."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["add_report_parser"]


def _report(args: argparse.Namespace) -> int:
    from rz_bag.errors import BagError
    from rz_bringup.report import render_report

    try:
        paths = render_report(Path(args.bag), Path(args.out), args.corner)
    except BagError as exc:
        print(f"rz report: error: {exc}", file=sys.stderr)
        return 2
    for path in paths:
        print(path)
    return 0


def add_report_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> argparse.ArgumentParser:
    """Register ``report BAG --out DIR [--corner C]`` on the ``rz`` subparsers."""
    report = subparsers.add_parser("report", help="figures 5-13 of the paper and a summary page from a bag")
    report.add_argument("bag", help="bag directory written by rz graph (with params.yaml)")
    report.add_argument("--out", required=True, help="output directory for the PNGs and index.html")
    report.add_argument("--corner", help="corner to report (default fl, or the first in the bag)")
    report.set_defaults(func=_report)
    return report
