"""Page load to first frame, and slider to effect, in headless Chromium (Debian's /usr/bin/chromium).

Serves the app in this process on a free port, opens the page with Playwright, and
times: the page load until the status of the first simulated frame is on screen;
then, REPEATS times, a key press on the v_d slider until the simulation uses the new
value and until the page shows it, and apart the server's share: from the slider's
message reaching the session to the simulation using it. JSON on stdout (milliseconds).
Headless Chromium renders WebGL in software, so its own input handling takes most of
the key-press figures.

    python benchmarks/browser_latency.py [--repeats 10]
"""

from __future__ import annotations

import argparse
import contextlib
import json
import re
import statistics
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

from playwright import sync_api

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from app.server import App

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--no-first-run"]


class Watch:
    """Notes, on its own thread, when a value read from the server changes (Playwright calls block for long)."""

    def __init__(self, read: Callable[[], object]) -> None:
        self.changes: list[tuple[float, object]] = []
        self._read, self._stop = read, threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        last = None
        while not self._stop.is_set():
            if (value := self._read()) != last:
                last = value
                self.changes.append((time.perf_counter(), value))
            time.sleep(0.0005)

    def when(self, value: object, after: float, timeout: float = 20.0) -> float:
        """The first time at or after ``after`` the value read was ``value``."""
        deadline = time.perf_counter() + timeout
        while time.perf_counter() < deadline:
            found = [t for t, v in list(self.changes) if v == value and t >= after]
            if found:
                return found[0]
            time.sleep(0.001)
        raise TimeoutError(f"no {value!r}")

    def stop(self) -> None:
        self._stop.set()
        self._thread.join()


def summary(samples: list[float]) -> dict[str, float]:
    ms = [s * 1000 for s in samples]
    return {"min": round(min(ms)), "median": round(statistics.median(ms)), "max": round(max(ms))}


def measure(repeats: int) -> dict:
    app = App(host="127.0.0.1", port=0)
    try:
        with sync_api.sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=CHROMIUM, headless=True, args=ARGS)
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            start = time.perf_counter()
            page.goto(app.url())
            page.get_by_text(re.compile(r"t = \d+\.\d\d s")).first.wait_for(timeout=30000)
            first_frame = time.perf_counter() - start
            (session,) = app.sessions.values()
            arrived: list[tuple[float, float | str]] = []
            set_param = session.set_param

            def timed_set_param(name: str, value: float | str) -> None:
                arrived.append((time.perf_counter(), value))
                set_param(name, value)

            session.set_param = timed_set_param  # type: ignore[method-assign]
            label = page.locator("label", has_text="v_d").first.get_attribute("for")
            thumb = page.locator(f'[id="{label}"] [role="slider"]')
            thumb.focus()
            to_sim, to_page, server = [], [], []
            watch = Watch(lambda: session.mirror.params.gait.v_d)
            for i in range(repeats):
                key, v_d = ("End", 1.5) if i % 2 == 0 else ("Home", -1.5)
                arrived.clear()
                pressed = time.perf_counter()
                thumb.press(key)
                applied = watch.when(v_d, pressed)
                to_sim.append(applied - pressed)
                server.append(applied - next(t for t, value in arrived if value == v_d))
                shown = f"v_d = {v_d:.2f} m/s:"
                page.wait_for_function("t => document.body.innerText.includes(t)", arg=shown, polling=5)
                to_page.append(time.perf_counter() - pressed)
            watch.stop()
            browser.close()
    finally:
        app.stop()
    return {
        "page_load_to_first_frame_ms": round(first_frame * 1000),
        "slider_to_simulation_ms": summary(to_sim),
        "slider_to_page_ms": summary(to_page),
        "server_message_to_simulation_ms": summary(server),
        "repeats": repeats,
        "note": "to_page: until the page's status shows the new v_d (it refreshes every 0.25 s)",
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=10, help="slider key presses to time")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be >= 1")
    with contextlib.redirect_stdout(sys.stderr):  # viser's banner: stdout is for the JSON
        report = measure(args.repeats)
    json.dump(report, sys.stdout, indent=2)
    print()


if __name__ == "__main__":
    main()
