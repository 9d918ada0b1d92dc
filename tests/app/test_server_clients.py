"""Headless clients (the load benchmark) come and go: each gets a live robot, and leaves nothing behind."""

from __future__ import annotations

import collections
import json
import re
import subprocess
import sys
import threading
import time
import types
from collections.abc import Iterator

import pytest
import viser
from helpers import ROOT

import app.lab as lab_module
import app.server as server_module
from app.server import App
from app.viser_internals import send_at_once

pytestmark = pytest.mark.slow  # servers, processes or a cluster of their own

BENCHMARK = ROOT / "benchmarks" / "load_clients.py"


@pytest.fixture(scope="module")
def app() -> Iterator[App]:
    app = App(host="127.0.0.1", port=0)
    yield app
    app.stop()


def run_benchmark(app: App, clients: int, seconds: float = 3.0, warmup: float = 1.5) -> dict:
    args = ["--url", app.url(), "--clients", str(clients), "--seconds", str(seconds), "--warmup", str(warmup)]
    result = subprocess.run([sys.executable, str(BENCHMARK), *args], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def test_each_client_gets_its_own_robot_and_is_torn_down(app: App) -> None:
    for _ in range(2):  # The second round checks that the first left a clean server.
        report = run_benchmark(app, clients=3)
        assert [c["error"] for c in report["per_client"]] == [None] * 3
        assert report["min_scene_hz"] > 0 and report["min_rtf"] > 0  # every robot walks, drawn (rates: the benchmark)
        deadline = time.monotonic() + 10.0
        while app.sessions and time.monotonic() < deadline:
            time.sleep(0.05)
        assert app.sessions == {}


def test_a_tab_beyond_max_tabs_is_told_the_class_is_full_and_the_others_run() -> None:
    app = App(host="127.0.0.1", port=0, workers=1, max_tabs=2)
    try:
        report = run_benchmark(app, clients=3)
    finally:
        app.stop()
    assert report["told_full"] == 1 and [c["error"] for c in report["per_client"]] == [None] * 3
    served = [c for c in report["per_client"] if not c["told_full"]]
    assert len(served) == 2 and all(c["rtf"] > 0 for c in served)
    assert report["told_at_capacity"] == 0


def test_a_tab_whose_view_falls_below_20_frames_a_second_is_told_so(monkeypatch: pytest.MonkeyPatch) -> None:
    throttled: list[int] = []

    def send_slowly_to_the_first(server: viser.ViserServer, client: viser.ClientHandle) -> None:
        if not throttled:  # The first tab's sender waits 0.1 s after each send: at most 10 sends a second.
            throttled.append(client.client_id)
            send_at_once(server, client, wait=0.1)
        else:
            send_at_once(server, client)

    drawn: collections.Counter[int] = collections.Counter()  # frames drawn, by session
    draw_frame = lab_module.Session._draw_frame

    def count(session: lab_module.Session, now: float) -> None:
        drawn[id(session)] += 1
        draw_frame(session, now)

    monkeypatch.setattr(server_module, "send_at_once", send_slowly_to_the_first)
    monkeypatch.setattr(lab_module.Session, "_draw_frame", count)
    app = App(host="127.0.0.1", port=0, workers=1)
    started = time.monotonic()
    try:
        report = run_benchmark(app, clients=2, seconds=4.0, warmup=3.0)
    finally:
        app.stop()
    seconds = time.monotonic() - started
    slow, other = sorted(report["per_client"], key=lambda c: c["scene_hz"])
    assert slow["scene_hz"] < 12 and slow["rtf"] > 0.9  # What the browser got; the robot kept its pace.
    # The loop skips the frames its sender could not take: the slow tab was drawn little more often than sent.
    assert min(drawn.values()) < 12 * seconds, (drawn, seconds)
    told = re.fullmatch(r"this view shows ([0-9]+) frames a second", slow["slow_view_notice"] or "")
    assert told is not None and int(told.group(1)) < 20, slow
    if other["scene_hz"] >= 25:  # The machine kept up with the other tab: it is told nothing.
        assert other["slow_view_notice"] is None
    assert report["told_slow_view"] == 1 + (other["slow_view_notice"] is not None)


def test_tabs_connecting_together_build_their_panels_one_at_a_time(monkeypatch: pytest.MonkeyPatch) -> None:
    building, most = [0], [0]
    lock = threading.Lock()

    class CountedSession(lab_module.Session):
        def __init__(self, *args: object, **kwargs: object) -> None:
            with lock:
                building[0] += 1
                most[0] = max(most[0], building[0])
            time.sleep(0.05)  # A slow build: others connecting meanwhile must wait their turn.
            try:
                super().__init__(*args, **kwargs)
            finally:
                with lock:
                    building[0] -= 1

    monkeypatch.setattr(lab_module, "Session", CountedSession)
    server = App(host="127.0.0.1", port=0, workers=1)
    try:
        report = run_benchmark(server, clients=4)
    finally:
        server.stop()
    assert [c["error"] for c in report["per_client"]] == [None] * 4
    assert all(c["rtf"] > 0 for c in report["per_client"])
    assert most[0] == 1


def test_a_tab_that_closed_before_its_turn_gets_no_panel(monkeypatch: pytest.MonkeyPatch) -> None:
    built: list[object] = []
    monkeypatch.setattr(lab_module, "Session", lambda *args, **kwargs: built.append(args))
    server = App(host="127.0.0.1", port=0, workers=1, max_tabs=1)
    try:
        gone = types.SimpleNamespace(client_id=10**6)  # Not among the server's clients: it has left.
        server._connect(gone)  # type: ignore[arg-type]
        assert built == [] and server._admitted == set() and server.sessions == {}
    finally:
        server.stop()


def test_the_benchmark_rejects_bad_arguments() -> None:
    result = subprocess.run([sys.executable, str(BENCHMARK), "--clients", "0"], capture_output=True, text=True)
    assert result.returncode == 2
    assert "error:" in result.stderr
