"""The class: every student tab's session, what the teacher sends them, and what their runs and exercises give back.

A student tab joins with the scenario of its link (:mod:`app.classroom.scenario`), gets a Lesson
tab and a Side-by-side tab, and is listed for the teacher page. The teacher's
commands go to each session's command methods (which only queue work for the loop);
state is read in the loop thread (``call_soon``) into plain rows. A session is seen through
:class:`Pupil`, what the class asks of it.
"""

from __future__ import annotations

import contextlib
import json
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from html import escape
from typing import Protocol
from urllib.parse import urlsplit

import viser

from app.classroom.ghost import GhostOwner, GhostTab
from app.classroom.lesson import EXERCISES, LessonTab, Verdict
from app.classroom.scenario import FOLDER_KEYS, NAME_LENGTH, Scenario, parse_scenario, scenario_link
from app.page.folders import Value
from app.page.language import DEFAULT, N_, Translate, choose, language
from app.page.layout import Layout
from app.sim.loop import RealTimeLoop
from app.sim.runs import RunLog
from app.viser_internals import request_header, websocket_path


class Pupil(GhostOwner, Protocol):
    """What the class asks of a student's session: its setup and run, its commands (which only queue work),
    and its panel (in the loop thread, or while the tab is built)."""

    key: int
    error: str | None
    runs: RunLog
    gui: viser.GuiApi
    """The page's GuiApi, which translates what is added to it (`app.page.texts.TranslatedGui`)."""

    def setup(self) -> tuple[str, dict[str, Value]]: ...
    def load(self, variant: str, values: dict[str, Value]) -> None: ...
    def set_paused(self, paused: bool) -> None: ...
    def set_describe(self, on: bool) -> None: ...
    def set_language(self, code: str, own: bool = True) -> None: ...
    def arrange(self, hidden: frozenset[str], locked: frozenset[str]) -> None: ...
    def allow_keys(self, allowed: bool, on: bool | None = None) -> None: ...
    def add_tab(self, title: str, icon: viser.Icon) -> contextlib.AbstractContextManager[object]: ...
    def layout(self, gui: viser.GuiApi, camera: viser.CameraHandle | None = None) -> Layout: ...


Change = tuple[tuple[str, dict[str, str]], ...]
"""A change of setup on the teacher's table: phrases, each a message and its values (`change_text`)."""
JOINED: Change = ((N_("joined"), {}),)
RESET: Change = ((N_("reset"), {}),)
CHANGED = {
    (True, True): N_("{name} {old} → {new}"),
    (True, False): N_("{name} {old} → default"),
    (False, True): N_("{name} default → {new}"),
}
"""A value's change, by whether the setups before and after have it (else it is the default)."""


@dataclass(frozen=True)
class Row:
    """One student tab on the teacher's table."""

    name: str
    state: str  # walking, fallen, paused, error
    steps: int
    mean_speed: float | None  # m/s over the settled steps of this run
    v_d: float  # m/s
    law: str
    variant: str
    engine: str  # pymunk or box2d
    change: str  # the last change of setup, in the teacher page's language
    changed_at: float  # wall time (time.monotonic) of that change
    exercises: dict[str, bool]  # exercise key -> passed, for those checked
    predictions: dict[str, str] = field(default_factory=dict)  # exercise key -> what the student predicted
    details: dict[str, str] = field(default_factory=dict)  # exercise key -> what its check measured
    shard: str = ""  # the lecture hall's server that runs this tab ("" for a class on one server)


@dataclass(frozen=True)
class RunPoint:
    """One student run in the class chart."""

    name: str
    v_d: float  # m/s
    mean_speed: float | None  # m/s, None before any settled step
    fell: bool
    law: str
    variant: str
    engine: str  # pymunk or box2d
    T_step: float  # s
    shard: str = ""  # the lecture hall's server that ran it ("" for a class on one server)


@dataclass(frozen=True)
class ShardState:
    """One server of a lecture hall (`app.hall`), as the teacher's page shows it."""

    name: str
    url: str
    tabs: int | None  # student tabs it serves, None while it cannot be reached
    lost: int = 0  # students it served when it was last lost
    lost_at: float | None = None  # wall time (time.monotonic) of that loss
    back_at: float | None = None  # when it served again after it


@dataclass(frozen=True)
class ClassRules:
    """What the teacher set for every student tab, tabs that join later included."""

    hidden: frozenset[str] = frozenset()  # folder titles left off the panels
    locked: frozenset[str] = frozenset()  # folder titles shown but disabled
    keys: bool = True  # single-key shortcuts allowed (a tab may still turn its own off)
    language: str | None = None  # the class's language (a tab whose student chose one keeps theirs)

    def arrange(self, session: Pupil) -> None:
        """The folders on ``session``'s panel (in the loop thread), in place of those its link hid or locked."""
        session.arrange(self.hidden, self.locked)

    def allow_keys(self, session: Pupil) -> None:
        """The single-key shortcuts allowed on ``session``'s page or not (in the loop thread)."""
        session.allow_keys(self.keys)

    def teach_language(self, session: Pupil) -> None:
        """The class's language on ``session``'s page, unless its student chose one (in the loop thread)."""
        if self.language is not None:
            session.set_language(self.language, own=False)

    def catch_up(self, session: Pupil, since: ClassRules) -> None:
        """Give ``session`` what changed from ``since`` (in the loop thread)."""
        if self.language != since.language:
            self.teach_language(session)
        if (self.hidden, self.locked) != (since.hidden, since.locked):
            self.arrange(session)
        if self.keys != since.keys:
            self.allow_keys(session)


@dataclass
class Student:
    session: Pupil
    name: str
    results: dict[str, tuple[str, Verdict]] = field(default_factory=dict)  # key -> (prediction, verdict)
    setup: tuple[str, dict[str, Value]] | None = None
    change: Change = JOINED
    changed_at: float = field(default_factory=time.monotonic)
    ghost: GhostTab | None = None
    lesson: LessonTab | None = None


def _describe(before: tuple[str, dict[str, Value]], after: tuple[str, dict[str, Value]]) -> Change:
    """What differs between two setups, a phrase each."""
    parts = [(N_("robot {variant}"), {"variant": after[0]})] if before[0] != after[0] else []
    old, new = before[1], after[1]
    parts += [
        (CHANGED[name in old, name in new], {"name": name, "old": str(old.get(name)), "new": str(new.get(name))})
        for name in dict.fromkeys([*new, *old])  # a value a link set off the panel may drop out
        if old.get(name) != new.get(name)
    ]
    return tuple(parts) or RESET


def change_text(change: Change, t: Translate = N_) -> str:
    """A change of setup in ``t``'s language, in a few words: its first three phrases."""
    return ", ".join(t(message).format(**values) for message, values in change[:3]) + (" …" if len(change) > 3 else "")


class Classroom:
    """Student tabs by client id, and the runs of the class pooled."""

    def __init__(self, server: viser.ViserServer, loop: RealTimeLoop, class_url: Callable[[], str]) -> None:
        self._server, self._loop = server, loop
        self._class_url = class_url
        self._lock = threading.Lock()
        self.students: dict[int, Student] = {}
        self.rows: dict[int, Row] = {}
        """The table, refreshed by :meth:`refresh` (in the loop thread)."""
        self.runs: dict[tuple[int, int], RunPoint] = {}
        """Every run of the class by (session key, run number); a run's last state is kept."""
        self.rules = ClassRules()
        """What the teacher set for everyone."""

    # -- joining and leaving (viser's connect and disconnect callbacks) --------------------
    def join(self, client: viser.ClientHandle, session: Pupil) -> Scenario:
        """Apply the tab's link to its session and add the classroom tabs; the scenario applied."""
        query = urlsplit(websocket_path(self._server, client)).query
        scenario, notices = parse_scenario(query, session.texts)
        student = Student(session, scenario.name)
        if scenario.variant != session.setup()[0] or scenario.values:
            session.load(scenario.variant, scenario.values)
        (hidden, locked), rules = self._titles(scenario), self.rules
        session.arrange(hidden | rules.hidden, locked | rules.locked)
        session.allow_keys(rules.keys, on=scenario.keys)
        if scenario.describe:
            session.set_describe(True)
        if notices:
            session.say(
                lambda t: t("**This link had values that do not fit; their defaults are used:** {notices}").format(
                    notices="; ".join(parse_scenario(query, t)[1])
                )
            )
        gui = session.gui  # translates (`app.page.texts`)
        layout = session.layout(gui, client.camera)
        with session.add_tab(N_("Lesson"), viser.Icon.SCHOOL):
            name = gui.add_text(N_("Your name"), scenario.name, hint=N_("Shown on the teacher's page."))
            name.on_update(lambda event: setattr(student, "name", str(event.target.value)[:NAME_LENGTH]))
            layout.add_toggles(scenario.projector)
            self._add_link(gui, session)
            student.lesson = LessonTab(gui, session.call_soon, lambda: session.runs, self._reporter(student))
        with session.add_tab(N_("Side by side"), viser.Icon.USERS):
            student.ghost = GhostTab(gui, session, client.scene, self._loop)
        if scenario.ghost:
            session.call_soon(lambda: student.ghost.show(scenario.ghost) if student.ghost else None)
        with self._lock:
            self.students[client.client_id] = student
            now = self.rules
        if now != rules:  # The teacher changed them while this tab was built.
            session.call_soon(lambda: now.catch_up(session, since=rules))
        return scenario

    def leave(self, client_id: int) -> None:
        with self._lock:
            student = self.students.pop(client_id, None)
            self.rows.pop(client_id, None)
        if student is not None and student.ghost is not None:
            student.ghost.close()

    @staticmethod
    def _titles(scenario: Scenario) -> tuple[frozenset[str], frozenset[str]]:
        return frozenset(FOLDER_KEYS[k] for k in scenario.hidden), frozenset(FOLDER_KEYS[k] for k in scenario.locked)

    def _add_link(self, gui: viser.GuiApi, session: Pupil) -> None:
        shown = gui.add_html("")
        button = gui.add_button(
            N_("Copy link to this setup"), icon=viser.Icon.LINK, hint=N_("A link that opens this setup.")
        )

        def show() -> None:
            variant, values = session.setup()
            link = scenario_link(self._class_url(), Scenario(variant=variant, values=values))
            shown.content = copy_box(link, session.texts)

        button.on_click(lambda _: session.call_soon(show))

    def _reporter(self, student: Student) -> Callable[[str, str, Verdict], None]:
        def report(key: str, prediction: str, verdict: Verdict) -> None:
            student.results[key] = (prediction, verdict)

        return report

    # -- the teacher's commands ----------------------------------------------------------
    def _each(self) -> list[Student]:
        with self._lock:
            return list(self.students.values())

    def send_setup(self, variant: str, values: dict[str, Value]) -> int:
        """Every student's robot to this setup (restarts their runs); how many were sent."""
        students = self._each()
        for student in students:
            student.session.load(variant, dict(values))
        return len(students)

    def reset_all(self) -> None:
        for student in self._each():
            student.session.reset()

    def pause_all(self, paused: bool) -> None:
        for student in self._each():
            student.session.set_paused(paused)

    def arrange_all(self, hidden: frozenset[str], locked: frozenset[str]) -> None:
        """Hide or lock these folders (titles) on every student panel; the others are shown and free."""
        self._rule(lambda rules: replace(rules, hidden=hidden, locked=locked), ClassRules.arrange)

    def allow_keys(self, allowed: bool) -> None:
        """Single-key shortcuts allowed on every student page, or off on all of them."""
        self._rule(lambda rules: replace(rules, keys=allowed), ClassRules.allow_keys)

    def set_language(self, code: str | None) -> None:
        """The class's language: every student page that has no language of its own chosen shows it (None: none;
        a tab opens in its browser's language, and the open ones keep theirs)."""
        self._rule(lambda rules: replace(rules, language=code), ClassRules.teach_language)

    def language_of(self, client: viser.ClientHandle) -> tuple[str, bool]:
        """The language a new tab opens in (`app.page.language.choose`), and whether it is the student's own
        (a link's ``lang=``)."""
        own = parse_scenario(urlsplit(websocket_path(self._server, client)).query)[0].lang
        accept = request_header(self._server, client, "Accept-Language")
        return choose(own, self.rules.language, accept), own is not None

    def _rule(self, change: Callable[[ClassRules], ClassRules], give: Callable[[ClassRules, Pupil], None]) -> None:
        """Change the rules, and ``give`` every student tab the new ones."""
        with self._lock:  # A tab that joins meanwhile gets either these rules or the call below.
            self.rules = rules = change(self.rules)
            students = list(self.students.values())
        for student in students:
            student.session.call_soon(lambda s=student.session: give(rules, s))

    def snapshot(self) -> tuple[list[Row], dict[tuple[int, int], RunPoint]]:
        """The table's rows and the class's runs as last refreshed."""
        with self._lock:
            return list(self.rows.values()), dict(self.runs)

    def tabs(self) -> int:
        """Student tabs in the class now."""
        with self._lock:
            return len(self.students)

    def shards(self) -> list[ShardState]:
        """The servers of the class: none to show, it is this one."""
        return []

    # -- state, read in the loop thread ----------------------------------------------------
    def refresh(self, lang: str = DEFAULT) -> None:
        """Ask every session for its row and run point, in the language ``lang`` (they arrive within a frame)."""
        t = language(lang)
        with self._lock:
            students = dict(self.students)
        for client_id, student in students.items():
            student.session.call_soon(lambda c=client_id, s=student: self._note(c, s, t))

    def _note(self, client_id: int, student: Student, t: Translate) -> None:
        session, run = student.session, student.session.runs
        setup = session.setup()
        if student.setup is not None and setup != student.setup:
            student.change, student.changed_at = _describe(student.setup, setup), time.monotonic()
        student.setup = setup
        if session.error:
            state = "error"
        elif run.fall is not None:
            state = "fallen"
        else:
            state = "paused" if session.paused else "walking"
        gait = run.params.gait
        name = student.name or t("tab {number}").format(number=client_id)
        speed = run.mean_speed()
        robot = (run.params.variant, run.params.sim.engine)
        row = Row(name, state, run.step_count, speed, gait.v_d, gait.strategy, *robot, change_text(student.change, t),
                  student.changed_at, {k: v.passed for k, (_, v) in student.results.items()},
                  {k: said for k, (said, _) in student.results.items() if said.strip()},
                  {k: v.detail for k, (_, v) in student.results.items()})  # fmt: skip
        point = RunPoint(name, gait.v_d, speed, run.fall is not None, gait.strategy, *robot, gait.T_step)
        with self._lock:
            if client_id in self.students:
                self.rows[client_id] = row
                if run.step_count > 0:
                    self.runs[(session.key, run.number)] = point


def copy_box(link: str, t: Translate = N_) -> str:
    """HTML of a field with ``link`` and a Copy button (it works on http://, where the clipboard API is missing)."""
    safe = escape(link, quote=True)
    label, copy, open_it = (
        escape(t(text), quote=True) for text in (N_("Link to this setup"), N_("Copy"), N_("open the link"))
    )
    copied = escape(json.dumps(t(N_("Copied"))), quote=True)  # a JavaScript string in an HTML attribute
    return (
        '<div style="display:flex;gap:4px;align-items:center">'
        f'<input readonly value="{safe}" style="flex:1;min-width:0;font-size:12px" '
        f'onfocus="this.select()" aria-label="{label}"/>'
        "<button onclick=\"const f=this.previousElementSibling;f.select();document.execCommand('copy');"
        f'this.textContent={copied}">{copy}</button></div>'
        f'<a href="{safe}" target="_blank" style="font-size:12px">{open_it}</a>'
    )


EXERCISE_KEYS = tuple(exercise.key for exercise in EXERCISES)
