"""docs/notebooks/walking.ipynb runs headless, and its live lab draws inside the exported page's iframe.

The notebook runs once, in a kernel kept alive while headless Chromium opens the
notebook's HTML (nbconvert): the iframe there shows the lab that the kernel serves.
"""

from __future__ import annotations

import re
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import nbformat
import pytest
from helpers import CHART_PIXELS, LINE_PIXELS, ROOT, wait_until
from nbclient import NotebookClient
from nbconvert import HTMLExporter
from playwright import sync_api

pytestmark = pytest.mark.slow  # servers, processes or a cluster of their own

SCENE = """() => ({
  robot: Object.keys(window.__viserSceneTree?.getState() ?? {}).includes("/robot/bodies"),
  frames: window.__viserTestpoints?.rendererInfo.render.frame ?? 0,
  triangles: window.__viserTestpoints?.rendererInfo.render.triangles ?? 0,
})"""
"""What viser's client exposes of its scene: the robot's node, the frames WebGL drew, the last frame's triangles."""
NOTEBOOK = ROOT / "docs" / "notebooks" / "walking.ipynb"


@pytest.fixture(scope="module")
def executed(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[nbformat.NotebookNode, Path]]:
    """The notebook run cell by cell (an error raises), and its HTML, while its kernel still serves the lab."""
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = NotebookClient(nb, timeout=120, kernel_name="python3", resources={"metadata": {"path": NOTEBOOK.parent}})
    with client.setup_kernel():
        for index, cell in enumerate(nb.cells):
            client.execute_cell(cell, index)
        html, _ = HTMLExporter().from_notebook_node(nb)
        page = tmp_path_factory.mktemp("notebook") / "walking.html"
        page.write_text(html)
        yield nb, page


def test_the_notebook_runs_headless_without_an_error(executed: tuple[nbformat.NotebookNode, Path]) -> None:
    nb, _ = executed
    outputs = [output for cell in nb.cells if cell.cell_type == "code" for output in cell.outputs]
    assert not [output for output in outputs if output.output_type == "error"]
    text = "".join(output.get("text", "") for output in outputs)
    assert "'fell': False" in text and re.search(r"return -?\d+\.\d over 3\.0 s", text)
    plots = [output for output in outputs if "application/vnd.plotly.v1+json" in output.get("data", {})]
    assert len(plots) == 2  # the walk's speed and the atlas
    frames = [output for output in outputs if "<iframe" in output.get("data", {}).get("text/html", "")]
    assert len(frames) == 1  # the live lab


def test_the_notebook_page_shows_the_live_lab(executed: tuple[nbformat.NotebookNode, Path], browser) -> None:
    _, html = executed
    page: sync_api.Page = browser.new_page(viewport={"width": 1280, "height": 900})
    try:
        page.goto(html.as_uri())
        page.locator("iframe").scroll_into_view_if_needed()
        lab = page.frame_locator("iframe")
        assert page.locator(".plotly-graph-div .main-svg").count() >= 2  # the notebook's own charts
        lab.get_by_text(re.compile(r"t = \d+\.\d\d s")).first.wait_for(timeout=60_000)  # the robot walks
        frame = next(f for f in page.frames if f.url.startswith("http://127.0.0.1"))
        wait_until(lambda: frame.evaluate(SCENE)["robot"], timeout=30.0, what="the robot's boxes in the scene")
        first = frame.evaluate(SCENE)
        wait_until(lambda: frame.evaluate(SCENE)["frames"] > first["frames"] + 2, what="the scene to draw frames")
        assert frame.evaluate(SCENE)["triangles"] > 0
        wait_until(
            lambda: any(pixels >= LINE_PIXELS for pixels in frame.evaluate(CHART_PIXELS)),
            timeout=30.0,
            what="a live chart's lines",
        )
    finally:
        page.close()


def test_show_lab_without_the_extra_says_how_to_install_it() -> None:
    code = "import sys; sys.modules['IPython'] = None; import app.notebook"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode != 0
    assert out.stderr.strip().splitlines()[-1].endswith("pip install 'biped-lab[notebook]'")
