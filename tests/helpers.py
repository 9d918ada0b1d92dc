"""What several test files share: the browser the tests drive, polling, and a loop on a simulated clock."""

from __future__ import annotations

import contextlib
import io
import itertools
import os
import sys
import tempfile
import time
from collections.abc import Callable
from concurrent.futures import Executor
from pathlib import Path
from urllib.parse import urlsplit

import numpy as np
import pytest
import viser
from playwright import sync_api

from app.classroom.scenario import Scenario, scenario_link
from app.page.atlas import Atlases
from app.page.session import Session
from app.page.status import status_text
from app.sim.loop import RealTimeLoop
from app.sim.memory import Releaser
from app.sim.workers import InProcessRunner
from biped.lipm import lipm_state
from biped.params import Params, resolve

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
DESKTOP = {"width": 1280, "height": 800}
"""A laptop's screen, the size of the screenshots in docs/."""
SMALL_VIEWPORT = {"width": 800, "height": 600}
"""For the tabs no screenshot is taken of: software WebGL costs CPU per pixel."""
FRAME = 1 / 30
needs_box2d = pytest.mark.skipif(
    sys.version_info >= (3, 14), reason="pybox2d has no wheel for this Python, so the test extra leaves Box2D out"
)
"""Marks the tests that run Box2D: pybox2d 2.3.10 has wheels up to Python 3.13 and no source release."""


NEAR_LEG_RGB = (235, 125, 40)


def near_leg_pixels(png: bytes) -> int:
    """How many pixels of a screenshot have the near leg's orange."""
    from PIL import Image

    rgb = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)
    return int((np.abs(rgb - np.array(NEAR_LEG_RGB)).max(axis=2) < 40).sum())


CHART_PIXELS = """() => Object.values((window.__viserTestpoints || {}).uplots || {}).filter(
  ({chart}) => chart.ctx.canvas.offsetParent !== null  // The charts on show (not another tab's, not a phone's).
).map(({chart}) => {
  const canvas = chart.ctx.canvas, x = chart.scales.x;
  if (!canvas.width || !canvas.height || !Number.isFinite(x.min) || !Number.isFinite(x.max)) return 0;
  const rgba = chart.ctx.getImageData(0, 0, canvas.width, canvas.height).data;
  let coloured = 0;  // Series strokes are saturated colours; axes, grid and text are grey.
  for (let i = 0; i < rgba.length; i += 4) {
    const hi = Math.max(rgba[i], rgba[i + 1], rgba[i + 2]), lo = Math.min(rgba[i], rgba[i + 1], rgba[i + 2]);
    if (rgba[i + 3] > 200 && hi - lo > 90) coloured++;
  }
  return coloured;
})"""
LINE_PIXELS = 100
"""Coloured pixels a chart needs to count as drawing lines (a few points of curve)."""


ROOT = Path(__file__).resolve().parent.parent
"""The repository."""
_SESSION_KEYS = itertools.count(1_000_000)  # apart from the keys a loop gives (its ghosts')
ATLASES = Atlases()
"""The shipped atlases, read once for every test's sessions."""


def page_session(
    server: viser.ViserServer, files: Executor, record_dir: Path | None = None, releaser: Releaser | None = None
) -> Session:
    """A session drawing into ``server``'s shared page (no browser needed), with a key of its own."""
    releaser = releaser or Releaser(files)
    return Session(server, server.gui, server.scene, None, files, releaser, next(_SESSION_KEYS), ATLASES, record_dir)


def shown_status(session: Session) -> str:
    """The status panel's Markdown for ``session``'s run now."""
    return status_text(session.status(), session.texts)


def wait_until(
    condition: Callable[[], object], timeout: float = 10.0, what: str = "condition", page: sync_api.Page | None = None
) -> float:
    """Poll until ``condition()`` is true; return the seconds it took.

    Pass ``page`` when the condition needs Playwright events (such as downloads):
    they are delivered only while Playwright is waiting.
    """
    start = time.perf_counter()
    while not condition():
        if time.perf_counter() - start > timeout:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        if page is None:
            time.sleep(0.005)
        else:
            page.wait_for_timeout(20)
    return time.perf_counter() - start


class Frames:
    """Runs the frames of a loop that holds ``session``, on a simulated wall clock, all in this process."""

    def __init__(self, session: Session) -> None:
        self.session = session
        self.now = 100.0
        self.runner = InProcessRunner()
        self.loop: RealTimeLoop[Session] = RealTimeLoop(self.runner, clock=lambda: self.now)
        self.loop.add(session.key, session)
        self.loop.run_once()  # Starts the simulation at time 0.

    def run(self, seconds: float, frame: float = FRAME) -> None:
        """Run the frames of ``seconds`` of wall time, then one that takes their last results.

        A frame receives what the runner ran for the frame before, so the last one
        (of no wall time: it runs no ticks) lets ``session.mirror`` show all ``seconds``.
        """
        for _ in range(round(seconds / frame)):
            self.now += frame
            self.loop.run_once()
        self.loop.run_once()


class Downloads:
    """Stands in for a browser's ClientHandle: keeps the files sent to it."""

    def __init__(self) -> None:
        self.files: dict[str, bytes] = {}

    def send_file_download(self, name: str, content: bytes, save_immediately: bool = False) -> None:
        self.files[name] = content


DOCS = ROOT / "docs"


def keep_screenshot(png: bytes, name: str) -> Path:
    """Write a screenshot to docs/ with UPDATE_DOCS=1, else to a temporary folder (a test run leaves the tree clean)."""
    folder = DOCS if os.environ.get("UPDATE_DOCS") == "1" else Path(tempfile.gettempdir()) / "biped-lab-screenshots"
    folder.mkdir(parents=True, exist_ok=True)
    (folder / name).write_bytes(png)
    return folder / name


def scenario_params(scenario: Scenario) -> Params:
    """The parameters a scenario runs (an ``engine`` among its values brings that engine's defaults)."""
    return resolve({"variant": scenario.variant, **scenario.values})


def step_mean_velocity(x0: float, xdot0: float, T_step: float, Tc: float) -> float:
    """Mean forward speed over one LIPM step (m/s): (x(T) - x(0)) / T, the speed a placement law aims at."""
    return (lipm_state(x0, xdot0, T_step, Tc)[0] - x0) / T_step


class HeadlessStudents:
    """Student tabs without a browser (the load benchmark's clients), each opening the class URL with its name
    as a browser does, connecting again when their server goes away, until :meth:`stop`."""

    def __init__(self, class_url: str, names: list[str], seconds: float = 120.0) -> None:
        import asyncio
        import importlib.metadata
        import threading

        from load_clients import ClientStats, run_client, tab_socket

        self.stats = {name: ClientStats() for name in names}
        start = time.perf_counter()
        version = importlib.metadata.version("viser")
        sockets = [tab_socket(scenario_link(class_url, Scenario(name=name))) for name in names]
        assert None not in sockets, "the class is full"
        self.shards = {name: urlsplit(str(socket)).port for name, socket in zip(names, sockets)}
        """The port of the server each tab was sent to."""
        running: list[tuple[asyncio.AbstractEventLoop, asyncio.Future]] = []

        async def run() -> None:
            tabs = (
                run_client(str(s), version, self.stats[n], start, start + seconds, True) for n, s in zip(names, sockets)
            )
            gathered = asyncio.gather(*tabs)
            running.append((asyncio.get_running_loop(), gathered))
            with contextlib.suppress(asyncio.CancelledError):
                await gathered

        self._running = running
        self._thread = threading.Thread(target=asyncio.run, args=(run(),), daemon=True)
        self._thread.start()

    def walking_since(self, name: str, since: float) -> bool:
        """Whether ``name``'s tab has shown its robot's simulated time since ``since`` (time.perf_counter)."""
        return any(wall > since for wall, _ in self.stats[name].sim_times)

    def stop(self) -> None:
        """Close every tab."""
        for loop, gathered in self._running:
            if not loop.is_closed():  # else their time is up: they closed
                loop.call_soon_threadsafe(gathered.cancel)
        self._thread.join(timeout=30)
