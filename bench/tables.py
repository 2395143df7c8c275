"""The performance page's tables, rendered from ``bench/results/latest.json``: never pasted by hand.

``bench/run.py`` writes every figure of a run to ``bench/results/<UTC time>.json``. It then
folds the summary lines of the sections it ran into ``latest.json``, which is committed. Each
section there keeps the time, commit, command and machine of the run that measured it, so a run
of one section (``--sections rough``) replaces that section and keeps the others.

``docs/performance.md`` holds one generated block per section, between
``<!-- bench: SECTION -->`` and ``<!-- /bench -->``. This module rewrites those blocks, or checks
them: ``python -m bench.tables --check`` exits 1 and names the sections whose block differs from
the JSON, ``--write`` rewrites them. ``make bench`` writes them after its run.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
LATEST = ROOT / "bench" / "results" / "latest.json"
PAGE = ROOT / "docs" / "performance.md"
FORMAT = 1
BLOCK = re.compile(r"(<!-- bench: (?P<section>[a-z0-9_]+) -->\n)(?P<body>.*?)(<!-- /bench -->)", re.S)


def commit() -> str:
    """The short commit the run started at, with ``+dirty`` when the work tree had changes."""
    try:
        head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


def fold(result: dict[str, Any], previous: dict[str, Any] | None, revision: str) -> dict[str, Any]:
    """``latest.json``: the sections of ``result`` over those of ``previous`` that it did not run."""
    sections: dict[str, Any] = {}
    if previous is not None and previous.get("format") == FORMAT:
        sections.update(previous["sections"])
    for name, out in result["sections"].items():
        sections[name] = {
            "started_utc": result["started_utc"], "commit": revision, "command": result["command"],
            "quick": result["quick"], "machine": result["machine"], "wall_s": out.get("section_wall_s"),
            "lines": [line for line in result["summary"] if line["section"] == name],
        }
    return {"format": FORMAT, "sections": sections}


def number(x: float | None) -> str:
    """A figure as the tables show it: thousands grouped, three significant digits below 10, ``-`` for none."""
    if x is None:
        return "-"
    if abs(x) >= 1000:
        return f"{x:,.0f}"
    return f"{x:.3g}" if abs(x) < 10 else f"{x:.1f}"


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def render_section(entry: dict[str, Any]) -> str:
    """One section's block: where and when it ran, then its figures as a table."""
    m = entry["machine"]
    wall = "" if entry["wall_s"] is None else f", {entry['wall_s']:.0f} s"
    head = (f"Measured {entry['started_utc']} at commit `{entry['commit']}`{wall}"
            f"{' (quick)' if entry['quick'] else ''}: {m['cpus']} cores {m['machine']}, {m['python']}, "
            f"numpy {m['numpy']}, rclpy {m['rclpy']}, nice {m['niceness']}.")
    rows = ["| figure | value | unit | ratio | against | verdict |", "|---|---:|---|---:|---|---|"]
    rows += [f"| {_cell(line['figure'])} | {number(line['value'])} | {_cell(line['unit'])} | {number(line['ratio'])} "
             f"| {_cell(line['reference'])} | {line['verdict']} |" for line in entry["lines"]]
    return head + "\n\n" + "\n".join(rows) + "\n"


def render(page: str, latest: dict[str, Any]) -> tuple[str, list[str]]:
    """The page with every block rendered from ``latest``, and the sections the page has no figures for."""
    missing: list[str] = []

    def block(match: re.Match[str]) -> str:
        name = match.group("section")
        entry = latest["sections"].get(name)
        if entry is None:
            missing.append(name)
            body = "No run of this section is in `bench/results/latest.json` yet.\n"
        else:
            body = render_section(entry)
        return match.group(1) + body + match.group(4)

    return BLOCK.sub(block, page), missing


def stale_sections(page: str, latest: dict[str, Any]) -> list[str]:
    """The sections whose block on the page differs from what ``latest`` renders."""
    rendered, _ = render(page, latest)
    now = {m.group("section"): m.group("body") for m in BLOCK.finditer(page)}
    want = {m.group("section"): m.group("body") for m in BLOCK.finditer(rendered)}
    return sorted(name for name in want if now.get(name) != want[name])


def write_page(latest: dict[str, Any], page: Path = PAGE) -> list[str]:
    """Rewrite the page's blocks; return the sections that have no figures yet."""
    text, missing = render(page.read_text(encoding="utf-8"), latest)
    page.write_text(text, encoding="utf-8")
    return missing


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="render or check the performance page's tables")
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--check", action="store_true", help="exit 1 if a block differs from latest.json")
    mode.add_argument("--write", action="store_true", help="rewrite the blocks from latest.json")
    parser.add_argument("--latest", type=Path, default=LATEST)
    parser.add_argument("--page", type=Path, default=PAGE)
    args = parser.parse_args(argv)
    latest = json.loads(args.latest.read_text(encoding="utf-8"))
    if latest.get("format") != FORMAT:
        print(f"{args.latest}: not a latest.json of format {FORMAT} (bench/run.py writes it)", file=sys.stderr)
        return 1
    if args.write:
        missing = write_page(latest, args.page)
        print(f"wrote {args.page}" + (f"; no figures yet for {', '.join(missing)}" if missing else ""))
        return 0
    page = args.page.read_text(encoding="utf-8")
    stale = stale_sections(page, latest)
    blocks = [m.group("section") for m in BLOCK.finditer(page)]
    if not blocks:
        print(f"{args.page}: no generated block", file=sys.stderr)
        return 1
    if stale:
        print(f"{args.page}: {', '.join(stale)} differ from {args.latest}; run `python -m bench.tables --write`",
              file=sys.stderr)
        return 1
    print(f"{args.page}: {len(blocks)} sections agree with {args.latest}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
