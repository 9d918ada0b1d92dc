"""Fixtures the test files share; helpers.py holds the plain functions and classes.

The browser tests drive Debian's /usr/bin/chromium (never a downloaded browser): they skip
without it, except in CI (CI=true), where they must run. The load benchmarks' headless
client (benchmarks/headless.py) is importable as `headless`. Every test that takes the
`browser` fixture, directly or through another, is marked `browser`.
"""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest
import viser
from helpers import CHROMIUM, CHROMIUM_ARGS
from playwright import sync_api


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


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Mark the tests that drive the browser, so that `-m "not browser"` leaves them out."""
    for item in items:
        if "browser" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.browser)
