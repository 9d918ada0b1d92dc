"""The teacher's page: a second viser server on 127.0.0.1 only, so no student on the network can reach it.

It runs the teacher's own robot (its setup is what "Send my setup to all" sends), and
beside it the class: how to join (URL, LAN address, QR code), a live table of every
student tab, buttons that act on all of them, which folders students see, and the
class chart that pools every student's runs.
"""

from __future__ import annotations

import sys
import threading
import time
import traceback
from collections.abc import Callable
from html import escape
from typing import Protocol

import numpy as np
import plotly.graph_objects as go
import segno
import viser

from app.classroom.results import results_csv
from app.classroom.room import EXERCISE_KEYS, Row, RunPoint, ShardState
from app.classroom.scenario import FOLDER_KEYS
from app.page.folders import Value
from app.page.images import image_html
from app.page.language import LANGUAGES, N_, Translate, accepted
from app.page.layout import Layout, set_up_page
from app.page.texts import Texts
from app.viser_internals import request_header

TEACHER_HOST = "127.0.0.1"
"""The teacher's page listens on this machine's loopback only."""
LABEL = N_("Biped Lab · teacher")
"""The name at the top of the page's panel."""
REFRESH_SECONDS, CHART_SECONDS = 1.0, 2.0
"""Wall seconds between table refreshes, and between class chart redraws (when a run changed)."""
QR_MODULE_PX = 12
"""Pixels per QR module: about 400 px for a class URL, readable across a classroom from a projector."""
QR_ALT = N_("QR code of the class page's address, {url}")
"""The QR code's alt text."""
KEYS = N_("Students' single-key shortcuts")
KEYS_HINT = N_(
    "Off: Space and the letter keys do nothing on any student page, tabs that join later included (they clash"
    " with screen readers); each student can also turn their own off."
)
KEYS_SAID = {
    True: N_("Single-key shortcuts allowed on student pages (each student can still turn their own off)."),
    False: N_("Single-key shortcuts off on every student page."),
}
"""The class-wide shortcuts switch and what the page says when it is used."""
CLASS_LANGUAGE = N_("Class language")
CLASS_LANGUAGE_HINT = N_(
    "The language of every student page; a student who chose one (the Language menu, or lang= in a link)"
    " keeps theirs. Tabs that join later open in it."
)
EACH_BROWSER = N_("(each browser's own)")
"""The class-wide language: a student page opens in its browser's language until the teacher chooses one."""
FOLDER_STATES = (N_("shown"), N_("locked"), N_("hidden"))
STATES = {"walking": N_("walking"), "fallen": N_("fallen"), "paused": N_("paused"), "error": N_("error")}
"""A student's state (`Row.state`) as the table says it."""
RESULTS_FILE = "class-results.csv"
"""The name of the teacher's download of the class's results."""
LAW_COLORS = {"regression": "#1f77b4", "thesis": "#d62728", "deadbeat": "#2ca02c", "raibert": "#9467bd"}


def qr_image(text: str, module_px: int = QR_MODULE_PX) -> np.ndarray:
    """A QR code of ``text`` as an RGB image (black on white, with the standard quiet zone)."""
    matrix = np.array(segno.make(text, error="m").matrix, dtype=bool)
    matrix = np.pad(matrix, 4)
    pixels = np.where(matrix, 0, 255).astype(np.uint8)
    pixels = np.kron(pixels, np.ones((module_px, module_px), dtype=np.uint8))
    return np.repeat(pixels[:, :, None], 3, axis=2)


PREDICTION_SHOWN = 60
"""Characters of a student's prediction the table shows beside the exercise's mark."""


def _ago(seconds: float, t: Translate) -> str:
    if seconds < 90:
        return t("{seconds} s ago").format(seconds=f"{seconds:.0f}")
    return t("{minutes} min ago").format(minutes=f"{seconds / 60:.0f}")


def table_html(rows: list[Row], now: float, t: Translate = N_) -> str:
    """The students' table, in ``t``'s language."""
    if not rows:
        return "<p>" + t("No student tab yet: they join with the class URL or the QR code.") + "</p>"
    head = tuple(
        map(
            t,
            (
                N_("Name"),
                N_("State"),
                N_("Steps"),
                N_("Mean speed / v_d"),
                N_("Law"),
                N_("Last change"),
                N_("Exercises"),
            ),
        )
    )
    hall = any(row.shard for row in rows)
    if hall:
        head = (t(N_("Shard")), *head)
    colors = {"walking": "#1a7f37", "fallen": "#c62828", "paused": "#555", "error": "#c62828"}
    body = []
    for row in sorted(rows, key=lambda r: r.name.lower()):
        speed = f"{row.mean_speed:.2f}" if row.mean_speed is not None else "–"
        done = " ".join(
            ("✅" if row.exercises[k] else "❌")
            + str(i + 1)
            + (f" <small>“{escape(row.predictions[k][:PREDICTION_SHOWN])}”</small>" if k in row.predictions else "")
            for i, k in enumerate(EXERCISE_KEYS)
            if k in row.exercises
        )
        cells = (
            f"<b>{escape(row.name)}</b>",
            f'<span style="color:{colors[row.state]}"><b>{t(STATES[row.state])}</b></span>',
            str(row.steps),
            f"{speed} / {row.v_d:.2f}",
            f"{escape(row.law)}<br><small>{escape(robot_text(row.variant, row.engine, t))}</small>",
            f"{escape(row.change)}<br><small>{_ago(now - row.changed_at, t)}</small>",
            done or "–",
        )
        if hall:
            cells = (escape(row.shard), *cells)
        body.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
    style = "border-collapse:collapse;width:100%;font-size:0.85em"
    cell = "th,td{border-bottom:1px solid #ddd;padding:3px 4px;text-align:left;vertical-align:top}"
    header = "".join(f"<th>{h}</th>" for h in head)
    return f'<style>{cell}</style><table class="class-table" style="{style}"><tr>{header}</tr>{"".join(body)}</table>'


def shards_html(shards: list[ShardState], now: float, t: Translate = N_) -> str:
    """The lecture hall's servers, each with its tabs, and the last loss of each that was lost ("" for one server)."""
    lines = []
    for shard in shards:
        tabs = t("{count} tabs").format(count=shard.tabs) if shard.tabs is not None else t("unreachable")
        title = t("Shard {name}").format(name=shard.name)
        line = f"<b>{escape(title)}</b> · {tabs}"
        if shard.lost_at is not None:
            lost = t("lost {ago} with {count} students").format(ago=_ago(now - shard.lost_at, t), count=shard.lost)
            back = t("restarting") if shard.back_at is None else t("serving again")
            line += f' · <span style="color:#c62828"><b>{lost}</b></span>, {back}'
        lines.append(line)
    return '<p style="font-size:0.85em" role="status">' + "<br>".join(lines) + "</p>" if lines else ""


def robot_text(variant: str, engine: str, t: Translate = N_) -> str:
    """The robot version, and the engine when it is not pymunk (the default)."""
    return variant if engine == "pymunk" else t("{variant} on {engine}").format(variant=variant, engine=engine)


def class_figure(points: list[RunPoint], t: Translate = N_) -> go.Figure:
    """Mean speed against v_d of every run of the class, by law; falls marked with a cross."""
    figure = go.Figure()
    figure.add_scatter(
        x=[-0.2, 1.5], y=[-0.2, 1.5], mode="lines", name="v = v_d", line={"color": "#999", "dash": "dash"}
    )
    for law in sorted({p.law for p in points}):
        mine = [p for p in points if p.law == law]
        figure.add_scatter(
            x=[p.v_d for p in mine],
            y=[p.mean_speed if p.mean_speed is not None else 0.0 for p in mine],
            mode="markers",
            name=law,
            text=[
                f"{p.name}: {robot_text(p.variant, p.engine, t)}, T_step {p.T_step:.2f} s"
                + (t(", fell") if p.fell else "")
                for p in mine
            ],
            marker={
                "color": LAW_COLORS.get(law, "#ff7f0e"),
                "symbol": ["x" if p.fell else "circle" for p in mine],
                "size": [14 if p.fell else 10 for p in mine],
            },
        )
    figure.update_layout(
        title=t("The class's runs: mean speed against v_d (× fell)"),
        xaxis_title="v_d [m/s]",
        yaxis_title=t("mean speed [m/s]"),
        margin={"l": 50, "r": 10, "t": 40, "b": 40},
        legend={"orientation": "h", "y": -0.25},
    )
    return figure


class Desk(Protocol):
    """What the teacher's page asks of the teacher's own robot (its session)."""

    gui: viser.GuiApi
    """The page's GuiApi, which translates what is added to it (`app.page.texts.TranslatedGui`)."""
    texts: Texts

    def setup(self) -> tuple[str, dict[str, Value]]: ...
    def set_paused(self, paused: bool) -> None: ...
    def call_soon(self, action: Callable[[], None]) -> None: ...
    def layout(self, gui: viser.GuiApi, camera: viser.CameraHandle | None = None) -> Layout: ...
    def fold_side(self) -> None: ...
    def set_language(self, code: str, own: bool = True) -> None: ...


class Class(Protocol):
    """What the teacher's page asks of the class: one server's `Classroom`, or a lecture hall's every server
    (`app.hall.hall.Hall`). The commands only queue work; rows and runs are those last refreshed."""

    def send_setup(self, variant: str, values: dict[str, Value]) -> int: ...
    def reset_all(self) -> None: ...
    def pause_all(self, paused: bool) -> None: ...
    def arrange_all(self, hidden: frozenset[str], locked: frozenset[str]) -> None: ...
    def allow_keys(self, allowed: bool) -> None: ...
    def set_language(self, code: str | None) -> None: ...
    def refresh(self, lang: str) -> None:
        """Rows and runs anew, their texts in the language ``lang``."""
        ...

    def snapshot(self) -> tuple[list[Row], dict[tuple, RunPoint]]: ...
    def shards(self) -> list[ShardState]: ...


class TeacherPage:
    """The teacher's server, its own robot, and the class panel."""

    def __init__(
        self,
        classroom: Class,
        port: int,
        new_session: Callable[[viser.ViserServer], Desk],
        class_url: Callable[[], str],
        lan_url: str | None,
    ) -> None:
        """``new_session``: the teacher's own robot, built on this page's server; ``class_url``: where students
        open the class; ``lan_url``: this machine's address on the class network (None: not listening there)."""
        self._classroom, self._class_url, self._lan_url = classroom, class_url, lan_url
        self.server = viser.ViserServer(host=TEACHER_HOST, port=port, label=LABEL, verbose=False)
        set_up_page(self.server)
        self.session = new_session(self.server)
        self.session.set_paused(True)  # The teacher's robot costs the class nothing until Play.
        gui, self._t = self.session.gui, self.session.texts  # the teacher page's language (its own menu)
        self.layout = self.session.layout(gui)
        panel = gui.add_panel()
        with panel.add_tab(N_("Class"), icon=viser.Icon.USERS):
            self.hall = gui.add_html("")
            self.table = gui.add_html(table_html([], time.monotonic(), self._t))
            with gui.add_folder(N_("Everyone")):
                self.send = gui.add_button(N_("Send my setup to all"), icon=viser.Icon.SEND)
                self.reset_all = gui.add_button(N_("Reset all"), icon=viser.Icon.REFRESH)
                self.pause_all = gui.add_button(N_("Pause all"), icon=viser.Icon.PLAYER_PAUSE)
                self.play_all = gui.add_button(N_("Play all"), icon=viser.Icon.PLAYER_PLAY)
                self.download = gui.add_button(
                    N_("Download class results"),
                    icon=viser.Icon.DOWNLOAD,
                    hint=N_("One CSV file: every student's runs, and their exercises with prediction and verdict."),
                )
                self.keys = gui.add_checkbox(KEYS, True, hint=KEYS_HINT)
                self.language = gui.add_dropdown(
                    CLASS_LANGUAGE,
                    (EACH_BROWSER, *LANGUAGES.values()),
                    initial_value=EACH_BROWSER,
                    hint=CLASS_LANGUAGE_HINT,
                )
                self.said = gui.add_markdown("")
            with gui.add_folder(N_("Student panels")):  # Open: viser's folder header is not reachable by Tab.
                self.folders = {
                    title: gui.add_dropdown(title, FOLDER_STATES, initial_value="shown")
                    for title in FOLDER_KEYS.values()
                }
                self.arrange = gui.add_button(N_("Apply to all"), icon=viser.Icon.LOCK)
            self.layout.add_toggles(False)
        with panel.add_tab(N_("Join"), icon=viser.Icon.QRCODE):
            self.join = gui.add_markdown("")
            self.qr = gui.add_html(self._qr())
        with panel.add_tab(N_("Class chart"), icon=viser.Icon.CHART_DOTS):
            self.chart = gui.add_plotly(class_figure([], self._t), aspect=1.0)
        self._t.on_switch(self._say_again)
        panel.dock_right()
        panel.set_width(480)
        self.session.fold_side()  # The teacher's own charts fold to a rail: the robot and the class show.
        self._redraw = False  # the class chart is drawn again (the page's language changed)
        self.server.on_client_connect(self._browser_language)
        self._wire()
        self.show_join()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._refresh_loop, name="biped-lab-teacher", daemon=True)
        self._thread.start()

    @property
    def port(self) -> int:
        return self.server.get_port()

    def url(self) -> str:
        return f"http://{TEACHER_HOST}:{self.port}"

    def _browser_language(self, client: viser.ClientHandle) -> None:
        """The page in the teacher's browser's language, until the teacher chooses one in the panel."""
        code = next(accepted(request_header(self.server, client, "Accept-Language")), None)
        if code is not None:
            self.session.set_language(code, own=False)

    def _qr(self) -> str:
        return image_html(qr_image(self._class_url()), self._t(QR_ALT).format(url=self._class_url()))

    def _say_again(self) -> None:
        """After a switch of the page's language: its texts made on the fly, in the new one."""
        self.server.gui.set_panel_label(self._t(LABEL))
        self.show_join()
        self.qr.content = self._qr()
        self.said.content = ""
        self._redraw = True

    def show_join(self) -> None:
        t = self._t
        lan = "\n\n" + t("On this network: **{url}**").format(url=self._lan_url) if self._lan_url else ""
        self.join.content = (
            "### "
            + t("Join the class")
            + "\n\n"
            + t("Open **{url}**").format(url=self._class_url())
            + lan
            + "\n\n"
            + t("or scan:")
        )

    def _wire(self) -> None:
        classroom, session = self._classroom, self.session

        def send() -> None:
            count = classroom.send_setup(*session.setup())
            sent = self._t("Sent my setup to {count} tab.") if count == 1 else self._t("Sent my setup to {count} tabs.")
            self.said.content = sent.format(count=count)

        self.send.on_click(lambda _: session.call_soon(send))
        self.reset_all.on_click(lambda _: classroom.reset_all())
        self.pause_all.on_click(lambda _: classroom.pause_all(True))
        self.play_all.on_click(lambda _: classroom.pause_all(False))

        def download(event: viser.GuiEvent) -> None:
            if event.client is not None:
                content = results_csv(*classroom.snapshot()).encode()
                event.client.send_file_download(RESULTS_FILE, content, save_immediately=True)

        self.download.on_click(download)

        def arrange(_: object) -> None:
            states = {title: self._t.source(handle.value, FOLDER_STATES) for title, handle in self.folders.items()}
            hidden = frozenset(t for t, s in states.items() if s == "hidden")
            locked = frozenset(t for t, s in states.items() if s == "locked")
            classroom.arrange_all(hidden, locked)
            changed = ", ".join(f"{self._t(t)} {self._t(s)}" for t, s in states.items() if s and s != "shown")
            said = changed or self._t("every folder shown and free")
            self.said.content = self._t("Student panels: {changed}.").format(changed=said)

        self.arrange.on_click(arrange)

        def allow_keys(event: viser.GuiEvent) -> None:
            allowed = event.target.value is True
            classroom.allow_keys(allowed)
            self.said.content = self._t(KEYS_SAID[allowed])

        self.keys.on_update(allow_keys)

        def teach_language(event: viser.GuiEvent) -> None:
            code = {name: code for code, name in LANGUAGES.items()}.get(str(event.target.value))
            classroom.set_language(code)  # None: each browser's own, for the tabs that join from now on
            name = LANGUAGES[code] if code is not None else self._t(EACH_BROWSER)
            self.said.content = self._t("Class language: {name}.").format(name=name)

        self.language.on_update(teach_language)

    def _refresh_loop(self) -> None:
        drawn: dict[tuple[int, int], RunPoint] | None = {}
        next_chart = 0.0
        while not self._stop.wait(REFRESH_SECONDS):
            if self._redraw:
                self._redraw, drawn, next_chart = False, None, 0.0
            try:
                self._classroom.refresh(self._t.code)
                if not self.server.get_clients():
                    continue  # Nobody watches: the table and chart are not drawn.
                now = time.monotonic()
                rows, runs = self._classroom.snapshot()
                self.hall.content = shards_html(self._classroom.shards(), now, self._t)
                self.table.content = table_html(rows, now, self._t)
                if now >= next_chart and runs != drawn:
                    next_chart, drawn = now + CHART_SECONDS, runs
                    self.chart.figure = class_figure(list(runs.values()), self._t)
            except Exception as error:  # Say so on stderr and keep the page live: the next refresh tries again.
                traceback.print_exception(error, file=sys.stderr)

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        self.server.stop()
