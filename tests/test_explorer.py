"""The landscape explorer (selfright explore): its data, the page, and the page in a real browser.

The browser test opens the page in headless Debian chromium through selenium, moves a slider
with the keyboard, and checks that the barrier it shows is the one that
:func:`selfright.models.landscape.energy_landscape` gives for those wing angles. It skips where
chromium or its driver is missing, and fails in CI, as the rendering tests do.
"""

from __future__ import annotations

import json
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from conftest import in_ci
from typer.testing import CliRunner

from selfright import presets
from selfright.cli.app import app
from selfright.models import landscape
from selfright.report import explorer

DEG = math.pi / 180.0
CHROMEDRIVER = Path("/usr/bin/chromedriver")
CHROMIUM = Path("/usr/bin/chromium")
STEP = 25.0 * DEG  # a coarse slider grid keeps the test fast: 0, 25, 50, 75 deg
RESOLUTION = 5.0 * DEG


@pytest.fixture(scope="module")
def data() -> explorer.ExplorerData:
    return explorer.explorer_data(presets.get("robot-100g"), STEP, RESOLUTION)


def test_wing_angles_end_at_the_joint_limit():
    assert np.allclose(explorer.wing_angles(75 * DEG, 5 * DEG) / DEG, np.arange(0, 76, 5))
    assert np.allclose(explorer.wing_angles(72 * DEG, 5 * DEG)[-2:] / DEG, [70, 72])


def test_the_page_is_self_contained_and_holds_the_exact_barriers(data):
    page = explorer.explorer_html(data)
    assert "<script src" not in page and "http://" not in page and "https://" not in page
    doc = json.loads(re.search(r'id="explorer-data"[^>]*>(.*?)</script>', page, re.S).group(1))
    assert doc["theta_deg"] == [0.0, 25.0, 50.0, 75.0]
    k = len(doc["theta_deg"])
    shape = landscape.robot_shape(data.morphology, 50 * DEG, 25 * DEG)
    want = landscape.energy_landscape(shape, resolution=RESOLUTION).barrier
    assert doc["cells"][2 * k + 1]["barrier_m"] == want
    assert len(doc["heights"]) * 3 // 4 >= k * k * doc["n"] ** 2


def _browser(profile: Path):
    missing = [str(p) for p in (CHROMIUM, CHROMEDRIVER) if not p.exists()]
    try:
        from selenium import webdriver
    except ImportError:
        missing.append("the selenium package")
    if missing:
        reason = f"no headless browser for the explorer test: missing {', '.join(missing)}"
        if in_ci():
            pytest.fail(f"in CI, where the browser test must run: {reason}", pytrace=False)
        pytest.skip(reason)
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for flag in (
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--no-first-run",
        f"--user-data-dir={profile}",
        "--window-size=1100,1000",
    ):
        options.add_argument(flag)
    return webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=options)


def test_the_page_in_a_headless_browser_shows_the_barrier_of_the_chosen_angles(data, tmp_path):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    page = tmp_path / "explorer.html"
    explorer.write_explorer(data, page)
    driver = _browser(tmp_path / "profile")
    try:
        driver.get(page.as_uri())
        slider = driver.find_element(By.ID, "theta-left")
        slider.send_keys(Keys.ARROW_RIGHT, Keys.ARROW_RIGHT)  # theta_L: 0 -> 50 deg
        driver.find_element(By.ID, "theta-right").send_keys(Keys.ARROW_RIGHT)  # theta_R: 25
        shown = driver.find_element(By.ID, "barrier")
        assert shown.get_attribute("data-theta-left-deg") == "50"
        assert shown.get_attribute("data-theta-right-deg") == "25"
        shape = landscape.robot_shape(data.morphology, 50 * DEG, 25 * DEG)
        want = landscape.energy_landscape(shape, resolution=RESOLUTION).barrier
        assert float(shown.get_attribute("data-barrier-m")) == want
        assert shown.text == f"{want * 1000:.3f} mm"
        assert shown.text != f"{data.barrier(0, 0) * 1000:.3f} mm"  # the slider did move
        errors = [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]
        assert not errors, errors
        assert driver.save_screenshot(str(tmp_path / "explorer.png"))
    finally:
        driver.quit()
    assert (tmp_path / "explorer.png").stat().st_size > 10_000


def test_explore_command_writes_one_offline_file(tmp_path):
    out = tmp_path / "x" / "explorer.html"
    res = CliRunner().invoke(
        app,
        ["explore", "--preset", "robot-83g", "-o", str(out), "--step-deg", "37.5", "--json"],
    )
    assert res.exit_code == 0, res.stderr
    doc = json.loads(res.stdout)
    assert doc["theta_deg"] == [0.0, 37.5, 75.0]
    assert out.stat().st_size == doc["bytes"] < 3_000_000


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--step-deg", "80"], "--step-deg"),
        (["--resolution-deg", "7"], "resolution must divide 90"),
        (["-o", "explorer.png"], "--out must name a .html file"),
    ],
)
def test_explore_refuses_bad_input_and_writes_nothing(tmp_path, args, fragment):
    from bad_input import assert_one_error_line, listing

    args = [a if a != "explorer.png" else str(tmp_path / a) for a in args]
    if "-o" not in args:
        args += ["-o", str(tmp_path / "e.html")]
    res = CliRunner().invoke(app, ["explore", "--preset", "robot-83g", *args])
    assert_one_error_line(res.exit_code, res.stderr, fragment)
    assert listing(tmp_path) == []


def test_chromium_is_where_the_test_looks():
    if not CHROMIUM.exists() and shutil.which("chromium") is not None:
        pytest.fail(f"chromium is installed, but not at {CHROMIUM}")
