"""The docs build that make runs fails on a broken anchor: its flags (MKDOCS_FLAGS) keep --strict in force."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.offline

ROOT = Path(__file__).resolve().parents[2]


def test_a_broken_anchor_fails_the_build_make_runs(tmp_path: Path) -> None:
    flags = re.search(r"^MKDOCS_FLAGS := (.*)$", (ROOT / "Makefile").read_text(encoding="utf-8"), re.M)
    assert flags, "the Makefile names the docs build's flags"
    shutil.copytree(ROOT / "docs", tmp_path / "docs")
    shutil.copy(ROOT / "mkdocs.yml", tmp_path / "mkdocs.yml")
    (tmp_path / "ros_pkgs").symlink_to(ROOT / "ros_pkgs")  # the API reference reads the library from here
    page = tmp_path / "docs" / "commands.md"
    page.write_text(page.read_text(encoding="utf-8") + "\nSee [nowhere](model.md#no-such-heading).\n", encoding="utf-8")
    done = subprocess.run([str(Path(sys.executable).parent / "mkdocs"), "build", *flags.group(1).split(),
                           "--site-dir", str(tmp_path / "site")], cwd=tmp_path, capture_output=True, text=True,
                          env=dict(os.environ, NO_MKDOCS_2_WARNING="1"), timeout=300, check=False)
    assert done.returncode != 0, done.stdout + done.stderr
    assert "no-such-heading" in done.stdout + done.stderr
