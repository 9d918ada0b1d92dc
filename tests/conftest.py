"""Fixtures the test files share; helpers.py holds the plain functions and classes.

The browser tests drive Debian's /usr/bin/chromium (never a downloaded browser): they skip
without it, except in CI (CI=true), where they must run. The load benchmarks' headless
client (benchmarks/headless.py) is importable as `headless`. Every test that takes the
`browser` fixture, directly or through another, is marked `browser`. A module that asks for
`app` and `open_page` gets the whole app, its teacher's page included, and opens tabs of it.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator

import pytest
import viser
from helpers import CHROMIUM, CHROMIUM_ARGS, DESKTOP, wait_until
from playwright import sync_api

from app.page.session import Session
from app.server import App

OpenPage = Callable[..., tuple[sync_api.Page, Session | None]]
"""``open_page(url, viewport=DESKTOP, locale="en-US")``: the page, and the student session it got (None for the
teacher's page)."""


@pytest.fixture
def server() -> Iterator[viser.ViserServer]:
    """A viser server on a free port of this machine, which needs no browser."""
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield server
    server.stop()


@pytest.fixture(scope="module")
def browser() -> Iterator[sync_api.Browser]:
    """Headless Debian chromium."""
    if not CHROMIUM.exists():
        if os.environ.get("CI") == "true":
            pytest.fail(f"CI=true but {CHROMIUM} is missing: the browser tests must run in CI", pytrace=False)
        pytest.skip(f"{CHROMIUM} is missing (apt-get install chromium)")
    with sync_api.sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=str(CHROMIUM), headless=True, args=CHROMIUM_ARGS)
        yield browser
        browser.close()


@pytest.fixture(scope="module")
def app() -> Iterator[App]:
    """The app in this process, with its teacher's page, for a module's tests."""
    app = App(host="127.0.0.1", port=0, teacher_port=0)
    yield app
    app.stop()


@pytest.fixture(scope="module")
def open_page(app: App, browser: sync_api.Browser) -> OpenPage:
    """Open a URL of ``app`` in a fresh context, with a viewport and a browser ``locale`` (`OpenPage`). Close it
    when done (``page.context.close()``): software WebGL draws every open page."""

    def open_page(
        url: str, viewport: dict[str, int] = DESKTOP, locale: str = "en-US"
    ) -> tuple[sync_api.Page, Session | None]:
        known = set(app.sessions)
        context = browser.new_context(viewport=viewport, locale=locale)
        context.set_default_timeout(90_000)
        page = context.new_page()
        page.goto(url)
        if app.teacher is not None and url == app.teacher.url():
            page.get_by_role("button", name="Send my setup to all").wait_for()
            return page, None
        page.locator(".uplot").first.wait_for(state="attached")
        wait_until(lambda: set(app.sessions) - known, 30, "a session for the new tab")
        (key,) = set(app.sessions) - known
        return page, app.sessions[key]

    return open_page


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Mark the tests that drive the browser, so that `-m "not browser"` leaves them out."""
    for item in items:
        if "browser" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.browser)
