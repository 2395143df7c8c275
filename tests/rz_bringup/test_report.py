"""``rz report``: figs 5-13 and the HTML page from a bag recorded by the real graph."""

from __future__ import annotations

import argparse
import base64
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from converted_bags import converted_sample
from graph_helpers import COMPOSED, lockstep_graph
from matplotlib.figure import Figure
from matplotlib.image import imread

from rz_bringup.report import load_report_data, render_report
from rz_bringup.report_cli import add_report_parser
from rz_bringup.report_figures import FIGURES

MIN_WIDTH, MIN_HEIGHT = 400, 300
MIN_INK = 0.02
"""Fraction of pixels darker than light grey: empty labelled axes with a grid have under 0.9 %."""
MIN_COLOURED = 0.003
"""Fraction of saturated pixels: data are drawn in colour, while axes, text and grid are grey (empty: 0)."""

pytestmark = pytest.mark.graph


def image_problems(path: Path) -> list[str]:
    """Why the PNG at ``path`` is not a real figure (empty list: it is one)."""
    if path.read_bytes()[:8] != b"\x89PNG\r\n\x1a\n":
        return [f"{path.name} is not a PNG"]
    pixels = imread(path)
    height, width = pixels.shape[:2]
    problems = []
    if width < MIN_WIDTH or height < MIN_HEIGHT:
        problems.append(f"{path.name} is {width}x{height}, below {MIN_WIDTH}x{MIN_HEIGHT}")
    rgb = pixels[..., :3]
    ink = float(np.mean(rgb.min(axis=-1) < 0.9))
    coloured = float(np.mean(rgb.max(axis=-1) - rgb.min(axis=-1) > 0.15))
    if ink <= MIN_INK:
        problems.append(f"{path.name} has ink on {100 * ink:.2f} % of its pixels, not more than {100 * MIN_INK} %")
    if coloured <= MIN_COLOURED:
        problems.append(f"{path.name} has colour on {100 * coloured:.2f} % of its pixels, "
                        f"not more than {100 * MIN_COLOURED} %")
    return problems


@pytest.fixture(scope="module")
def drive(tmp_path_factory: pytest.TempPathFactory) -> Path:
    bag = tmp_path_factory.mktemp("report") / "drive"
    done = lockstep_graph(*COMPOSED, "--duration", "4", "--mode", "active", "--bag", str(bag))
    assert done.returncode == 0, done.stdout + done.stderr
    return bag


@pytest.fixture(scope="module")
def report(drive: Path) -> list[Path]:
    return render_report(drive, drive.parent / "out")


def test_every_figure_is_a_non_trivial_png(report: list[Path]) -> None:
    pngs = [p for p in report if p.suffix == ".png"]
    assert [p.stem for p in pngs] == list(FIGURES)
    for path in pngs:
        assert path.is_file()
        assert image_problems(path) == []


def test_an_empty_figure_fails_the_check(tmp_path: Path) -> None:
    empty = tmp_path / "empty.png"
    fig = Figure(figsize=(10, 5))
    ax = fig.add_subplot()  # what a figure without data still has: axes, grid, labels, title
    ax.grid(True, alpha=0.3)
    ax.set(title="Dynamic normal reaction", xlabel="time [s]", ylabel="normal reaction R_z [kN]")
    fig.savefig(empty, dpi=100)
    blank = tmp_path / "blank.png"
    Figure(figsize=(10, 5)).savefig(blank, dpi=100)
    small = tmp_path / "small.png"
    Figure(figsize=(2, 2)).savefig(small, dpi=100)
    for path in (empty, blank):
        problems = " ".join(image_problems(path))
        assert "ink on" in problems and "colour on" in problems
    assert any("below 400x300" in p for p in image_problems(small))


def test_html_embeds_every_image_and_the_summary_table(report: list[Path]) -> None:
    index = report[-1]
    assert index.name == "index.html"
    page = index.read_text(encoding="utf-8")
    embedded = re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', page)
    pngs = [p for p in report if p.suffix == ".png"]
    assert [base64.b64decode(e) for e in embedded] == [p.read_bytes() for p in pngs]
    assert not re.search(r'(src|href)="(?!data:)', page), "the page must need no external file"
    for heading in ("mean [kN]", "std [kN]", "min [kN]", "max [kN]", "time above W_s [s]", "time below R_z^min [s]",
                    "time below 0.2 R_z,s [s]", "dominant peaks", "bearing capacity W_s at R_z,s",
                    "R_z^min at R_z,s", "steering limit 0.2 R_z,s", "estimator RMS error vs ground truth"):
        assert heading in page
    assert "active (recorded) estimate" in page and "passive (simulated)" in page
    rms = re.search(r"estimator RMS error vs ground truth</th><td>([0-9.]+) N", page)
    assert rms is not None and 0.0 < float(rms.group(1)) < 2000.0


def test_the_summary_reads_the_first_ten_seconds_as_the_paper_and_gives_the_papers_peaks(drive: Path,
                                                                                       report: list[Path]) -> None:
    page = report[-1].read_text(encoding="utf-8")
    assert "read as the paper's fig 13" in page
    assert "0.80 Hz: 1.44 kN" in page and "2.10 Hz: 1.80 kN; 2.50 Hz: 1.34 kN" in page  # the paper's, section 3
    data = load_report_data(drive)
    truth = data.variable.truth  # the recorded active run, read whole: the 4 s drive is shorter than the paper's 10 s
    amp = 2.0 * np.abs(np.fft.rfft(truth)) / truth.size  # the oracle: the amplitude spectrum, by hand
    freq = np.fft.rfftfreq(truth.size, 1.0 / data.rate_hz)
    band = np.flatnonzero((freq >= 1.0) & (freq <= 5.0))
    local = [i for i in band if amp[i] > amp[i - 1] and amp[i] >= amp[i + 1]]
    top = sorted(sorted(local, key=lambda i: amp[i])[-2:])
    assert [p.frequency for p in data.variable.paper_peaks] == pytest.approx(freq[top])
    assert [p.amplitude for p in data.variable.paper_peaks] == pytest.approx(amp[top], rel=1e-9)
    assert data.variable.paper_seconds == 4.0 and "(4 s)" in page  # shorter than the paper's 10 s, and says so


def test_parser_registers_report() -> None:
    parser = argparse.ArgumentParser(prog="rz")
    add_report_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["report", "some/bag", "--out", "dir"])
    assert (args.bag, args.out, args.corner) == ("some/bag", "dir", None)
    with pytest.raises(SystemExit):
        parser.parse_args(["report", "some/bag"])


def test_a_bag_without_params_is_refused(tmp_path: Path) -> None:
    from rz_bag.errors import BagReadError

    bare = converted_sample("active", tmp_path, "mcap")  # another writer's MCAP: no scenario inside
    (bare / "params.yaml").unlink()
    with pytest.raises(BagReadError, match=r"no scenario \(params.yaml in the directory or in the MCAP\)"):
        render_report(bare, tmp_path / "out")


def test_the_scenario_is_read_from_the_mcap_when_the_directory_has_none(drive: Path, tmp_path: Path) -> None:
    bare = tmp_path / "bare"
    shutil.copytree(drive, bare)
    (bare / "params.yaml").unlink()
    assert load_report_data(bare).scenario == load_report_data(drive).scenario
    assert load_report_data(bare).scenario.suspension.mode.value == "active"


def test_a_sqlite3_bag_gives_the_same_report(tmp_path: Path) -> None:
    """The sample bag rewritten as sqlite3 by rosbags: the same numbers, and every figure drawn."""
    from converted_bags import SAMPLES, converted_sample

    from rz_bringup.report import summary_html

    bag = converted_sample("active", tmp_path, "sqlite3")
    original, rewritten = load_report_data(SAMPLES / "active"), load_report_data(bag)
    assert rewritten.estimator_rms == original.estimator_rms and 0.0 < rewritten.estimator_rms < 2000.0
    assert rewritten.replay_error == original.replay_error
    for mine, theirs in zip(rewritten.runs, original.runs, strict=True):
        assert np.array_equal(mine.r_z, theirs.r_z) and np.array_equal(mine.time, theirs.time)
    assert summary_html(rewritten) == summary_html(original)
    paths = render_report(bag, tmp_path / "out")
    assert [p.stem for p in paths if p.suffix == ".png"] == list(FIGURES)
    for path in paths[:-1]:
        assert image_problems(path) == []
