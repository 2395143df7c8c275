"""rz sweep: into SQLite, resumable after a kill, never corrupt."""

from __future__ import annotations

import contextlib
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest
from graph_helpers import rz

from rz_model.reference.reference_db import ReferenceDb

pytestmark = pytest.mark.offline

GRID = ("soil: [norfolk_sandy_loam, dry_sand]\nmode: [passive, active]\nseed: [0, 1, 2, 3, 4]\n"
        "vehicle_scale: [0.5, 1.0]\nduration_s: 4\n")


def test_sweep_fills_the_database_and_a_rerun_adds_nothing(tmp_path: Path) -> None:
    grid = tmp_path / "grid.yaml"
    grid.write_text(GRID)
    db = tmp_path / "ref.sqlite"
    done = rz("sweep", str(grid), "--db", str(db), "--workers", "2", "--limit", "8")
    assert done.returncode == 0, done.stderr
    assert len(ReferenceDb(db).rows()) == 8
    done = rz("sweep", str(grid), "--db", str(db), "--where", "mode=active")
    assert done.returncode == 0, done.stderr
    rows = ReferenceDb(db).rows()
    assert len([r for r in rows if r["mode"] == "active"]) == 20  # 2 soils x 2 scales x 5 seeds
    assert len(rows) == 28  # the 8 passive rows of the first run stay
    # Each row names the code that computed it as a bag does: the release, and the commit when run from git.
    release = subprocess.run([sys.executable, "-m", "pip", "show", "rz-suite"], capture_output=True, text=True,
                             check=True).stdout.split("Version: ")[1].split()[0]
    versions = {r["code_version"] for r in rows}
    assert len(versions) == 1 and versions.pop().startswith(f"rz-suite {release}")
    again = rz("sweep", str(grid), "--db", str(db), "--where", "mode=active")
    assert "0 rows added" in again.stdout


def test_killed_sweep_resumes_without_loss_or_duplicates(tmp_path: Path) -> None:
    grid = tmp_path / "grid.yaml"
    grid.write_text(GRID)
    db = tmp_path / "ref.sqlite"
    proc = subprocess.Popen([str(Path(sys.executable).parent / "rz"), "sweep", str(grid), "--db", str(db),
                             "--workers", "1"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    sweep = psutil.Process(proc.pid)
    workers: dict[psutil.Process, str] = {}  # this sweep's own descendants, whatever else runs on the machine

    def look() -> None:
        for child in sweep.children(recursive=True):
            with contextlib.suppress(psutil.Error):
                workers.setdefault(child, " ".join(child.cmdline()))

    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        time.sleep(0.2)
        look()
        if db.exists():
            with sqlite3.connect(db) as c:  # the file exists a moment before its table does
                tables = c.execute("SELECT name FROM sqlite_master WHERE name = 'reference_values'").fetchall()
                if tables and c.execute("SELECT COUNT(*) FROM reference_values").fetchone()[0] >= 5:
                    break
    look()
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert any("multiprocessing.spawn" in cmdline for cmdline in workers.values()), workers  # a worker was seen
    # Its workers die with it (PR_SET_PDEATHSIG): nothing keeps computing in the background.
    _, alive = psutil.wait_procs(list(workers), timeout=30)
    assert not alive, [(w.pid, workers[w]) for w in alive]
    with sqlite3.connect(db) as c:
        assert c.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        partial = c.execute("SELECT COUNT(*) FROM reference_values").fetchone()[0]
    assert 5 <= partial < 40
    done = rz("sweep", str(grid), "--db", str(db), "--workers", "2")
    assert done.returncode == 0, done.stderr
    rows = ReferenceDb(db).rows()
    keys = {(r["soil"], r["mode"], r["seed"], r["vehicle_scale"]) for r in rows}
    assert len(rows) == len(keys) == 40
    assert f"{40 - partial} rows added" in done.stdout
