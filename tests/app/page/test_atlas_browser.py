"""The atlas in headless Chromium: the sweep page's third-parameter slider, and the app's Atlas tab.

Both use the atlas the app ships (app/data/atlas.csv: v_d x T_step x h_c, 6 x 6 x 3).
Screenshots go to a temporary folder; UPDATE_DOCS=1 writes docs/screenshot-atlas.png.
"""

from __future__ import annotations

import io
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from helpers import keep_screenshot, wait_until
from playwright import sync_api

from app.page import atlas
from app.server import App
from biped.atlas import atlas_html


def pixels(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)


def test_the_third_parameter_slider_changes_the_heatmap(browser: sync_api.Browser, tmp_path: Path) -> None:
    shipped = atlas.read_shipped()
    assert [(name, len(values)) for name, values in shipped.axes] == [("v_d", 6), ("T_step", 6), ("h_c", 3)]
    page_file = tmp_path / "atlas.html"
    page_file.write_text(atlas_html(list(shipped.rows), [(n, list(v)) for n, v in shipped.axes], shipped.steps))
    page = browser.new_page(viewport={"width": 1100, "height": 700})
    page.goto(page_file.as_uri())
    page.locator("#atlas .heatmaplayer").first.wait_for()
    heatmap = page.locator("#atlas .cartesianlayer").first
    before = pixels(heatmap.screenshot())
    rail = page.locator("#atlas .slider-rail-touch-rect").first
    box = rail.bounding_box()
    assert box is not None
    page.mouse.click(box["x"] + box["width"] - 2, box["y"] + box["height"] / 2)  # the last h_c
    page.wait_for_function("document.getElementById('atlas')._fullLayout.sliders[0].active === 2")
    page.get_by_text("showing h_c=1.3").wait_for()
    visible = page.evaluate("document.getElementById('atlas').data.map(t => t.visible)")
    assert visible == [False] * 8 + [True] * 4  # each slice: two heatmaps and their impossible cells' crosses
    after = pixels(heatmap.screenshot())
    h, w = min(before.shape[0], after.shape[0]), min(before.shape[1], after.shape[1])  # a cross may widen the layer
    assert abs(before.shape[1] - after.shape[1]) < 10 and before.shape[0] == after.shape[0]
    assert (np.abs(before[:h, :w] - after[:h, :w]).max(axis=2) > 30).mean() > 0.02
    page.close()


@pytest.fixture(scope="module")
def app() -> Iterator[App]:
    app = App(host="127.0.0.1", port=0)
    yield app
    app.stop()


def test_clicking_a_cell_loads_its_gait_into_the_tab(app: App, browser: sync_api.Browser, tmp_path: Path) -> None:
    known = set(app.sessions)
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    page.goto(app.url())
    wait_until(lambda: set(app.sessions) - known, what="a session for the new tab")
    (key,) = set(app.sessions) - known
    session = app.sessions[key]
    page.get_by_role("button", name="Reset", exact=True).wait_for()
    notice = page.locator("#webgl-software-rendering button")
    if notice.count():
        notice.first.click()
    page.get_by_role("tab", name="Atlas").click()
    row = page.locator("label", has_text="T_step [s] = 0.35").locator("xpath=ancestor::div[.//button][1]")
    row.get_by_role("button", name="0.44", exact=True).click()
    wait_until(
        lambda: session.mirror.params.gait.v_d == 0.44 and session.mirror.params.gait.T_step == 0.35, what="the cell"
    )
    assert session.mirror.params.gait.h_c == 1.11  # the slice shown: the one nearest the thesis's h_c
    page.get_by_text("Nearest cell: v_d = 0.44, T_step = 0.35").wait_for()
    keep_screenshot(page.screenshot(), "screenshot-atlas.png")
    page.close()
