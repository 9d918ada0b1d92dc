"""The two live charts draw on every load, also the first tab of a freshly started server (headless Chromium).

A chart that viser built before its first data arrived used to stay blank for good
(app.page.plots explains why); the first tab of a fresh server, whose worker is still
starting, was the one that lost that race.
"""

from __future__ import annotations

import re
import time

from helpers import CHART_PIXELS, LINE_PIXELS, SMALL_VIEWPORT
from playwright import sync_api

from app.server import App

SERVERS = 3
"""Fresh servers started; each gets a first load and a second one (a reload)."""
DRAWN_WITHIN = 5.0
"""Seconds from the page's first simulated frame until both charts show lines."""


def seconds_until_both_charts_draw(page: sync_api.Page) -> float:
    """From the first simulated frame on the page until both charts have lines (inf: not within the limit)."""
    page.get_by_text(re.compile(r"t = \d+\.\d\d s")).first.wait_for(timeout=60_000)
    shown = time.perf_counter()
    while (waited := time.perf_counter() - shown) < DRAWN_WITHIN:
        pixels = page.evaluate(CHART_PIXELS)
        if len(pixels) >= 2 and min(pixels) >= LINE_PIXELS:  # the two live charts (and a small screen's own)
            return waited
        page.wait_for_timeout(50)
    return float("inf")


def test_both_charts_draw_on_the_first_and_second_load_of_fresh_servers(browser: sync_api.Browser) -> None:
    waits: list[tuple[int, str, float]] = []
    for server in range(SERVERS):
        app = App(host="127.0.0.1", port=0, workers=1)
        try:
            page = browser.new_page(viewport=SMALL_VIEWPORT)
            page.goto(app.url())
            waits.append((server, "first load", seconds_until_both_charts_draw(page)))
            page.reload()
            waits.append((server, "second load", seconds_until_both_charts_draw(page)))
            page.close()
        finally:
            app.stop()
    assert all(wait <= DRAWN_WITHIN for *_, wait in waits), waits
