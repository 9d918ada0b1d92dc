"""The classroom in headless Chromium: scenario links, the teacher's page, phones, exercises and the ghost.

Like tests/app/page/test_page_browser.py: the app runs in this process (with its teacher page
on 127.0.0.1), Debian's /usr/bin/chromium is driven by Playwright, and each test
looks at the sessions behind the tabs it opens.
"""

from __future__ import annotations

import io
import socket
from collections.abc import Callable, Iterator

import numpy as np
import pytest
from helpers import keep_screenshot
from helpers import wait_until as wait_for
from playwright import sync_api

from app.__main__ import lan_address
from app.classroom.room import Student
from app.classroom.scenario import Scenario, scenario_link
from app.page.session import Session
from app.server import App

MARGIN = 6.0
"""Timeouts are this many times the time a step takes on an idle machine: the test machine is shared."""
SMALL = {"width": 640, "height": 480}
NO_NOTICE = "#webgl-software-rendering{display:none!important}"
"""Headless Chromium renders WebGL in software, and viser says so in a notice over the page."""
PHONE, TABLET = {"width": 390, "height": 844}, {"width": 820, "height": 1180}


def wait_until(condition: Callable[[], object], timeout: float = 10.0, what: str = "condition") -> float:
    return wait_for(condition, timeout * MARGIN, what)


@pytest.fixture(scope="module")
def app() -> Iterator[App]:
    app = App(host="127.0.0.1", port=0, teacher_port=0)
    yield app
    app.stop()


@pytest.fixture
def open_page(browser: sync_api.Browser) -> Iterator[Callable[..., sync_api.Page]]:
    """Open a URL in a fresh context; every page is closed after the test (the tabs leave the class)."""
    contexts: list[sync_api.BrowserContext] = []

    def open_page(url: str, viewport: dict[str, int] = SMALL) -> sync_api.Page:
        context = browser.new_context(viewport=viewport)
        context.set_default_timeout(30_000 * MARGIN)
        contexts.append(context)
        page = context.new_page()
        page.goto(url)
        page.add_style_tag(content=NO_NOTICE)
        return page

    yield open_page
    for context in contexts:
        context.close()


def student(
    app: App, open_page: Callable[..., sync_api.Page], url: str, viewport=SMALL
) -> tuple[sync_api.Page, Session]:
    known = set(app.sessions)
    page = open_page(url, viewport)
    wait_until(lambda: set(app.sessions) - known, 20, "a session for the new tab")
    (key,) = set(app.sessions) - known
    return page, app.sessions[key]


def record(app: App, session: Session) -> Student:
    return next(s for s in app.classroom.students.values() if s.session is session)


def leg_pixels(png: bytes) -> int:
    """Pixels of a screenshot in the near leg's orange, however it is shaded."""
    from PIL import Image

    r, g, b = np.moveaxis(np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16), 2, 0)
    return int(((r > 150) & (r - b > 90) & (g < 150)).sum())


def test_a_robot_versions_thesis_mark_moves_under_its_slider(app: App, open_page) -> None:
    page, session = student(app, open_page, app.url(), {"width": 1280, "height": 900})
    x0_mark = page.locator(".mantine-Slider-markLabel", has_text="thesis").nth(3)  # after h_c, T_step and v_d

    def mark_x() -> float:
        box = x0_mark.bounding_box()
        return box["x"] if box else -1.0

    wait_until(lambda: mark_x() > 0, 20, "the x0 slider's thesis mark")
    before = mark_x()
    session.choose(variant="point-feet")  # its thesis start is 0.25, not the final robot's 0.173
    wait_until(lambda: mark_x() > before + 5, 10, "the mark at the version's x0")


def test_a_scenario_link_opens_with_its_values_and_its_locked_folders(app: App, open_page) -> None:
    link = scenario_link(
        app.class_url(),
        Scenario(values={"v_d": 0.8, "strategy": "thesis"}, locked=frozenset({"gait"}), hidden=frozenset({"hip"})),
    )
    page, session = student(app, open_page, link)
    wait_until(lambda: session.mirror.params.gait.v_d == 0.8, what="the link's v_d in the simulation")
    assert session.mirror.params.gait.strategy == "thesis"
    page.get_by_role("button", name="Reset", exact=True).wait_for()
    assert page.get_by_text("Hip gains", exact=True).count() == 0  # Hidden: absent.
    v_d = page.locator("label", has_text="v_d").first.get_attribute("for")
    track = page.locator(f'[id="{v_d}"] .mantine-Slider-trackContainer')
    assert track.get_attribute("data-disabled") == "true"  # Locked: shown, disabled.
    page.get_by_role("tab", name="Lesson").click()
    page.get_by_role("button", name="Copy link to this setup").click()
    copied = page.get_by_label("Link to this setup")
    wait_until(lambda: copied.count() and "v_d%3D0.8" in copied.input_value(), what="the link to this setup")


def test_a_bad_value_in_a_link_gives_one_notice_and_its_default(app: App, open_page) -> None:
    page, session = student(app, open_page, scenario_link(app.class_url(), Scenario()) + "%3Fv_d%3Dfast%26T_step%3D0.5")
    page.get_by_text("do not fit").wait_for()
    wait_until(lambda: session.mirror.params.gait.T_step == 0.5, what="the link's good value")
    assert session.mirror.params.gait.v_d == 0.6


def test_the_teacher_sees_three_students_and_sends_them_a_setup(app: App, open_page) -> None:
    assert app.teacher is not None
    tabs = [student(app, open_page, scenario_link(app.class_url(), Scenario(name=n))) for n in ("Ann", "Bo", "Cy")]
    teacher = open_page(app.teacher.url(), {"width": 1280, "height": 800})
    table = teacher.locator(".class-table")
    wait_until(lambda: table.count() and all(n in table.inner_text() for n in ("Ann", "Bo", "Cy")), 15, "3 names")
    wait_until(lambda: table.inner_text().count("walking") >= 3, 15, "live state")
    app.teacher.session.set_param("v_d", 0.9)
    wait_until(lambda: app.teacher.session.setup()[1]["v_d"] == 0.9, what="the teacher's own v_d")
    teacher.get_by_role("button", name="Send my setup to all").click()
    wait_until(lambda: all(s.mirror.params.gait.v_d == 0.9 for _, s in tabs), 10, "every tab at the new v_d")
    wait_until(lambda: table.inner_text().count("/ 0.90") >= 3, 15, "the table showing it")
    assert "v_d 0.6 → 0.9" in table.inner_text()
    teacher.get_by_role("button", name="Pause all").click()
    wait_until(lambda: all(s.paused for _, s in tabs), 10, "every tab paused")
    teacher.get_by_role("button", name="Play all").click()
    wait_until(lambda: not any(s.paused for _, s in tabs), 10, "every tab playing")
    app.teacher.folders["Gait (LIPM)"].value = "locked"
    teacher.get_by_role("button", name="Apply to all").click()
    wait_until(lambda: all(s.page.controls.inputs["v_d"].disabled for _, s in tabs), 10, "v_d locked on every tab")
    app.teacher.folders["Gait (LIPM)"].value = "shown"
    teacher.get_by_role("button", name="Apply to all").click()
    wait_until(lambda: not any(s.page.controls.inputs["v_d"].disabled for _, s in tabs), 10, "v_d free again")
    keep_screenshot(teacher.screenshot(), "screenshot-teacher.png")
    teacher.get_by_role("tab", name="Join").click()
    teacher.get_by_text("Join the class").wait_for()
    assert teacher.get_by_text(app.class_url()).count() >= 1
    sizes = "[...document.images].map(image => image.naturalWidth)"
    wait_until(lambda: max(teacher.evaluate(sizes), default=0) >= 300, 10, "the QR code")


def test_a_student_cannot_reach_the_teacher_page(app: App, open_page) -> None:
    assert app.teacher is not None
    lan = lan_address()
    if not lan.startswith("127."):  # The teacher's port is closed to the network.
        with socket.socket() as probe, pytest.raises(OSError):
            probe.settimeout(2.0)
            probe.connect((lan, app.teacher.port))
    url = scenario_link(app.class_url(), Scenario()) + "teacher"  # Asking the class server for the teacher.
    page, _ = student(app, open_page, url)
    page.get_by_role("button", name="Reset", exact=True).wait_for()
    assert page.get_by_role("button", name="Send my setup to all").count() == 0
    assert page.get_by_text("Join the class").count() == 0


@pytest.mark.parametrize("viewport", [PHONE, TABLET], ids=["phone", "tablet"])
def test_on_a_phone_the_robot_and_the_velocity_chart_are_on_screen(app: App, open_page, viewport) -> None:
    page, session = student(app, open_page, app.url(), viewport)
    chart = page.locator(".uplot", has_text="CoM velocity").first
    chart.wait_for(state="visible", timeout=20000)
    wait_until(lambda: session.mirror.step_count >= 2, 20, "walking")

    def on_screen() -> bool:  # Polled: the chart may be laid out again once the page knows its size.
        box = chart.bounding_box()
        return box is not None and box["y"] >= 0 and box["y"] + box["height"] <= viewport["height"]

    wait_until(on_screen, 10, "the velocity chart on screen")
    shots: list[bytes] = []

    def robot_drawn() -> bool:  # Polled: under load the scene can reach the page after the chart.
        shots.append(page.screenshot())
        return leg_pixels(shots[-1]) > 300  # The robot is drawn, not hidden behind the panel.

    wait_until(robot_drawn, 10, "the robot drawn beside the chart")
    if viewport is PHONE:
        keep_screenshot(shots[-1], "screenshot-phone.png")


EXERCISE_TITLES = {
    "speed": "1. Walk at 0.8 m/s",
    "long_step": "2. The longest step",
    "overshoot": "3. The thesis's overshoot",
    "posture": "4. Remove the overshoot",
    "push": "5. Survive a strong push",
    "point_feet": "6. Why point feet fall",
}
THESIS = {"strategy": "thesis", "handover": "measured", "posture_reset": "never", "x0": 0.173}


def test_each_exercise_passes_when_done_and_fails_when_not(app: App, open_page) -> None:
    page, session = student(app, open_page, scenario_link(app.class_url(), Scenario(name="Dee")), VIEWPORT_LESSON)
    me = record(app, session)
    page.get_by_role("tab", name="Lesson").click()
    buttons = page.get_by_role("button", name="Check my run")  # Every exercise is open.
    wait_until(lambda: buttons.count() == len(EXERCISE_TITLES), what="every exercise open")

    def run(variant: str = "feet-ankle-control", steps: int = 12, fall: bool = False, **values) -> None:
        number = session.runs.number
        session.load(variant, values)
        session.set_speed(2.0)
        wait_until(lambda: session.runs.number > number, what="the new run")
        done = (lambda: session.runs.fall is not None) if fall else (lambda: session.runs.step_count >= steps)
        wait_until(done, 60, f"{steps} steps" if not fall else "a fall")

    def check(key: str, passed: bool) -> None:
        before = me.results.get(key)
        buttons.nth(list(EXERCISE_TITLES).index(key)).click()
        wait_until(lambda: me.results.get(key) is not before, what=f"the check of {key}")
        _, verdict = me.results[key]
        assert verdict.passed is passed, (key, verdict.detail)
        page.get_by_text("Passed" if passed else "Not yet").first.wait_for()

    label = page.locator("label", has_text="Your prediction").first
    label.locator("xpath=ancestor::div[1]/..//input").fill("about 0.85")
    run(v_d=0.6)
    for key in ("speed", "overshoot", "push", "point_feet"):
        check(key, False)
    run(v_d=0.83)
    check("speed", True)
    assert me.results["speed"][0] == "about 0.85"  # The prediction reaches the teacher with the verdict.
    run(T_step=0.8, fall=True)
    check("long_step", False)
    run(T_step=0.6, steps=16)
    check("long_step", True)
    run(**THESIS)
    check("overshoot", True)
    check("posture", False)
    run(**{**THESIS, "posture_reset": "exchange"})
    check("posture", True)
    run(steps=3)
    session.set_push_impulse(0.45)
    session.push(1.0)
    wait_until(lambda: session.runs.step_count >= 12, 60, "walking on after the push")
    check("push", True)
    run("point-feet", fall=True, strategy="thesis")
    check("point_feet", True)
    assert all(verdict.passed for _, verdict in me.results.values())
    page.get_by_text(EXERCISE_TITLES["speed"], exact=True).click()  # Fold the first: the last ones show.
    keep_screenshot(page.screenshot(), "screenshot-lesson.png")

    def on_the_teachers_table() -> bool:
        rows = [row for row in app.classroom.snapshot()[0] if row.name == "Dee"]
        return bool(rows) and all(rows[0].exercises.get(key) for key in EXERCISE_TITLES)

    wait_until(on_the_teachers_table, what="the six passes on the teacher's table")


VIEWPORT_LESSON = {"width": 1280, "height": 800}


def test_the_ghost_robot_walks_and_is_plotted(app: App, open_page) -> None:
    page, session = student(app, open_page, scenario_link(app.class_url(), Scenario(ghost="deadbeat")))
    me = record(app, session)
    wait_until(lambda: me.ghost is not None and me.ghost.ghost is not None, what="the ghost")
    ghost = me.ghost.ghost
    assert ghost.mirror.params.gait.strategy == "deadbeat" and session.mirror.params.gait.strategy == "regression"
    wait_until(lambda: ghost.mirror.step_count >= 4, 30, "the ghost walking")
    assert ghost.mirror.fall is None
    page.get_by_role("tab", name="Side by side").click()
    chart = page.locator(".uplot", has_text="you and the ghost")
    chart.wait_for(state="visible")
    assert me.ghost.chart._count > 20  # Samples of both robots' speeds.
    assert page.get_by_text("v ghost (CoM)").count() == 1


def test_projector_mode_enlarges_the_page(app: App, open_page) -> None:
    page, _ = student(app, open_page, scenario_link(app.class_url(), Scenario(projector=True)))
    page.get_by_role("button", name="Reset", exact=True).wait_for()
    wait_until(lambda: page.evaluate("parseFloat(getComputedStyle(document.documentElement).fontSize)") > 16)
