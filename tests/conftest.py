"""Fixtures the test files share; helpers.py holds the plain functions and classes.

The browser tests drive Debian's /usr/bin/chromium (never a downloaded browser): they skip
without it, except in CI (CI=true), where they must run. The load benchmarks' headless
client (benchmarks/headless.py) is importable as `headless`.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
import viser
from helpers import CHROMIUM, CHROMIUM_ARGS
from playwright import sync_api

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))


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
