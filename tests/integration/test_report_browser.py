"""The report's scene.html in a real browser: Debian's headless Chromium, driven by selenium.

``make test`` installs ``chromium`` and ``chromium-driver`` when they are missing (as root; else it
prints the command). Without them this test skips with that command, and under CI=true a skip fails
the run. Selenium is given both paths, and SE_OFFLINE keeps selenium-manager from downloading any.
"""

from __future__ import annotations

import io
import time
from pathlib import Path

import pytest
from PIL import Image

from tests.conftest import REPO
from wba_rules import ExtractionParams, extract_primitives
from wba_rules.input import cloud_from_array, world_frame
from wba_rules.perception.records import PrimitivesDocument
from wba_rules.perception.synthetic import make_scene
from wba_rules.report import cloud_in_world, write_report
from wba_rules.report.html import PLOT_ID
from wba_rules.rules import derive, load_ruleset

CHROMIUM, CHROMEDRIVER = Path("/usr/bin/chromium"), Path("/usr/bin/chromedriver")
INSTALL = "sudo apt-get update && sudo apt-get install -y chromium chromium-driver"
# Headless Chromium has no GPU: WebGL through ANGLE on SwiftShader (its software Vulkan), opted in to
# explicitly, as Chromium no longer falls back to it silently.
BROWSER_FLAGS = ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--window-size=1280,1000",
                 "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--mute-audio", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update")
RENDER_TIMEOUT_S = 60.0


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    """The report of make_scene's room corner (coarse: a quick page), and its primitives."""
    scene = make_scene(0, spacing_m=0.02)
    cloud = cloud_from_array(scene.points, sensor_origin=scene.sensor, source="scene.xyz")
    extraction = extract_primitives(cloud, ExtractionParams(curved_fit="orthogonal"),
                                    frame=world_frame(cloud, up=[0, 0, 1]), rng=0)
    derivation = derive(load_ruleset(REPO / "rulesets" / "armar3.yaml"), PrimitivesDocument.from_extraction(extraction))
    out = tmp_path_factory.mktemp("report")
    write_report(out, cloud=cloud_in_world(cloud, extraction.frame.world_from_input),
                 primitives=extraction.primitives, hypotheses=derivation, title="room corner")
    return out / "scene.html", extraction.primitives


@pytest.fixture(scope="module")
def browser():
    if not (CHROMIUM.is_file() and CHROMEDRIVER.exists()):
        pytest.skip(f"needs {CHROMIUM} and {CHROMEDRIVER} (make test installs them as root): {INSTALL}")
    webdriver = pytest.importorskip("selenium.webdriver")
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for flag in BROWSER_FLAGS:
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("SE_OFFLINE", "true")  # selenium-manager must not fetch a browser or a driver
        patch.setenv("SE_AVOID_STATS", "true")
        driver = webdriver.Chrome(service=Service(executable_path=str(CHROMEDRIVER)), options=options)
    try:
        yield driver
    finally:
        driver.quit()


def _canvas_colours(canvas) -> tuple[int, float]:
    """Distinct colours in a screenshot of the canvas, and the share of pixels off its two commonest."""
    image = Image.open(io.BytesIO(canvas.screenshot_as_png)).convert("RGB")
    counts = sorted((n for n, _ in image.getcolors(maxcolors=1 << 24)), reverse=True)
    return len(counts), 1.0 - sum(counts[:2]) / sum(counts)


def test_the_page_renders_its_webgl_scene_without_console_errors(browser, page):
    from selenium.webdriver.common.by import By

    html, primitives = page
    browser.get(html.as_uri())
    assert browser.execute_script("return !!document.createElement('canvas').getContext('webgl')"), \
        "no WebGL in headless Chromium: see BROWSER_FLAGS"
    deadline = time.monotonic() + RENDER_TIMEOUT_S
    colours, drawn = 0, 0.0
    while time.monotonic() < deadline:  # plotly draws after the page has loaded
        canvases = browser.find_elements(By.CSS_SELECTOR, f"#{PLOT_ID} canvas")
        if canvases and canvases[0].size["width"] > 100:
            colours, drawn = _canvas_colours(canvases[0])
            if colours > 1 and drawn > 0.02:
                break
        time.sleep(0.5)
    assert colours > 1, "the WebGL canvas is blank"
    assert drawn > 0.02, f"the WebGL canvas is almost empty: {drawn:.1%} of it drawn on"

    severe = [entry for entry in browser.get_log("browser") if entry["level"] == "SEVERE"]
    assert severe == []

    legend = [e.text for e in browser.find_elements(By.CSS_SELECTOR, f"#{PLOT_ID} .legendtext")]
    first = primitives[0]
    assert f"{first.id} {first.type}" in legend  # plotly's own DOM: the mesh is a trace of the plot
    row = browser.find_element(By.ID, f"primitive-{first.id}")
    assert row.text.startswith(first.id) and "confidence" in row.text
    ids = [e.text for e in browser.find_elements(By.CSS_SELECTOR, "#primitives td.id")]
    assert ids == [p.id for p in primitives]
    traces = browser.execute_script(f"return document.getElementById('{PLOT_ID}').data.map(t => t.type)")
    grasps = ["scatter3d", "scatter3d"] if any(p.grasp_points for p in primitives) else []  # points, approaches
    assert traces == ["scatter3d", *["mesh3d"] * len(primitives), "scatter3d", *grasps]  # the cloud, surfaces, ids
