"""The student page in every language in headless Chromium: no English left that the app owns, every string
through translation (the en-XA pseudo-locale), the Language menu, the teacher's class language and the browser's
Accept-Language; UPDATE_DOCS=1 writes docs/screenshot-de.png and docs/screenshot-zh.png.

A page's text is what it shows (``innerText``) with each side-panel tab open in turn. What the app does not own
or does not translate is listed in `NOT_MESSAGES` (docs/accessibility.md, "Languages", says why).
"""

from __future__ import annotations

import re

import pytest
from helpers import CHROMIUM, CHROMIUM_ARGS, DESKTOP, keep_screenshot, wait_until
from playwright import sync_api

from app.classroom.scenario import Scenario, scenario_link
from app.classroom.teacher import CLASS_LANGUAGE, EACH_BROWSER
from app.page.access import LANGUAGE
from app.page.folders import PARAMS
from app.page.help import HELP
from app.page.inputs import slider_label
from app.page.language import DEFAULT, LANGUAGES, PSEUDO, language
from app.server import App
from biped.params import ENGINES, MOTORS, PARAM_SPECS, PRESETS, VARIANTS

NOT_MESSAGES = (
    re.compile(r"Biped Lab"),  # the page's name
    re.compile(r"[^\s=]+ \[[^\]]*\]( = [-\d.]+)?"),  # a symbol with its unit (a slider, a row of atlas cells)
    re.compile(r"(Software )?WebGL .*"),  # viser's own notice on a machine without a GPU
    re.compile(r"Δv = J / m = .*"),  # the push's velocity change, a formula with units
)
"""Lines the app shows as they are: thesis symbols with units, formulas, the page's name, viser's texts; also the
help text's formulas, the names a choice has in links (laws, robot versions, presets, engines, grounds) and the
languages' own names."""
SPANISH = "--accept-lang=es-ES,es"
"""Chromium's languages setting, which it sends as Accept-Language (with a websocket's request too)."""
SHOTS = {"de": "screenshot-de.png", "zh": "screenshot-zh.png"}


def as_is() -> set[str]:
    """The lines NOT_MESSAGES names by value: formulas, choice names, symbols, languages."""
    formulas = {line.strip() for line in HELP.read_text(encoding="utf-8").split("\n") if line.startswith("    ")}
    choices = {c for spec in PARAM_SPECS.values() for c in spec.choices or ()}
    labels = {slider_label(PARAM_SPECS[name], motor) for name in PARAMS for motor in MOTORS}
    return formulas | choices | labels | set(VARIANTS) | set(PRESETS) | set(ENGINES) | set(LANGUAGES.values())


AS_IS = as_is()


def owned(line: str) -> bool:
    """True if ``line`` has words the app must translate (not a symbol, number or name shown as it is)."""
    return (
        bool(re.search(r"[A-Za-z]{2}", line)) and line not in AS_IS and not any(p.fullmatch(line) for p in NOT_MESSAGES)
    )


def link(app: App, **switches: object) -> str:
    return scenario_link(app.class_url(), Scenario(**switches))


def page_lines(page: sync_api.Page) -> set[str]:
    """Every line the page shows, with each tab of its side panel open in turn (the first one open last)."""
    lines: set[str] = set()
    tabs = page.get_by_role("tab")
    for index in [*range(1, tabs.count()), 0]:
        tabs.nth(index).click()
        page.wait_for_timeout(500)
        lines |= {line.strip() for line in page.evaluate("document.body.innerText").split("\n") if line.strip()}
    return lines


@pytest.fixture(scope="module")
def english(app: App, open_page) -> set[str]:
    page, _ = open_page(link(app))
    lines = page_lines(page)
    page.context.close()
    return lines


@pytest.mark.parametrize("code", [code for code in LANGUAGES if code != DEFAULT])
def test_a_page_in_another_language_has_no_english_left_that_the_app_owns(app: App, open_page, english, code):
    page, session = open_page(link(app, lang=code))
    assert session is not None and session.texts.code == code
    wait_until(lambda: page.evaluate("document.documentElement.lang").startswith(code), what="the page's lang")
    lines = page_lines(page)
    same = language(code)  # a message whose translation is the same word (Atlas, Pause) is translated
    left = sorted(line for line in lines & english if owned(line) and not (line in same and same(line) == line))
    assert not left, f"{code}: English left on the page: {left}"
    assert any(line.startswith(language(code)("How the robot walks")) for line in lines)
    page.context.close()
    if code in SHOTS:
        shoot(app, open_page, code)


def shoot(app: App, open_page, code: str) -> None:
    """The page in ``code``'s language as a student opens it, its robot walking for a few seconds."""
    page, session = open_page(link(app, lang=code))
    assert session is not None
    wait_until(lambda: session.mirror.time > 8.0, 60, "8 s of walking")
    notice = page.locator("#webgl-software-rendering .mantine-Notification-closeButton")
    if notice.count():  # viser's notice of a machine without a GPU
        notice.click()
    page.wait_for_timeout(1000)
    keep_screenshot(page.screenshot(), SHOTS[code])
    page.context.close()


def test_every_string_on_the_page_goes_through_translation(app: App, open_page) -> None:
    """In the en-XA pseudo-locale every message is bracketed: a line with words and no bracket did not go through
    translation (unless the app shows it as it is)."""
    page, _ = open_page(link(app, lang=PSEUDO))
    lines = page_lines(page)
    page.context.close()
    assert len(lines) > 100
    untranslated = sorted(line for line in lines if owned(line) and "⟦" not in line)
    assert not untranslated, f"not through gettext: {untranslated}"


def choose(page: sync_api.Page, label: str, option: str) -> None:
    """Pick ``option`` in the dropdown labelled ``label``."""
    page.get_by_label(label, exact=True).click()
    page.get_by_role("option", name=option, exact=True).click()


def test_the_language_menu_switches_a_running_tab(app: App, open_page) -> None:
    page, session = open_page(link(app))
    assert session is not None
    wait_until(lambda: session.mirror.step_count >= 2, what="two steps")
    choose(page, LANGUAGE, "Deutsch")
    page.get_by_role("button", name="Zurücksetzen", exact=True).wait_for()
    page.get_by_role("tab", name="So funktioniert's").wait_for()
    assert session in app.sessions.values()  # the same tab, its run going on
    steps = session.mirror.step_count
    wait_until(lambda: session.mirror.step_count > steps + 2, what="the robot to walk on")
    page.get_by_role("button", name="nach vorn stoßen ▶").click()
    wait_until(lambda: len(session.runs.pushes) == 1, what="the German push button to push")
    wait_until(lambda: page.evaluate("document.documentElement.lang") == "de", what="the page's lang")
    page.context.close()


def test_the_browsers_accept_language_is_used_without_a_choice(app: App, browser: sync_api.Browser) -> None:
    """A browser set to Spanish (Playwright's per-page locale does not reach a websocket's request: the browser's
    own language does)."""
    spanish = browser.browser_type.launch(executable_path=str(CHROMIUM), headless=True, args=[*CHROMIUM_ARGS, SPANISH])
    try:
        for url, button in ((link(app), "Reiniciar"), (link(app, lang="fr"), "Réinitialiser")):  # a link first
            page = spanish.new_page(viewport=DESKTOP)
            page.goto(url)
            page.get_by_role("button", name=button, exact=True).wait_for(timeout=90_000)
            page.close()
    finally:
        spanish.close()


def test_the_teachers_class_language_changes_the_students_pages(app: App, open_page) -> None:
    assert app.teacher is not None
    student, session = open_page(link(app))
    own, mine = open_page(link(app, lang="de"))
    teacher, _ = open_page(app.teacher.url())
    choose(teacher, CLASS_LANGUAGE, "Français")
    student.get_by_role("button", name="Réinitialiser", exact=True).wait_for()
    assert session is not None and session.texts.code == "fr"
    late, joined = open_page(link(app))  # a tab that joins later opens in the class's language
    assert joined is not None and joined.texts.code == "fr"
    assert mine is not None and mine.texts.code == "de"  # a student's own choice stays
    own.get_by_role("button", name="Zurücksetzen", exact=True).wait_for()
    choose(teacher, CLASS_LANGUAGE, EACH_BROWSER)
    wait_until(lambda: app.classroom.rules.language is None, what="the class language to be cleared")
    for page in (student, own, teacher, late):
        page.context.close()
