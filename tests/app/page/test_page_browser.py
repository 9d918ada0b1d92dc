"""The classroom web app in headless Chromium (Debian's /usr/bin/chromium, driven by Playwright).

The app runs in this process on a free port, so each test can look at the
simulation behind a browser tab (``App.sessions``) while clicking in the page.
Without chromium the tests are skipped, except under CI=true, where they fail.
"""

from __future__ import annotations

import csv
import io
import re
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from helpers import SMALL_VIEWPORT, keep_screenshot, near_leg_pixels, wait_until
from playwright import sync_api

from app.page.session import Session
from app.server import App
from biped.params import params_for_preset
from biped.report import VELOCITY_TITLE
from biped.terrain import terrain_spec

VIEWPORT = {"width": 1280, "height": 800}


@dataclass
class Tab:
    """One browser tab of the app and the session it got."""

    page: sync_api.Page
    session: Session
    downloads: list[sync_api.Download] = field(default_factory=list)

    def button(self, name: str) -> sync_api.Locator:
        return self.page.get_by_role("button", name=name, exact=True)

    def slider(self, label: str) -> sync_api.Locator:
        """The thumb of the slider with this label."""
        target = self.page.locator("label", has_text=label).first.get_attribute("for")
        return self.page.locator(f'[id="{target}"] [role="slider"]')

    def play(self) -> None:
        if self.session.paused:
            self.button("Play").click()
            wait_until(lambda: not self.session.paused, what="play")


@pytest.fixture(scope="module")
def app() -> Iterator[App]:
    app = App(host="127.0.0.1", port=0)
    yield app
    app.stop()


@pytest.fixture(scope="module")
def open_tab(app: App, browser: sync_api.Browser) -> Iterator[Callable[..., Tab]]:
    contexts: list[sync_api.BrowserContext] = []

    def open_tab(viewport: dict[str, int] = VIEWPORT) -> Tab:
        known = set(app.sessions)
        context = browser.new_context(viewport=viewport, accept_downloads=True)
        contexts.append(context)
        page = context.new_page()
        page.goto(app.url())
        wait_until(lambda: set(app.sessions) - known, what="a session for the new tab")
        (key,) = set(app.sessions) - known
        tab = Tab(page, app.sessions[key])
        page.on("download", tab.downloads.append)
        tab.button("Reset").wait_for()
        notice = page.locator("#webgl-software-rendering button")
        if notice.count():
            notice.first.click()
        return tab

    yield open_tab
    for context in contexts:
        context.close()


@pytest.fixture(scope="module")
def tab(open_tab: Callable[..., Tab]) -> Tab:
    return open_tab()


def test_shared_mode_runs_one_robot_for_every_browser(browser: sync_api.Browser) -> None:
    shared = App(host="127.0.0.1", port=0, shared=True)
    try:
        pages = [browser.new_page(viewport=SMALL_VIEWPORT) for _ in range(2)]
        for page in pages:
            page.goto(shared.url())
            page.get_by_role("button", name="Pause", exact=True).wait_for()
        (session,) = shared.sessions.values()
        pages[0].get_by_role("button", name="Pause", exact=True).click()
        wait_until(lambda: session.paused, what="the shared robot to pause")
        pages[1].get_by_role("button", name="Play", exact=True).wait_for()
        for page in pages:
            page.close()
    finally:
        shared.stop()


def test_page_loads_and_shows_the_robot_walking(tab: Tab) -> None:
    wait_until(lambda: tab.session.mirror.time > 4.0, what="4 s of walking")
    assert tab.session.mirror.step_count >= 8 and tab.session.mirror.fall is None
    tab.page.get_by_text(re.compile(r"t = \d+\.\d\d s")).wait_for()
    png = tab.page.screenshot()
    assert near_leg_pixels(png) > 100, "the near (orange) leg is not on screen"  # 200-900 as the legs swing
    keep_screenshot(png, "screenshot.png")


def test_moving_the_v_d_slider_changes_this_sessions_simulation(tab: Tab) -> None:
    tab.play()
    thumb = tab.slider("v_d")
    thumb.focus()
    thumb.press("End")
    latency = wait_until(lambda: tab.session.mirror.params.gait.v_d == 1.5, timeout=5.0, what="v_d = 1.5")
    wait_until(
        lambda: tab.session.mirror.last_tick is not None and tab.session.mirror.last_tick.v_d == 1.5, what="a tick"
    )
    print(f"slider-to-simulation latency {latency * 1000:.0f} ms")
    thumb.press("ArrowLeft")
    wait_until(lambda: tab.session.mirror.params.gait.v_d == pytest.approx(1.49), what="v_d = 1.49")


def test_pause_stops_time_and_step_advances_it(tab: Tab) -> None:
    tab.play()
    tab.button("Pause").click()
    wait_until(lambda: tab.session.paused, what="pause")
    paused_at = tab.session.mirror.time
    time.sleep(0.8)
    assert tab.session.mirror.time == paused_at
    tab.page.get_by_text("paused", exact=False).first.wait_for()
    dt = tab.session.clock.control_dt
    for n in (1, 2):
        tab.button("Step").click()
        wait_until(lambda n=n: tab.session.mirror.time == pytest.approx(paused_at + n * dt), what=f"step {n}")
    tab.play()
    wait_until(lambda: tab.session.mirror.time > paused_at + 0.5, what="time to run again")


def test_reset_returns_to_time_zero(tab: Tab) -> None:
    tab.play()
    wait_until(lambda: tab.session.mirror.time > 1.0, what="1 s of walking")
    tab.button("Pause").click()
    tab.button("Reset").click()
    wait_until(lambda: tab.session.mirror.time == 0.0, what="time 0")
    tab.page.get_by_text("t = 0.00 s").wait_for()
    tab.play()
    wait_until(lambda: tab.session.mirror.time > 0.3, what="the new run")


def test_keyboard_shortcuts_pause_and_play(tab: Tab) -> None:
    tab.play()
    tab.page.mouse.click(600, 700)  # Into the 3D view, away from the panels.
    tab.page.keyboard.press("Space")
    wait_until(lambda: tab.session.paused, what="space to pause")
    tab.page.keyboard.press("Space")
    wait_until(lambda: not tab.session.paused, what="space to play")


def test_record_downloads_csv_report_and_replay(tab: Tab, browser: sync_api.Browser, tmp_path: Path) -> None:
    tab.play()
    tab.downloads.clear()
    tab.button("Record").click()
    wait_until(
        lambda: (tab.session.recorder.seconds or 0.0) > 2.0,
        what="2 s recorded",
    )
    tab.page.get_by_role("button", name=re.compile(r"Stop recording \(\d+\.\d s\)")).click()
    wait_until(lambda: len(tab.downloads) == 4, timeout=60.0, what="four downloads", page=tab.page)
    files = {d.suggested_filename.rsplit("-", 1)[1]: tmp_path / d.suggested_filename for d in tab.downloads}
    for download in tab.downloads:
        download.save_as(tmp_path / download.suggested_filename)
    rows = list(csv.reader(io.StringIO(files["ticks.csv"].read_text())))
    assert rows[0][:4] == ["t", "x_com", "z_com", "vx_com"]
    assert len(rows) > 150 and all(len(row) == len(rows[0]) for row in rows)
    assert VELOCITY_TITLE in files["report.html"].read_text()
    assert files["steps.csv"].read_text().startswith("index,stance,")
    replay = browser.new_page(viewport=SMALL_VIEWPORT)
    replay.goto(files["replay3d.html"].as_uri())
    wait_until(lambda: near_leg_pixels(replay.screenshot()) > 300, timeout=30.0, what="the robot in the 3D replay")
    replay.close()


def test_two_browsers_do_not_affect_each_other(tab: Tab, open_tab: Callable[..., Tab], app: App) -> None:
    tab.play()
    other = open_tab(SMALL_VIEWPORT)
    assert other.session is not tab.session
    other.button("Pause").click()
    wait_until(lambda: other.session.paused, what="the other tab to pause")
    before = tab.session.mirror.time
    wait_until(lambda: tab.session.mirror.time > before + 0.5, what="the first tab to keep running")
    v_d = tab.session.mirror.params.gait.v_d
    thumb = other.slider("v_d")
    thumb.focus()
    thumb.press("Home")
    wait_until(lambda: other.session.mirror.params.gait.v_d == -1.5, what="the other tab's v_d")
    assert tab.session.mirror.params.gait.v_d == v_d
    assert not tab.session.paused
    other.page.close()
    wait_until(lambda: other.session not in app.sessions.values(), what="the closed tab's session to go")
    wait_until(lambda: other.session.closed, what="the closed tab's session to close")  # Right after it goes.


def test_the_analysis_tab_renders_plotly_figures(tab: Tab) -> None:
    tab.play()
    tab.page.get_by_role("tab", name="Analysis").click()
    tab.page.get_by_label("Show analysis figures").check()
    wait_until(lambda: tab.session.page.analysis.updates >= 2, timeout=30.0, what="two redraws, a step apart")
    tab.page.locator(".js-plotly-plot .main-svg").first.wait_for(timeout=30_000)
    assert tab.page.locator(".js-plotly-plot").count() == 3


TERRAIN_PRESETS = {"ramp up 5°": 1, "ramp down 5°": -1, "stairs up 4 cm": 1, "stairs down 4 cm": -1, "rough 2 cm": 0}
"""Each terrain preset and the sign of the height it climbs."""


def choose_preset(tab: Tab, name: str) -> None:
    """Pick a preset from the Robot folder's dropdown, as a user does."""
    target = tab.page.locator("label", has_text="Preset").first.get_attribute("for")
    tab.page.locator(f'[id="{target}"]').click()
    tab.page.get_by_role("option", name=name, exact=True).click()


@pytest.mark.parametrize("preset", TERRAIN_PRESETS)
def test_terrain_presets_walk(tab: Tab, preset: str) -> None:
    tab.play()
    choose_preset(tab, preset)
    spec = terrain_spec(params_for_preset(preset).ground)
    wait_until(lambda: tab.session.mirror.terrain.spec == spec, what=f"the {spec} ground")
    wait_until(lambda: tab.session.mirror.step_count >= 14 or tab.session.mirror.fall, timeout=30.0, what="14 steps")
    sim = tab.session.mirror
    assert sim.fall is None, f"{preset}: {sim.fall}"
    climb = TERRAIN_PRESETS[preset]
    assert climb * sim.climb() > 0.05 if climb else abs(sim.climb()) < 0.05
    tab.page.get_by_text("height climbed").wait_for()


def test_a_fresh_tab_on_stairs_shows_the_constraint_line(open_tab: Callable[..., Tab]) -> None:
    tab = open_tab()
    choose_preset(tab, "stairs up 4 cm")
    wait_until(lambda: tab.session.mirror.step_count >= 10, timeout=30.0, what="10 steps up the stairs")
    assert tab.session.mirror.fall is None and tab.session.page.scene.overlays is not None
    png = tab.page.screenshot()
    assert near_leg_pixels(png) > 100, "the near (orange) leg is not on screen"
    keep_screenshot(png, "screenshot-terrain.png")
    tab.page.close()
