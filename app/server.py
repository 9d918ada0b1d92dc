"""The Biped Lab server: viser, the real-time loop, and a session per browser (or one shared)."""

from __future__ import annotations

import contextlib
import threading
import warnings
from pathlib import Path

import viser

from app.classroom.room import Classroom
from app.classroom.teacher import TeacherPage
from app.lab import TEACHER, Lab
from app.page.atlas import Atlas
from app.page.language import language
from app.page.layout import set_up_page
from app.page.scene import side_view
from app.page.session import Session
from app.sim.workers import WorkerPool, default_workers
from app.viser_internals import accept_values_only, behind, lean_senders, send_at_once, share_prop_hints, warm_up

SHARED = "shared"
"""The key of the one session in --shared mode."""
ICONS = (
    *(viser.Icon.REFRESH, viser.Icon.PLAYER_PAUSE, viser.Icon.PLAYER_PLAY, viser.Icon.PLAYER_TRACK_NEXT),
    *(viser.Icon.PLAYER_RECORD, viser.Icon.PLAYER_STOP, viser.Icon.CHART_LINE, viser.Icon.CHART_DOTS),
    *(viser.Icon.LAYOUT_GRID, viser.Icon.BOOK, viser.Icon.SCHOOL, viser.Icon.USERS, viser.Icon.LINK),
    *(viser.Icon.SEND, viser.Icon.LOCK, viser.Icon.QRCODE, viser.Icon.DOWNLOAD),
)
"""Every icon the pages show: read at start-up (`warm_up`), not while the first tab waits for its panel."""


class App:
    """Serves the page; per-browser sessions are built on connect and removed on disconnect."""

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = 8080,
        shared: bool = False,
        record_dir: Path | None = None,
        workers: int | None = None,
        max_tabs: int | None = None,
        teacher_port: int | None = None,
        lan: str | None = None,
        atlas: Atlas | None = None,
        front: str | None = None,
        pool: WorkerPool | None = None,
    ) -> None:
        """``workers``: simulation processes (None: one per core but one); ``max_tabs``: tabs served
        at once (None: no limit), a tab beyond them is told the class is full; ``teacher_port``: the
        teacher's page on 127.0.0.1 (None: none; 0: any free port); ``lan``: this machine's address
        on the class network, when listening on all interfaces; ``atlas``: the Atlas tab's on every engine (None:
        each engine's shipped one); ``front``: the class URL when a lecture hall's front sends tabs here
        (`app.hall`; None: this server's own); ``pool``: worker processes already started, in place of
        ``workers`` (a lecture hall's spare shard)."""
        # A tab can close while the loop draws its frame; viser then warns once about that frame.
        warnings.filterwarnings("ignore", message="Queued a .* on a closed connection", category=UserWarning)
        warm_up(ICONS)
        share_prop_hints()
        self.host, self.lan, self._front = host, lan, front
        self.server = viser.ViserServer(host=host, port=port, label="Biped Lab", verbose=False)
        set_up_page(self.server)
        lean_senders(self.server)
        pool = pool or WorkerPool(default_workers() if workers is None else workers)
        self.lab = Lab(pool, lambda: behind(self.server), record_dir, atlas)
        """The loop, its workers and what builds a robot."""
        self.loop, self.workers, self.releaser = self.lab.loop, self.lab.workers, self.lab.releaser
        self.max_tabs = max_tabs
        self._admitted: set[int] = set()
        self._lock = threading.Lock()
        self._building = threading.Lock()
        """Held while a tab's panel is built: viser runs each new tab's callback on its own thread, and
        a class connecting at once would otherwise share the interpreter among them all and stall the
        loop (every running robot) until the last panel is built."""
        self.server.on_client_connect(self._look_from_the_side)
        self.classroom = Classroom(self.server, self.loop, self.class_url)
        self.teacher: TeacherPage | None = None
        if teacher_port is not None and not shared:
            lan_url = self.url(lan) if lan else None
            self.teacher = TeacherPage(self.classroom, teacher_port, self.lab.desk, self.class_url, lan_url)
        if shared:
            self.loop.add(SHARED, self.lab.session(self.server, None, self.loop.capacity))
        else:
            self.server.on_client_connect(self._connect)
            self.server.on_client_disconnect(self._disconnect)
        self.loop.start()

    @property
    def port(self) -> int:
        """The port really listened on (viser moves on when the asked one is taken)."""
        return self.server.get_port()

    def url(self, host: str | None = None) -> str:
        return f"http://{host or self.host}:{self.port}"

    def class_url(self) -> str:
        """Where students open the class: the front's, or the LAN address when listening on all interfaces."""
        if self._front is not None:
            return self._front
        return self.url(self.lan) if self.lan else self.url()

    @property
    def sessions(self) -> dict[object, Session]:
        """Live student sessions by client id (SHARED in --shared mode); not the teacher's nor any ghost."""
        return {k: s for k, s in self.loop.sessions().items() if isinstance(s, Session) and k != TEACHER}

    def _look_from_the_side(self, client: viser.ClientHandle) -> None:
        send_at_once(self.server, client)
        side_view(client.camera)

    def _connect(self, client: viser.ClientHandle) -> None:
        with self._lock:
            full = self.max_tabs is not None and len(self._admitted) >= self.max_tabs
            if not full:
                self._admitted.add(client.client_id)
        if full:
            t = language(self.classroom.language_of(client)[0])
            client.gui.add_markdown(
                t(
                    "**This class is full:** this server runs at most {tabs} tabs at once and all are in use. "
                    "Reload this page when a tab has been closed, or ask your teacher."
                ).format(tabs=self.max_tabs)
            )
            return
        try:
            with self._building:
                if client.client_id not in self.server.get_clients():
                    with self._lock:
                        self._admitted.discard(client.client_id)
                    return  # The tab closed while it waited for its turn.
                accept_values_only(client.gui)
                lang, own = self.classroom.language_of(client)
                session = self.lab.session(self.server, client, self.loop.capacity, lang)
                if own:
                    session.set_language(lang)  # the student's own: the class's language leaves it
                self.classroom.join(client, session)
        except Exception as error:
            t = language(self.classroom.language_of(client)[0])
            said = t("**Biped Lab could not start a robot for this tab:** `{error}`")
            client.gui.add_markdown(said.format(error=error))
            raise
        with self._lock:
            if client.client_id in self.server.get_clients():
                self.loop.add(client.client_id, session)
                return
        self.classroom.leave(client.client_id)
        session.close()  # The tab closed while its panel was being built.

    def _disconnect(self, client: viser.ClientHandle) -> None:
        with self._lock:
            self._admitted.discard(client.client_id)
            session = self.loop.remove(client.client_id)
            self.classroom.leave(client.client_id)
        if session is not None:
            session.close()
            with contextlib.suppress(RuntimeError):  # The server is stopping: the file worker is shut down.
                self.releaser.request()

    def stop(self) -> None:
        """Stop the loop and the worker, keep any running recordings (waits for the file worker), stop serving."""
        self.lab.stop()
        if self.teacher is not None:
            self.teacher.stop()
        self.server.stop()
