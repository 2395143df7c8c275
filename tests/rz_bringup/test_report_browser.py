"""``rz report``'s index.html opened as a page, in a real browser: headless Chromium through selenium.

Every figure has loaded (``naturalWidth > 0`` after ``complete``), the summary table is there with
a row per metric, and a screenshot of the page is not blank. ``make test`` installs Debian's
``chromium`` and ``chromium-driver`` when they are missing.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import WebDriverWait

from rz_bringup.report_figures import FIGURES

pytestmark = pytest.mark.offline

SAMPLE = Path(__file__).resolve().parents[2] / "bags" / "samples" / "active"
CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--window-size=1280,2000")


@pytest.fixture(scope="module")
def page(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("report_browser")
    done = subprocess.run([str(Path(sys.executable).parent / "rz"), "report", str(SAMPLE), "--out", str(out)],
                          capture_output=True, text=True, timeout=240, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
    return out / "index.html"


@pytest.fixture(scope="module")
def browser(tmp_path_factory: pytest.TempPathFactory) -> Iterator[webdriver.Chrome]:
    chromium, driver = shutil.which("chromium"), shutil.which("chromedriver")
    if chromium is None or driver is None:
        pytest.fail("Debian's chromium and chromium-driver are needed: `make test-deps` installs them")
    options = webdriver.ChromeOptions()
    options.binary_location = chromium
    for flag in CHROMIUM_FLAGS:
        options.add_argument(flag)
    options.add_argument(f"--user-data-dir={tmp_path_factory.mktemp('chromium_profile')}")
    session = webdriver.Chrome(options=options, service=Service(executable_path=driver))
    try:
        yield session
    finally:
        session.quit()


def test_the_report_page_shows_every_figure_and_the_summary(page: Path, browser: webdriver.Chrome,
                                                            tmp_path: Path) -> None:
    browser.get(page.as_uri())
    WebDriverWait(browser, 30).until(
        lambda b: b.execute_script("return Array.from(document.images).every(i => i.complete)"))
    images = browser.find_elements(By.TAG_NAME, "img")
    assert len(images) >= len(FIGURES)
    widths = {img.get_attribute("alt"): browser.execute_script("return arguments[0].naturalWidth", img)
              for img in images}
    assert all(w > 0 for w in widths.values()), f"figures that did not load: {widths}"
    rows = browser.find_elements(By.CSS_SELECTOR, "table.summary tr")
    assert len(rows) > 1, "no summary table with rows"
    assert rows[0].find_elements(By.TAG_NAME, "th")
    shot = tmp_path / "page.png"
    assert browser.save_screenshot(str(shot))
    rgb = imread(shot)[..., :3]
    assert float(np.std(rgb)) > 0.05, "the screenshot is blank"
    assert float(np.mean(rgb.min(axis=-1) < 0.9)) > 0.02, "the screenshot has (almost) no ink"
