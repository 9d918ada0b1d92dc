"""The web app's real-time loop and sessions, driven without a browser (frames with a fake clock)."""

from __future__ import annotations

import csv
import dataclasses
import io
import math
import subprocess
import sys
import urllib.request
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
import viser
from helpers import FRAME, Downloads, Frames, page_session, shown_status

from app.page.controls import PUSH_MAX
from app.page.folders import PARAMS
from app.page.session import AUTO_RESET_AFTER, LOST_RECENT, Session
from app.page.status import status_text
from app.sim.loop import MAX_LAG, RealTimeLoop, SimClock
from app.sim.scene_frame import CAPTURE_RGB, COMMANDED_RGB, LANDED_RGB, LEG_RGB, PREDICTED_RGB
from app.sim.workers import InProcessRunner
from biped.lipm import orbital_energy
from biped.params import PARAM_SPECS
from biped.report import VELOCITY_TITLE


def marks(node: viser.LineSegmentsHandle, rgb: tuple[int, int, int]) -> np.ndarray:
    """The segments of a merged overlay node drawn in this colour."""
    return node.points[(node.colors[:, 0] == rgb).all(axis=1)]


@pytest.fixture(scope="module")
def files() -> Iterator[ThreadPoolExecutor]:
    with ThreadPoolExecutor(max_workers=1) as executor:
        yield executor


@pytest.fixture
def make_session(files: ThreadPoolExecutor) -> Iterator[Callable[[], Session]]:
    """Makes sessions in the shared scene of their own server, which needs no browser."""
    servers: list[viser.ViserServer] = []

    def make() -> Session:
        servers.append(viser.ViserServer(host="127.0.0.1", port=0, verbose=False))
        return page_session(servers[-1], files)

    yield make
    for server in servers:
        server.stop()


@pytest.fixture
def session(make_session: Callable[[], Session]) -> Session:
    return make_session()


def test_clock_runs_the_ticks_the_wall_clock_owes() -> None:
    clock = SimClock(0.01)
    assert clock.due(0.1, 1.0) == 10
    assert [clock.due(0.004, 1.0) for _ in range(5)] == [0, 0, 1, 0, 1]
    assert clock.due(0.1, 0.5) == 5


def test_clock_drops_a_backlog_instead_of_catching_up() -> None:
    clock = SimClock(0.01)
    assert clock.due(5.0, 1.0) == round(MAX_LAG / 0.01)
    assert clock.due(0.0, 1.0) == 0
    assert clock.dropped == pytest.approx(5.0 - round(MAX_LAG / 0.01) * 0.01)  # What the run lost, kept.
    clock.clear()
    assert clock.dropped > 4.0


def test_real_time_factor_falls_below_one_when_frames_are_late() -> None:
    clock, now = SimClock(0.01), 0.0
    for _ in range(20):
        now += 0.3  # Each frame takes 0.3 s of wall time; at most MAX_LAG of it is simulated.
        clock.record(now, clock.due(0.3, 1.0) * 0.01)
    assert clock.real_time_factor == pytest.approx(MAX_LAG / 0.3, rel=0.05)


class Work:
    """A session whose update takes ``seconds`` of a fake wall clock (and ``elsewhere`` more of CPU)."""

    key = 1
    browser = True

    def __init__(self) -> None:
        self.now, self.seconds, self.cpu, self.elsewhere = 0.0, 0.0, 0.0, 0.0

    def prepare(self, now: float, wall_dt: float) -> tuple[()]:
        self.now += self.seconds
        self.cpu += self.seconds + self.elsewhere  # The process's CPU: this frame's, and another thread's.
        return ()

    def draw(self, now: float) -> None:
        pass

    def receive(self, result: object) -> None:
        pass

    def fail(self, error: Exception) -> None:
        raise AssertionError(error)


def test_loop_lowers_its_frame_rate_under_load_and_recovers() -> None:
    work = Work()
    loop: RealTimeLoop[Work] = RealTimeLoop(
        frame_hz=30.0, min_frame_hz=8.0, target_frame_hz=25.0, clock=lambda: work.now, cpu_clock=lambda: work.cpu
    )
    loop.add("work", work)
    work.seconds = 1 / 30  # A whole 30 Hz frame period of work: 25 Hz has room for it.
    for _ in range(100):
        loop.run_once()
    assert loop.period == pytest.approx(1 / 25, rel=0.021)
    work.seconds = 1 / 12  # More than a 25 Hz frame: the scene gives way, down to what the work allows.
    for _ in range(100):
        loop.run_once()
    assert loop.period == pytest.approx(1 / 12, rel=0.021)
    work.seconds = 0.1 / 30
    for _ in range(100):
        loop.run_once()
    assert loop.period == pytest.approx(1 / 30)
    work.elsewhere = 1 / 12  # Little work in the loop, but viser's sender uses the process's CPU meanwhile.
    for _ in range(100):
        loop.run_once()
    assert loop.period == pytest.approx(1 / 12 + 0.1 / 30, rel=0.021)


def test_loop_slows_while_viser_has_not_sent_the_last_frame_and_recovers() -> None:
    unsent = [1]  # Tabs whose last frame viser's sender has not taken yet (one tab here).
    idle = Work()
    loop: RealTimeLoop[Work] = RealTimeLoop(
        clock=lambda: idle.now, cpu_clock=lambda: idle.cpu, behind=lambda: unsent[0]
    )
    loop.add("idle", idle)
    for _ in range(100):
        loop.run_once()
    assert loop.period > 3 / 30  # No work, but the browsers fall behind: frames come slower.
    unsent[0] = 0
    for _ in range(100):
        loop.run_once()
    assert loop.period == pytest.approx(1 / 30)  # Sent: back to the full frame rate.


def test_late_frames_make_every_status_say_the_server_is_at_capacity(
    make_session: Callable[[], Session], capsys: pytest.CaptureFixture[str]
) -> None:
    sessions = [make_session() for _ in range(2)]
    frames = Frames(sessions[0])
    for session in sessions:
        session._capacity = frames.loop.capacity  # As the server gives every session its loop's.
    frames.loop.add(sessions[1].key, sessions[1])
    frames.run(2.0)
    assert frames.loop.capacity.message() is None and "capacity" not in shown_status(sessions[1])
    frames.run(6.0, frame=0.3)  # Each frame takes 0.3 s of wall time: only MAX_LAG of it is simulated.
    assert frames.loop.capacity.real_time_factor == pytest.approx(MAX_LAG / 0.3)
    line = "**server at capacity: 2 tabs, running at 0.6"
    assert all(shown_status(session).startswith(line) for session in sessions)
    assert capsys.readouterr().err.count("server at capacity: 2 tabs") == 1  # Once a minute in the log.
    frames.run(8.0)
    assert frames.loop.capacity.message() is None


def test_session_keeps_pace_with_the_wall_clock_at_each_speed(session: Session) -> None:
    frames = Frames(session)
    frames.run(1.0)
    assert session.mirror.time == pytest.approx(1.0, abs=0.011)
    session.set_speed(0.25)
    frames.run(2.0)
    assert session.mirror.time == pytest.approx(1.5, abs=0.011)
    assert session.clock.real_time_factor == pytest.approx(0.25, rel=0.05)


def test_a_slider_change_reaches_the_simulation_at_the_next_tick(session: Session) -> None:
    frames = Frames(session)
    frames.run(0.5)
    session.set_param("v_d", 1.2)
    session.set_param("strategy", "raibert")
    frames.run(FRAME)
    assert session.mirror.params.gait.v_d == 1.2
    assert session.mirror.params.gait.strategy == "raibert"
    assert session.mirror.last_tick is not None and session.mirror.last_tick.v_d == 1.2
    assert "raibert law aims v_d at the mean speed" in shown_status(session)


def test_the_status_says_in_one_line_what_the_robot_cannot_do(session: Session) -> None:
    frames = Frames(session)
    frames.run(0.5)
    assert "Not possible" not in shown_status(session)
    session.set_param("h_c", 1.3)  # above the leg's reach with a bent knee: it applies at the next step
    frames.run(1.0)
    assert session.mirror.params.gait.h_c == 1.3
    (line,) = [line for line in shown_status(session).split("\n\n") if "Not possible" in line]
    assert line.startswith("**Not possible for this robot:** h_c 1.30 m is above what the leg reaches")


def test_x0_waits_for_reset_and_reset_restarts_the_same_run(session: Session) -> None:
    frames = Frames(session)
    frames.run(1.0)
    first = session.mirror.view.poses
    session.set_param("x0", 0.25)
    frames.run(FRAME)
    assert "applies at the next **Reset**" in shown_status(session)
    session.reset()
    frames.run(FRAME)
    assert session.mirror.params.gait.x0 == 0.25
    assert session.mirror.time == pytest.approx(0.03, abs=0.011)
    session.set_param("x0", 0.173)
    session.reset()
    frames.run(1.0)
    assert session.mirror.view.poses == first


def test_pause_stops_time_and_step_advances_one_tick(session: Session) -> None:
    frames = Frames(session)
    frames.run(0.5)
    session.toggle_pause()
    frames.run(0.5)
    paused_at = session.mirror.time
    frames.run(0.5)
    assert session.mirror.time == paused_at
    session.step_once()
    frames.run(FRAME)
    assert session.mirror.time == pytest.approx(paused_at + session.clock.control_dt)
    assert "paused" in shown_status(session)


def test_any_panel_value_is_survived_and_a_fall_is_not_an_error(session: Session) -> None:
    frames = Frames(session)
    for name in PARAMS:
        spec = PARAM_SPECS[name]
        for value in spec.choices or (spec.lo, spec.hi):
            session.choose()
            session.set_param(name, value)
            session.reset()
            frames.run(0.5)
            assert session.error is None, (name, value, session.error)


def test_presets_versions_and_defaults_set_sliders_and_restart(session: Session) -> None:
    frames = Frames(session)
    frames.run(0.5)
    session.choose(preset="thesis-x0-0.25")
    frames.run(FRAME)
    assert session.mirror.params.gait.x0 == 0.25
    assert session.page.controls.inputs["x0"].value == 0.25
    assert session.page.controls.inputs["strategy"].value == session.mirror.params.gait.strategy == "thesis"
    assert session.mirror.time < 0.05
    session.choose(variant="point-feet")
    frames.run(FRAME)
    assert session.mirror.params.variant == "point-feet"
    assert "left/foot" not in session.mirror.body_sizes()
    session.set_param("kp_knee", 150.0)
    session.choose()
    frames.run(FRAME)
    assert session.mirror.params.gains.kp_knee == session.page.controls.inputs["kp_knee"].value != 150.0


def test_a_sliders_thesis_mark_is_the_robot_versions_value(session: Session) -> None:
    def mark(name: str) -> tuple[float, str | None]:
        (only,) = session.page.controls.inputs[name]._impl.props._marks
        return only.value, only.label

    assert mark("x0") == (0.173, "thesis") and mark("kp_hip") == (48.5, "thesis")
    session.choose(variant="point-feet")
    Frames(session).run(FRAME)
    assert mark("x0") == (0.25, "thesis") and mark("kp_hip") == (21.0, "tuned")  # point feet's own, default law


def test_a_setup_carries_what_a_link_set_off_the_panel(make_session: Callable[[], Session]) -> None:
    first, second = make_session(), make_session()
    first.load("feet-ankle-control", {"mu": 0.5, "motor": "box2d", "v_d": 0.7})  # a link's values
    Frames(first).run(FRAME)
    variant, values = first.setup()
    assert values["mu"] == 0.5 and values["motor"] == "box2d" and "dt" not in values  # only what differs
    second.load(variant, values)  # a teacher's "send setup"
    Frames(second).run(FRAME)
    assert second.mirror.params == first.mirror.params
    first.choose(variant="point-feet")  # a version chosen on the panel brings its own defaults back
    Frames(first).run(FRAME)
    assert "mu" not in first.setup()[1] and first.mirror.params.robot.mu == PARAM_SPECS["mu"].default


def test_a_fall_is_reported_and_auto_reset_restarts(session: Session) -> None:
    frames = Frames(session)
    session.set_param("kp_hip", 0.0)  # The legs fold within a few seconds.
    while session.mirror.fall is None and session.mirror.time < 5.0:
        frames.run(FRAME)
    fell_at = frames.now
    assert session.mirror.fall is not None
    assert f"fell at step {session.mirror.fall.steps}" in shown_status(session)
    assert "Reset" in shown_status(session)
    session.set_param("kp_hip", 48.5)
    session.set_auto_reset(True)
    while session.mirror.fall is not None and frames.now < fell_at + 5.0:
        frames.run(FRAME)
    assert frames.now - fell_at == pytest.approx(AUTO_RESET_AFTER, abs=0.1)
    assert session.mirror.time < 0.05


def test_recording_delivers_csv_report_and_3d_replay(session: Session, files: ThreadPoolExecutor) -> None:
    frames, browser = Frames(session), Downloads()
    session.toggle_record(None)
    frames.run(1.5)
    session.toggle_record(browser)  # type: ignore[arg-type]
    frames.run(FRAME)
    files.submit(lambda: None).result(timeout=60)  # The file job ran before this one.
    names = sorted(browser.files)
    assert [name.rsplit("-", 1)[1] for name in names] == ["replay3d.html", "report.html", "steps.csv", "ticks.csv"]
    rows = list(csv.DictReader(io.StringIO(browser.files[names[3]].decode())))
    assert len(rows) >= 140 and {"t", "vx_com", "v_d", "q_left_hip"} <= set(rows[0])
    assert VELOCITY_TITLE in browser.files[names[1]].decode()
    assert b"__VISER_EMBED_DATA__" in browser.files[names[0]]


def test_one_failing_session_does_not_stop_the_loop(make_session: Callable[[], Session]) -> None:
    broken, healthy = make_session(), make_session()
    runner = InProcessRunner()
    clock = iter(100.0 + i * FRAME for i in range(1000))
    loop: RealTimeLoop[Session] = RealTimeLoop(runner, clock=lambda: next(clock))
    loop.add("broken", broken)
    loop.add("healthy", healthy)
    loop.run_once()

    def explode() -> None:
        raise RuntimeError("physics exploded")

    simulation = runner.host.simulation(broken.key)
    assert simulation is not None
    simulation.step = explode  # type: ignore[method-assign]
    for _ in range(30):
        loop.run_once()
    assert broken.error == "RuntimeError: physics exploded"
    assert "physics exploded" in shown_status(broken)
    assert healthy.mirror.time > 0.4
    broken.reset()
    for _ in range(15):
        loop.run_once()
    assert broken.error is None and broken.mirror.time > 0.4  # Reset builds a new simulation.


def test_a_closed_session_frees_its_simulation(make_session: Callable[[], Session]) -> None:
    session, runner = make_session(), InProcessRunner()
    loop: RealTimeLoop[Session] = RealTimeLoop(runner, clock=lambda: 0.0)
    loop.add("tab", session)
    loop.run_once()
    assert len(runner.host) == 1
    loop.remove("tab")
    loop.run_once()
    assert len(runner.host) == 0


@pytest.mark.slow
def test_bad_arguments_exit_2_with_a_message() -> None:
    for args in (["--port", "70000"], ["--port", "eighty"], ["--host", "no.such.host.invalid"], ["--nope"]):
        result = subprocess.run([sys.executable, "-m", "app", *args], capture_output=True, text=True, timeout=30)
        assert result.returncode == 2, args
        assert "error:" in result.stderr.splitlines()[-1]


@pytest.mark.slow
def test_main_prints_the_url_it_listens_on() -> None:
    with subprocess.Popen(
        [sys.executable, "-m", "app", "--port", "0"], stdout=subprocess.PIPE, text=True
    ) as process:  # fmt: skip
        try:
            assert process.stdout is not None
            line = next(line for line in process.stdout if "running at" in line)
            url = line.split("running at ")[1].split()[0]
            with urllib.request.urlopen(url, timeout=10) as response:
                assert response.status == 200
        finally:
            process.terminate()


def test_sigterm_while_the_server_says_where_it_runs_stops_it_cleanly() -> None:
    """The first line of its announcement is printed once the server runs: a signal from then on is a clean stop."""
    with subprocess.Popen(
        [sys.executable, "-m", "app", "--port", "0", "--teacher-port", "0", "--workers", "1"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    ) as process:  # fmt: skip
        assert process.stdout is not None
        next(line for line in process.stdout if "running at" in line)
        process.terminate()  # Before or while the rest of the announcement is printed.
        out, err = process.communicate(timeout=60)
    assert process.returncode == 0 and "Stopping." in out and "Traceback" not in err, err


def test_the_push_slider_sets_the_impulse_and_says_its_velocity_change(session: Session) -> None:
    frames = Frames(session)
    frames.run(0.5)
    assert "**0.50 m/s**" in session.page.controls.push_effect.content  # The default 0.338 N s on 0.676 kg.
    session.set_push_impulse(0.676)
    session.push(-1.0)
    frames.run(FRAME)
    assert "**1.00 m/s**" in session.page.controls.push_effect.content
    assert session.mirror.last_tick is not None and session.mirror.last_tick.vx_hip < -0.2
    for bad in (math.nan, -5.0, 1e9, "lots"):
        session.set_push_impulse(bad)
        frames.run(FRAME)
        assert 0.0 <= session.push_impulse <= PUSH_MAX


def test_overlays_show_the_lipm_prediction_landings_and_orbital_energy(session: Session) -> None:
    frames = Frames(session)
    frames.run(FRAME)
    nodes = session.page.scene.overlays
    assert nodes is not None and not len(marks(nodes.steps, COMMANDED_RGB))
    predicted = marks(nodes.steps, PREDICTED_RGB).copy()
    while session.mirror.step_count < 3:
        frames.run(FRAME)
    step = session.mirror.steps[-1]
    frames.run(FRAME)  # A frame is drawn while the engine steps the next one: the scene is a frame behind.
    commanded, landed = marks(nodes.steps, COMMANDED_RGB), marks(nodes.steps, LANDED_RGB)
    assert len(commanded) == len(landed) == 3
    assert marks(nodes.steps, PREDICTED_RGB)[0, 0, 0] > predicted[0, 0, 0] + 0.1  # It moved on with the robot.
    assert commanded[-1, 0, 0] == pytest.approx(step.x_target, abs=1e-3)
    assert landed[-1, 0, 0] == pytest.approx(step.x_touchdown, abs=1e-3)
    session.toggle_pause()
    frames.run(2 * FRAME)  # Paused: the frame drawn is the one received.
    bodies = session.page.scene.bodies
    assert bodies is not None
    leg, capture = (np.flatnonzero((bodies.batched_colors == rgb).all(axis=1)) for rgb in (LEG_RGB, CAPTURE_RGB))
    assert len(leg) == len(capture) == 1  # The LIPM leg and the capture point: two rods among the boxes.
    sim = frames.runner.host.simulation(session.key)
    assert sim is not None
    overlay = sim.overlay()  # Paused: the simulation is where the frame drawn shows it.
    (px, pz), (hx, hz) = overlay.pivot, overlay.hip
    wxyz = bodies.batched_wxyzs[leg[0]]
    axis = (2 * wxyz[0] * wxyz[2], 1 - 2 * wxyz[2] ** 2)  # Where the rod's long axis points, in (x, z).
    along = np.array((hx - px, hz - pz)) / math.hypot(hx - px, hz - pz)
    assert np.dot(axis, along) == pytest.approx(1.0, abs=1e-4)  # From the pivot to the hip...
    assert bodies.batched_scales[leg[0], 2] == pytest.approx(math.hypot(hx - px, hz - pz), abs=5e-3)  # ...as long.
    sent_from_leg = bodies.batched_positions[capture[0], 0] - bodies.batched_positions[leg[0], 0]  # Both shifted.
    assert sent_from_leg == pytest.approx(overlay.capture_point - (px + hx) / 2, abs=4e-3)
    status = shown_status(session)
    assert "orbital energy" in status and "J/kg" in status
    assert f"mean speed **{step.v_mean:.2f} m/s**, touchdown speed **{step.v_touchdown:.2f} m/s**" in status
    assert "aims v_d at the mean speed" in session.page.plots.caption.content


def test_a_frame_moves_the_whole_robot_in_one_message_and_keeps_the_torso_node(
    server: viser.ViserServer, files: ThreadPoolExecutor
) -> None:
    session = page_session(server, files)
    frames = Frames(session)
    frames.run(0.5)
    replay = server.get_scene_serializer()  # What the browsers are sent from now on.
    snapshot = len(replay._messages)
    frames.run(FRAME)
    robot = [m for _, m in replay._messages[snapshot:] if m.get("name", "").startswith("/robot/")]
    assert [m["type"] for m in robot] in (["SceneNodeUpdateMessage"], ["SceneNodeUpdateMessage", "SetPositionMessage"])
    assert set(robot[0]["updates"]) - {"batched_scales"} == {"batched_positions", "batched_wxyzs"}  # scales: the leg
    snapshot = len(replay._messages)
    frames.run(1.0)
    assert session.mirror.view is not None
    x, z, _ = session.mirror.view.poses["torso"]  # What the last frame received and drew.
    torso = [m["position"] for _, m in replay._messages[snapshot:] if m.get("name") == "/robot/torso"]
    assert 3 <= len(torso) <= 6  # With the hip trail's samples, every TRAIL_SAMPLE of simulated time.
    assert torso[-1] == pytest.approx((x, 0.0, z), abs=0.15)  # Within what the robot walks in one sample (0.2 s).


def test_the_analysis_panel_redraws_once_a_step_while_shown(session: Session, files: ThreadPoolExecutor) -> None:
    frames = Frames(session)
    frames.run(1.0)
    assert session.page.analysis.updates == 0  # Hidden: no plotly, no figures.

    def run_steps(count: int) -> None:
        target = session.mirror.step_count + count
        while session.mirror.step_count < target:
            frames.run(FRAME)
            files.submit(lambda: None).result(timeout=30)  # Each redraw finishes before the next frame.
        frames.run(FRAME)  # The panel draws the last frame received while the engine steps the next.
        files.submit(lambda: None).result(timeout=30)

    session.page.analysis.wanted = True  # What ticking its checkbox does.
    run_steps(0)
    frames.run(FRAME)
    files.submit(lambda: None).result(timeout=30)
    assert session.page.analysis.updates == 1
    run_steps(4)
    assert session.page.analysis.updates == 5
    session.toggle_pause()
    frames.run(1.0)
    files.submit(lambda: None).result(timeout=30)
    assert session.page.analysis.updates == 5


def test_the_status_is_a_snapshot_of_values_and_its_text_a_function_of_it(session: Session) -> None:
    frames = Frames(session)
    frames.run(1.0)
    session.set_param("x0", 0.25)  # waits for Reset
    frames.run(FRAME)
    status, tick, view = session.status(), session.mirror.last_tick, session.mirror.view
    assert status.time == session.mirror.time and status.steps == session.mirror.step_count
    assert tick is not None and view is not None
    params = session.mirror.params
    assert status.energy == orbital_energy(tick.x_hip - view.stance_x, tick.vx_hip, params.gait.h_c, params.robot.g)
    assert status.pending == ("x(0) = 0.25",)
    assert status.fall is None and status.error is None and status.terrain is None
    assert status_text(status) == shown_status(session)
    assert "**paused**" in status_text(dataclasses.replace(status, paused=True))
    assert "lost" not in status_text(status)
    lost = status_text(dataclasses.replace(status, lost=2.04))
    assert "server at capacity: this run lost 2.0 s" in lost  # Also once the last 5 s caught up again.


def test_a_stall_is_told_for_half_a_minute_then_forgotten(session: Session) -> None:
    frames = Frames(session)
    frames.run(1.0)
    frames.run(3.0, frame=3.0)  # One frame 3 s late: the run drops what it cannot catch up.
    frames.run(1.0)
    assert "server at capacity: this run lost 2.8 s" in shown_status(session)
    frames.run(LOST_RECENT)
    assert "server at capacity" not in shown_status(session)  # Caught up long since.
