"""Classroom hardening of the web app: hostile input, churn, a short soak, recordings, reach, bad command lines.

The long runs are scripts in benchmarks/ (JSON on stdout); here they run at CI size.
Network traffic only to 127.0.0.1.
"""

from __future__ import annotations

import asyncio
import json
import subprocess
import sys
import threading
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
import viser
from headless import Tab
from helpers import FRAME, ROOT, Downloads, Frames, page_session, shown_status

import app.__main__ as cli
from app.classroom.ghost import NONE, GhostTab
from app.page import actions as actions_module
from app.page import recording
from app.page.analysis import STEPS_SHOWN
from app.page.ground import GROUND_SLOTS
from app.page.session import Session
from app.server import App
from app.sim.memory import Releaser
from app.sim.scene_frame import TRAIL_SAMPLE, TRAIL_SECONDS

BENCHMARKS = ROOT / "benchmarks"


def run_script(name: str, *args: str, timeout: float = 240) -> dict:
    result = subprocess.run(
        [sys.executable, str(BENCHMARKS / name), *args], capture_output=True, text=True, timeout=timeout
    )
    report = json.loads(result.stdout)
    assert result.returncode == 0, (report, result.stderr[-3000:])
    return report


@pytest.mark.slow
def test_hostile_gui_updates_over_the_websocket_are_survived() -> None:
    report = run_script("fuzz_app.py", "--tabs", "2", "--inputs", "400", "--seed", "5")
    assert report["inputs_tried"] >= 400 and set(report["by_kind"]) >= {"Slider", "Dropdown", "Button"}
    assert report["faults"] == [] and report["gui_callback_errors"] == []
    assert all(line.startswith("walking") for line in report["recovered_walking"])
    assert report["garbage_tab_left_others_running"]
    assert any(notice.startswith("Ignored:") for notice in report["notice_examples"])


@pytest.mark.slow
def test_tabs_that_come_and_go_leave_nothing_running_behind() -> None:
    report = run_script("churn.py", "--cycles", "30")
    assert report["sessions_left"] == report["closed_sessions_still_running"] == 0
    assert report["closed_sessions_not_freed"] == 0
    assert (report["worker_simulations_with_witness"], report["worker_simulations_end"]) == (1, 0)
    assert report["recordings_kept"] == report["recordings_expected"] == 5
    assert report["threads_end"] <= report["threads_start"] + 2


@pytest.mark.slow
def test_a_short_soak_reports_memory_rates_and_real_time() -> None:
    report = run_script("soak_app.py", "--minutes", "0.4", "--clients", "2", "--sample", "8")
    assert report["threads_end"] <= report["threads_start"] + 2  # viser's thread pool grows on demand
    assert min(report["rtf_end"]) > 0 and min(report["scene_hz_end"]) > 0  # still walking and drawn at the end
    assert report["rss_mib_end"] < report["rss_mib_start"] + 60


@pytest.fixture
def files() -> Iterator[ThreadPoolExecutor]:
    with ThreadPoolExecutor(max_workers=1) as executor:
        yield executor


def recorded(
    server: viser.ViserServer, files: ThreadPoolExecutor, record_dir: Path | None, releaser: Releaser | None = None
) -> Session:
    return page_session(server, files, record_dir, releaser)


def test_a_recording_stops_at_its_limit_with_a_notice_and_is_kept_whole(
    server: viser.ViserServer, files: ThreadPoolExecutor, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(recording, "MAX_SECONDS", 0.5)
    releaser = Releaser(files)
    session = recorded(server, files, tmp_path / "new" / "recordings", releaser)
    frames = Frames(session)
    for _ in range(2):
        session.toggle_record(Downloads())  # type: ignore[arg-type]
        frames.run(1.0)
        assert session.recorder.recording is None
        assert "stopped by itself" in shown_status(session) and "0.5 s limit" in shown_status(session)
        files.submit(lambda: None).result(timeout=60)
    frames.run(FRAME)
    kept = sorted(p.name for p in (tmp_path / "new" / "recordings").iterdir())
    assert len(kept) == 8 and not [name for name in kept if name.startswith(".")]
    assert len({name.rsplit("-", 1)[0] for name in kept}) == 2  # Two stems: nothing overwritten.
    assert "kept on the server" in shown_status(session)
    files.submit(lambda: None).result(timeout=60)  # After the last delivery's request for a release.
    assert releaser.runs >= 1  # The deliveries gave their memory back through the Releaser they were given.


def test_a_recording_past_its_size_limit_stops(
    server: viser.ViserServer, files: ThreadPoolExecutor, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(recording, "MAX_MEGABYTES", 0.2)
    session = recorded(server, files, tmp_path)
    frames = Frames(session)
    session.toggle_record(None)
    frames.run(3.0)
    assert session.recorder.recording is None and "0.2 MB size limit" in shown_status(session)


def test_a_tab_closed_while_recording_keeps_the_recording_on_the_server(
    server: viser.ViserServer, files: ThreadPoolExecutor, tmp_path: Path
) -> None:
    session = recorded(server, files, tmp_path)
    frames = Frames(session)
    session.toggle_record(None)
    frames.run(0.5)
    session.close()
    files.submit(lambda: None).result(timeout=60)
    assert len(list(tmp_path.glob("*-shared-*-ticks.csv"))) == 1


def test_an_unwritable_record_dir_is_reported_and_the_browser_still_gets_its_files(
    server: viser.ViserServer, files: ThreadPoolExecutor, tmp_path: Path
) -> None:
    (tmp_path / "file").write_text("")
    session, browser = recorded(server, files, tmp_path / "file"), Downloads()
    frames = Frames(session)
    session.toggle_record(None)
    frames.run(0.3)
    session.toggle_record(browser)  # type: ignore[arg-type]
    frames.run(FRAME)
    files.submit(lambda: None).result(timeout=60)
    frames.run(FRAME)  # The file worker posts the outcome; the loop thread shows it.
    assert "failed" in shown_status(session) and session.error is None
    frames.run(0.3)
    assert session.mirror.time > 0.5


@pytest.mark.slow
def test_a_browser_can_only_address_its_own_robot() -> None:
    app = App(host="127.0.0.1", port=0)

    async def attack() -> None:
        victim, attacker = await Tab.open(app.url()), await Tab.open(app.url())
        await asyncio.gather(victim.pump(2.0), attacker.pump(2.0))
        assert victim.elements["v_d [m/s]"].uuid != attacker.elements["v_d [m/s]"].uuid
        for label, value in (("v_d [m/s]", 1.3), ("Pause", True), ("Robot version", "point-feet")):
            uuid = victim.elements[label].uuid
            await attacker.send({"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": value}})
        await attacker.update("v_d [m/s]", 0.9)  # The same message on its own slider does work.
        mine, theirs = (app.sessions[key] for key in sorted(app.sessions))  # The victim connected first.
        for _ in range(100):  # Until the attacker's own change has landed (a loaded CI machine is slow).
            await asyncio.gather(victim.pump(0.1), attacker.pump(0.1))
            if theirs.mirror.params.gait.v_d == 0.9:
                break
        assert (mine.mirror.params.gait.v_d, theirs.mirror.params.gait.v_d) == (0.6, 0.9)
        assert not mine.paused and mine.mirror.params.variant == "feet-ankle-control"
        assert victim.theme["show_share_button"] is False
        await attacker.close()
        await victim.close()

    try:
        asyncio.run(attack())
    finally:
        app.stop()


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (["--port", "abc"], "0-65535"),
        (["--port", "70000"], "between 0 and 65535"),
        (["--nope"], "--record-dir"),
        (["--record-dir", __file__], "is not a folder"),
        (["--record-dir", "/proc/no/such"], "cannot write recordings"),
        (["--workers", "0"], "1 or more"),
        (["--max-tabs", "two"], "1 or more"),
        (["--shards", "0"], "1 or more"),
        (["--shards", "2", "--shared"], "cannot be split over shards"),
        (["--scheduler", "tcp://127.0.0.1:1", "--port", "0", "--teacher-port", "0"], "did not start"),
    ],
)
def test_bad_command_lines_exit_2_with_one_line(args: list[str], names: str) -> None:
    result = subprocess.run([sys.executable, "-m", "app", *args], capture_output=True, text=True, timeout=30)
    assert result.returncode == 2 and result.stdout == ""
    assert result.stderr.count("\n") == 1 and names in result.stderr and "Traceback" not in result.stderr


def test_default_bind_is_local_and_all_interfaces_are_announced(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    assert cli.parse_args([]).host == "127.0.0.1"
    assert cli.parse_args([]).record_dir == Path("recordings")

    class Server:
        def sleep_forever(self) -> None:
            raise KeyboardInterrupt

    class FakeApp:
        """Stands in for App: nothing listens, so nothing is exposed to the network."""

        def __init__(self, **kwargs: object) -> None:
            self.port, self.server, self.lan, self.teacher = 8080, Server(), kwargs.get("lan"), None

        def url(self, host: str | None = None) -> str:
            return f"http://{host}:{self.port}"

        def class_url(self) -> str:
            return self.url(str(self.lan))

        def stop(self) -> None:
            pass

    monkeypatch.setattr(cli, "App", FakeApp)
    monkeypatch.setattr(cli, "host_address", lambda text: text)
    cli.main(["--host", "0.0.0.0", "--record-dir", str(tmp_path)])
    out = capsys.readouterr().out
    assert "Anyone on this network can open http://" in out and str(tmp_path) in out


def test_long_runs_keep_every_buffer_bounded(server: viser.ViserServer, files: ThreadPoolExecutor) -> None:
    session = recorded(server, files, Path("unused"))
    frames = Frames(session)
    session.set_speed(2.0)
    frames.run(15.0)  # 30 simulated seconds
    assert session.mirror.fall is None and session.mirror.time > 29.0
    assert len(session.mirror.steps) <= STEPS_SHOWN
    assert session.page.plots._velocity._count == session.page.plots._velocity._data.shape[1] == 200
    overlays = session.page.scene.overlays
    assert overlays is not None and len(overlays.trail.points) < TRAIL_SECONDS / TRAIL_SAMPLE  # segments shown
    assert len(session.page.scene._ground._chunks) <= GROUND_SLOTS and len(session.clock._history) <= 2 / FRAME + 2


def test_a_click_storm_on_record_builds_no_files(
    server: viser.ViserServer, files: ThreadPoolExecutor, tmp_path: Path
) -> None:
    session = recorded(server, files, tmp_path)
    frames = Frames(session)
    for _ in range(20):
        session.toggle_record(None)
    frames.run(FRAME)
    files.submit(lambda: None).result(timeout=60)
    assert session.recorder.recording is None and list(tmp_path.iterdir()) == []
    assert "Recording dropped: shorter than 0.2 s" in shown_status(session)
    assert server._websock_server._record_handles == []  # No dropped replay is fed for good.


@pytest.mark.slow
def test_a_reset_after_a_storm_of_input_holds_on_the_first_click() -> None:
    """Everything sent before Reset acts before it: no queued push or slider lands on the new run."""
    app = App(host="127.0.0.1", port=0, workers=1)
    stream: list[object] = []

    async def storm() -> None:
        tab = await Tab.open(app.url())
        for _ in range(60):
            await tab.pump(0.5)
            if tab.sim_time is not None and tab.sim_time > 0.5:
                break
        (session,) = app.sessions.values()
        v_d = next(label for label in tab.elements if label.startswith("v_d"))
        prepare = session.prepare

        def recorded(now: float, wall_dt: float) -> tuple:
            commands = prepare(now, wall_dt)
            stream.extend(commands)
            return commands

        session.prepare = recorded  # type: ignore[method-assign]
        versions = tab.elements["Robot version"].options
        for i in range(150):  # Each version change restarts the run and moves every slider from the server.
            await tab.update("Robot version", versions[i % len(versions)])
            await tab.update("Push the torso", "push forward ▶")
            await tab.update(v_d, 0.3 + 0.01 * (i % 50))
        await tab.update("Robot version", "feet-ankle-control")
        await tab.click("Reset")
        await tab.pump(0.5)
        for _ in range(60):  # Until the new run has walked 2 s (a loaded machine runs slower than real time).
            await tab.pump(0.5)
            if session.mirror.time >= 2.0:
                break
        await tab.close()
        assert session.mirror.fall is None and session.error is None and session.mirror.step_count >= 3

    try:
        asyncio.run(storm())
    finally:
        app.stop()
    kinds = [type(command).__name__ for command in stream]
    last_reset = len(kinds) - 1 - kinds[::-1].index("Reset")
    assert kinds.count("Push") == 150 and "Push" not in kinds[last_reset:]
    assert "SetParams" not in kinds[last_reset:]


def test_tabs_that_close_together_share_one_collection() -> None:
    started, release = threading.Event(), threading.Event()
    with ThreadPoolExecutor(max_workers=1) as files:
        files.submit(lambda: (started.set(), release.wait(10)))  # The file worker is busy for now.
        started.wait(10)
        releaser = Releaser(files)
        for _ in range(40):  # A class leaves at once.
            releaser.request()
        release.set()
    assert releaser.runs == 1


def test_a_locked_or_hidden_run_folder_holds_every_way_in(server: viser.ViserServer, files: ThreadPoolExecutor) -> None:
    session = recorded(server, files, None)
    frames = Frames(session)
    for hidden, locked in ((frozenset(), frozenset({"Run", "Gait"})), (frozenset({"Run", "Gait"}), frozenset())):
        session.page.controls.arrange(hidden, locked)  # button groups (Speed, Push) cannot be disabled in viser
        assert session.page.controls.locked("Run") and session.page.controls.locked("Gait")
        assert session.page.controls.reset.disabled and session.page.controls.folders["Run"].visible == (not hidden)
        run = session.runs.number
        atlas = session.page.atlas
        atlas._load(atlas.x[1][0], atlas.y[1][0])  # the Atlas tab's cell: Gait values and a restart
        frames.run(FRAME)
        assert session.runs.number == run and "locked" in shown_status(session)
    session.page.controls.arrange(frozenset(), frozenset())
    assert not session.page.controls.locked("Run")


def test_a_ghost_needs_run_unlocked_and_none_comes_after_its_tab_closed(
    server: viser.ViserServer, files: ThreadPoolExecutor
) -> None:
    session = recorded(server, files, None)
    frames = Frames(session)
    tab = GhostTab(server.gui, session, server.scene, frames.loop)
    session.page.controls.arrange(frozenset(), frozenset({"Run"}))
    tab.choose("thesis")
    assert tab.ghost is None and tab.law.value == NONE and "Run folder is locked" in shown_status(session)
    session.page.controls.arrange(frozenset(), frozenset())
    tab.choose("thesis")
    frames.run(FRAME)
    assert tab.ghost is not None and frames.loop.capacity.tabs == 1  # a ghost is no browser tab
    tab.close()
    tab.show("raibert")  # a choice still queued when the tab closed
    assert tab.ghost is None and list(frames.loop.sessions()) == [session.key]


def test_a_flood_of_restarts_runs_one_a_frame_and_the_queue_is_bounded(
    server: viser.ViserServer, files: ThreadPoolExecutor, monkeypatch: pytest.MonkeyPatch
) -> None:
    session = recorded(server, files, None)
    session.prepare(0.0, 0.0)  # the first run's start
    for _ in range(5):
        session.reset()
    session.toggle_pause()
    counts = [sum(type(c).__name__ == "Reset" for c in session.prepare(0.0, 0.0)) for _ in range(6)]
    assert counts == [1, 1, 1, 1, 1, 0] and session.paused
    monkeypatch.setattr(actions_module, "MAX_QUEUED", 3)
    for _ in range(10):
        session.toggle_pause()
    session.call_soon(lambda: None)  # the server's own actions are never dropped
    assert len(session.actions) == 4


def test_a_new_recording_waits_for_the_last_ones_files_and_a_restart_keeps_its_browser(
    server: viser.ViserServer, files: ThreadPoolExecutor
) -> None:
    session = recorded(server, files, None)
    frames = Frames(session)
    browser = Downloads()
    session.toggle_record(browser)  # type: ignore[arg-type]
    frames.run(0.5)
    session.reset()  # the shared panel's restart goes on recording for the same browser
    frames.run(0.5)
    assert session.recorder.recording is not None and session.recorder.recording.client is browser
    started, release = threading.Event(), threading.Event()
    files.submit(lambda: (started.set(), release.wait(10)))  # the file worker is busy
    started.wait(10)
    session.toggle_record(browser)  # type: ignore[arg-type]
    session.toggle_record(browser)  # type: ignore[arg-type]
    frames.run(FRAME)
    assert session.recorder.recording is None and "still on their way" in shown_status(session)
    release.set()
    files.submit(lambda: None).result(timeout=60)
    frames.run(FRAME)
    assert len(browser.files) == 8  # both recordings' files (4 each), the second once the first's were built


def test_a_notice_shows_a_links_markup_as_text(server: viser.ViserServer, files: ThreadPoolExecutor) -> None:
    session = recorded(server, files, None)
    session.say(lambda t: 'Ignored: hide=<img src=x onerror="alert(1)"> **bold**')
    text = shown_status(session)
    assert "<img" not in text and "&lt;img" in text and "**bold**" in text
