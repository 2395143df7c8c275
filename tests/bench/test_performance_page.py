"""The performance page's tables are rendered from ``bench/results/latest.json``, and agree with it."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.offline

ROOT = Path(__file__).resolve().parents[2]
TABLES = ROOT / "bench" / "tables.py"
LATEST = ROOT / "bench" / "results" / "latest.json"
PAGE = ROOT / "docs" / "performance.md"


def _tables(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(TABLES), *args], capture_output=True, text=True, check=False)


def test_the_committed_page_agrees_with_the_committed_json() -> None:
    done = _tables("--check")
    assert done.returncode == 0, done.stderr
    latest = json.loads(LATEST.read_text(encoding="utf-8"))
    for name, entry in latest["sections"].items():
        assert entry["machine"]["cpus"] and entry["commit"] and entry["lines"], name
        assert f"<!-- bench: {name} -->" in PAGE.read_text(encoding="utf-8")


def test_a_changed_figure_is_caught_and_named(tmp_path: Path) -> None:
    latest = json.loads(LATEST.read_text(encoding="utf-8"))
    name, entry = next(iter(latest["sections"].items()))
    entry["lines"][0]["value"] = 12345.0
    changed = tmp_path / "latest.json"
    changed.write_text(json.dumps(latest), encoding="utf-8")
    done = _tables("--check", "--latest", str(changed))
    assert done.returncode == 1 and name in done.stderr
    page = tmp_path / "performance.md"
    page.write_text(PAGE.read_text(encoding="utf-8"), encoding="utf-8")
    assert _tables("--write", "--latest", str(changed), "--page", str(page)).returncode == 0
    assert "| 12,345 |" in page.read_text(encoding="utf-8")
    assert _tables("--check", "--latest", str(changed), "--page", str(page)).returncode == 0


def test_a_run_of_some_sections_keeps_the_others(tmp_path: Path) -> None:
    spec = importlib.util.spec_from_file_location("bench_tables", TABLES)
    assert spec is not None and spec.loader is not None
    tables = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tables)
    previous = json.loads(LATEST.read_text(encoding="utf-8"))
    kept = sorted(previous["sections"])[1:]
    redone = sorted(previous["sections"])[0]
    line = {"section": redone, "figure": "x", "value": 1.0, "unit": "-", "reference": "", "ratio": None, "verdict": ""}
    result = {"started_utc": "t", "command": "c", "quick": False, "machine": previous["sections"][redone]["machine"],
              "sections": {redone: {"section_wall_s": 2.0}}, "summary": [line]}
    folded = tables.fold(result, previous, "abc1234")
    assert folded["sections"][redone]["lines"] == [line] and folded["sections"][redone]["commit"] == "abc1234"
    assert all(folded["sections"][k] == previous["sections"][k] for k in kept)
