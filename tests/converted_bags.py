"""Test helper: the sample bags rewritten by rosbags' writers (``rosbags-convert``), and their oracles.

rosbags is independent of :mod:`rz_bag`: a bag it writes is read by the general path, and
what it reads back from the original is the oracle for the fast path.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

SAMPLES = Path(__file__).parents[1] / "bags" / "samples"
CONVERT = Path(sys.executable).parent / "rosbags-convert"


def convert(source: Path, dst: Path, *options: str) -> Path:
    """``rosbags-convert --src SOURCE --dst DST OPTIONS``, with the source's params.yaml copied along."""
    done = subprocess.run([str(CONVERT), "--src", str(source), "--dst", str(dst), *options],
                          capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
    if (source / "params.yaml").is_file():
        shutil.copy(source / "params.yaml", dst / "params.yaml")
    return dst


def converted_sample(name: str, root: Path, storage: str) -> Path:
    """bags/samples/NAME rewritten as ``storage`` (sqlite3 or mcap) by rosbags, under ``root``."""
    return convert(SAMPLES / name, root / f"{name}_{storage}", "--dst-storage", storage)
