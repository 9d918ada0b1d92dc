"""Accessibility in headless Chromium: axe-core's WCAG 2.0/2.1 A and AA rules on every page and tab, the robot
in words, and the keyboard.

axe-core comes bundled with axe-playwright-python and is injected into the page (nothing is
fetched). A violation passes only if docs/accessibility.md lists its rule and an element it
matches among viser's own ("What only viser can fix"); every entry there must still be shown
by some page, so the list stays true. Like tests/app/classroom/test_classroom_browser.py, the app runs in
this process with its teacher's page, and each test looks at the sessions behind its tabs.
"""

from __future__ import annotations

import itertools
import re
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
from axe_playwright_python.sync_playwright import Axe
from helpers import DESKTOP, ROOT, wait_until
from playwright import sync_api

from app.classroom.scenario import Scenario, scenario_link
from app.classroom.teacher import KEYS as CLASS_KEYS
from app.page.access import KEYS
from app.page.session import Session
from app.server import App

WCAG = ["wcag2a", "wcag2aa", "wcag21a", "wcag21aa"]
"""axe's tags of the WCAG 2.0 and 2.1 level A and AA rules."""
DOC = ROOT / "docs" / "accessibility.md"
SMALL, PHONE = {"width": 1000, "height": 700}, {"width": 390, "height": 844}
"""The pages scanned at a laptop's size and a phone's; the others smaller (software WebGL costs CPU per pixel)."""
STUDENT_TABS = {
    "Live plots": ".uplot",
    "Analysis": ".js-plotly-plot .main-svg",
    "Atlas": 'img[alt^="Stability atlas"]',
    "How it works": "text=How the robot walks",
    "Lesson": "text=Check my run",
    "Side by side": "text=Ghost's law",
}
"""Each tab of a student's side panel, and what shows that its content is drawn."""
TEACHER_TABS = {"Class": "text=Send my setup to all", "Join": 'img[alt^="QR code"]', "Class chart": ".main-svg"}
PAGES = ("phone", *(f"student: {tab}" for tab in STUDENT_TABS), *(f"teacher: {tab}" for tab in TEACHER_TABS))


@dataclass(frozen=True)
class Allowed:
    """A violation inside viser's own widgets: its axe rule and the elements it is allowed on."""

    rule: str
    selector: str


def viser_only(doc: Path) -> tuple[Allowed, ...]:
    """The table of docs/accessibility.md's "What only viser can fix" (rows: `rule` | `selector` | ...)."""
    section = doc.read_text(encoding="utf-8").split("## What only viser can fix", 1)[1]
    rows = tuple(Allowed(*row) for row in re.findall(r"^\| `([a-z-]+)` \| `([^`]+)` \|", section, re.MULTILINE))
    assert rows, f"no table of viser's violations in {doc}"
    return rows


VISER_ONLY = viser_only(DOC)
SHOWN: dict[str, set[Allowed]] = {}
"""The documented violations each page scanned showed."""


def assert_only_viser_violations(page: sync_api.Page, name: str) -> None:
    """Run axe's WCAG A and AA rules on ``page``; fail on any violation not on viser's documented list."""
    results = Axe().run(page, options={"runOnly": {"type": "tag", "values": WCAG}, "resultTypes": ["violations"]})
    nodes = [(violation["id"], node) for violation in results.response["violations"] for node in violation["nodes"]]
    allowed = [[entry.rule, entry.selector] for entry in VISER_ONLY]
    matches = page.evaluate(  # For each node, the documented entries of its rule whose selector it matches.
        """([nodes, allowed]) => nodes.map(([rule, targets]) => allowed.flatMap(([r, selector], i) => {
            const element = targets.length === 1 ? document.querySelector(targets[0]) : null;
            return r === rule && element !== null && element.matches(selector) ? [i] : []; }))""",
        [[[rule, node["target"]] for rule, node in nodes], allowed],
    )
    SHOWN[name] = {VISER_ONLY[i] for found in matches for i in found}
    counts = Counter(rule for rule, _ in nodes)
    print(f"axe, {name}: " + (", ".join(f"{rule}: {n}" for rule, n in sorted(counts.items())) or "none"))
    unexplained = [
        f"{rule}: {node['html'][:160]} ({node['failureSummary']})"
        for (rule, node), found in zip(nodes, matches)
        if not found
    ]
    assert not unexplained, f"{name}: violations the app must fix:\n" + "\n".join(unexplained)


def link(app: App, **switches: object) -> str:
    return scenario_link(app.class_url(), Scenario(**switches))


def into_the_view(page: sync_api.Page) -> None:
    """Focus the page itself, away from every control (as a click into the 3D view does)."""
    page.mouse.click(page.viewport_size["width"] // 2, page.viewport_size["height"] - 60)


@pytest.fixture(scope="class")
def described(app: App, open_page) -> Iterator[sync_api.Page]:
    """The page the student tabs are scanned on: descriptions on, every folder open."""
    page, _ = open_page(link(app, describe=True), DESKTOP)
    page.locator('[aria-live="polite"]').wait_for()
    yield page
    page.context.close()


@pytest.fixture(scope="class")
def linked(app: App, open_page) -> Iterator[tuple[sync_api.Page, Session]]:
    """A student page from a link with describe=1 and keys=off."""
    page, session = open_page(link(app, describe=True, keys=False), SMALL)
    assert session is not None
    yield page, session
    page.context.close()


@pytest.fixture(scope="class")
def teacher(app: App, open_page) -> Iterator[sync_api.Page]:
    """The teacher's page."""
    assert app.teacher is not None
    page, _ = open_page(app.teacher.url(), DESKTOP)
    yield page
    page.context.close()


@pytest.fixture(scope="class")
def keyboard(app: App, open_page) -> Iterator[tuple[sync_api.Page, Session]]:
    """A plain student page, driven from the keyboard."""
    page, session = open_page(app.url(), SMALL)
    assert session is not None
    yield page, session
    page.context.close()


class TestTheStudentPage:
    """Scanned on one page, a tab after another."""

    @pytest.mark.parametrize("tab", STUDENT_TABS)
    def test_each_tab_has_only_viser_violations(self, described: sync_api.Page, tab: str) -> None:
        described.get_by_role("tab", name=tab, exact=True).click()
        if tab == "Analysis":
            described.get_by_label("Show analysis figures").check()
        described.locator(STUDENT_TABS[tab]).first.wait_for()
        assert_only_viser_violations(described, f"student: {tab}")


def test_a_phone_page_has_only_viser_violations(app: App, open_page) -> None:
    page, _ = open_page(app.url(), PHONE)
    page.locator(".uplot", has_text="CoM velocity").first.wait_for()
    assert_only_viser_violations(page, "phone")
    page.context.close()


def said_log(page: sync_api.Page) -> Callable[[], list[str]]:
    """Every text the live region takes from now on, as a screen reader is told of them (its mutations)."""
    page.evaluate(
        """() => { window.said = []; const region = document.querySelector('[aria-live="polite"]');
        new MutationObserver(() => window.said.push(region.textContent))
            .observe(region, {subtree: true, childList: true, characterData: true}); }"""
    )
    return lambda: page.evaluate("window.said")


class TestALinkWithDescribeAndKeysOff:
    """Both on one page."""

    def test_r_does_not_reset_and_space_presses_the_focused_button(self, linked: tuple[sync_api.Page, Session]) -> None:
        page, session = linked
        assert not page.get_by_label(KEYS).is_checked()
        wait_until(lambda: session.mirror.time > 1.0, 30, "1 s of walking")
        run, before, pushes = session.runs.number, session.mirror.time, len(session.runs.pushes)
        into_the_view(page)
        page.keyboard.press("r")
        page.get_by_role("button", name="push forward ▶", exact=True).focus()
        page.keyboard.press("Space")
        wait_until(lambda: len(session.runs.pushes) == pushes + 1, 10, "the push of the focused button")
        assert session.runs.number == run and session.mirror.time > before and not session.paused

    def test_the_region_announces_a_push_and_a_fall(self, linked: tuple[sync_api.Page, Session]) -> None:
        page, session = linked
        region = page.locator('[aria-live="polite"]')
        assert region.get_attribute("role") == "status" and region.get_attribute("aria-atomic") == "true"
        said = said_log(page)
        wait_until(lambda: session.mirror.step_count >= 3 and session.mirror.fall is None, 30, "three steps")
        page.get_by_role("button", name="◀ push back", exact=True).focus()
        page.keyboard.press("Enter")
        wait_until(lambda: any("Pushed back" in text for text in said()), 10, "the push said")
        session.load("point-feet", {"strategy": "thesis"})  # The thesis's point feet fall within a few steps.
        wait_until(lambda: any("The robot fell" in text for text in said()), 30, "the fall said")
        fall = session.mirror.fall
        assert fall is not None and any(fall.reason in text for text in said())


class TestTheTeachersPageAndTheKeyboard:
    """The teacher's page and a student page open together."""

    @pytest.mark.parametrize("tab", TEACHER_TABS)
    def test_each_tab_of_the_teachers_page_has_only_viser_violations(self, teacher: sync_api.Page, tab: str) -> None:
        teacher.get_by_role("tab", name=tab, exact=True).click()
        teacher.locator(TEACHER_TABS[tab]).first.wait_for()
        assert_only_viser_violations(teacher, f"teacher: {tab}")

    def test_focus_order_follows_the_panel(self, keyboard: tuple[sync_api.Page, Session]) -> None:
        page, _ = keyboard
        page.get_by_role("button", name="Reset", exact=True).focus()
        page.evaluate("() => { window.stops = []; }")
        for _ in range(16):  # Through the Run folder, into Robot.
            page.evaluate("() => window.stops.push(document.activeElement)")
            page.keyboard.press("Tab")
        # Every stop is measured in one layout: a notice shown or gone while tabbing moves the panel.
        stops = page.evaluate(
            """() => window.stops.map(e => { const box = e.getBoundingClientRect();
                const view = e.closest('.mantine-ScrollArea-viewport'), top = view.getBoundingClientRect().top;
                return {name: e.getAttribute('aria-label') || e.innerText || e.id,
                        view: view.id || view.className, y: box.top - top + view.scrollTop, x: box.left}; })"""
        )
        assert len({stop["view"] for stop in stops}) == 1, "Tab left the panel"
        for before, after in itertools.pairwise(stops):  # Down the panel; along a row, left to right.
            assert after["y"] > before["y"] + 2 or (abs(after["y"] - before["y"]) <= 2 and after["x"] > before["x"])
        names = [stop["name"] for stop in stops]
        run = ["Reset", "Pause", "0.1x", "0.25x", "0.5x", "1x", "2x", "Record", "◀ push back", "push forward ▶"]
        assert [name for name in names if name in run] == run

    def test_push_and_step_work_from_the_keyboard(self, keyboard: tuple[sync_api.Page, Session]) -> None:
        page, session = keyboard
        wait_until(lambda: session.mirror.step_count >= 2, 30, "walking")
        pushes = len(session.runs.pushes)
        into_the_view(page)
        page.keyboard.press("n")
        page.keyboard.press("b")
        wait_until(lambda: len(session.runs.pushes) == pushes + 2, 10, "two pushes by key")
        assert [push.impulse > 0 for push in session.runs.pushes[-2:]] == [True, False]
        page.get_by_role("button", name="push forward ▶", exact=True).focus()
        page.keyboard.press("Enter")
        wait_until(lambda: len(session.runs.pushes) == pushes + 3, 10, "a push by Enter")
        into_the_view(page)
        page.keyboard.press("Space")
        wait_until(lambda: session.paused, 10, "Space to pause")
        dt, paused_at = session.clock.control_dt, session.mirror.time
        page.keyboard.press("s")
        wait_until(lambda: session.mirror.time == pytest.approx(paused_at + dt), 10, "S to step")
        page.get_by_role("button", name="Step", exact=True).focus()
        page.keyboard.press("Enter")
        wait_until(lambda: session.mirror.time == pytest.approx(paused_at + 2 * dt), 10, "Enter on Step")
        session.set_paused(False)

    def test_the_teacher_turns_the_shortcuts_off_for_the_class(
        self, teacher: sync_api.Page, keyboard: tuple[sync_api.Page, Session]
    ) -> None:
        page, session = keyboard
        teacher.get_by_role("tab", name="Class", exact=True).click()
        teacher.get_by_label(CLASS_KEYS).uncheck()
        wait_until(lambda: page.get_by_label(KEYS).is_disabled(), 10, "the student's shortcuts off")
        run = session.runs.number
        into_the_view(page)
        page.keyboard.press("r")
        page.wait_for_timeout(1000)
        assert session.runs.number == run
        teacher.get_by_label(CLASS_KEYS).check()
        wait_until(lambda: page.get_by_label(KEYS).is_enabled(), 10, "the student's shortcuts back")
        into_the_view(page)
        page.keyboard.press("r")
        wait_until(lambda: session.runs.number > run, 10, "R to reset again")


@pytest.mark.browser  # It reads the scans of the browser tests above.
def test_every_violation_documented_as_visers_is_still_shown() -> None:
    """Once viser fixes one, its row leaves docs/accessibility.md (needs every page's scan above)."""
    if set(SHOWN) != set(PAGES):
        pytest.skip("needs the scans of every page and tab in this run")
    gone = set(VISER_ONLY) - set().union(*SHOWN.values())
    assert not gone, f"no page shows these any more: drop them from {DOC.name}: {gone}"
