"""A lecture hall: the front on the class URL, the shards, and the teacher's page over all of them, with the
teacher's own robot in this process."""

from __future__ import annotations

import threading
from collections.abc import Callable
from pathlib import Path

from app.classroom.teacher import TeacherPage
from app.hall.front import Front
from app.hall.hall import Fleet, Hall
from app.lab import Lab
from app.page.atlas import Atlas
from app.sim.workers import WorkerPool


class LectureHall:
    """Serves the class URL over ``shards`` (started by ``start_shards`` once the front listens)."""

    def __init__(
        self,
        host: str,
        port: int,
        start_shards: Callable[[str], Fleet],
        teacher_port: int | None,
        lan: str | None = None,
        max_tabs: int | None = None,
        record_dir: Path | None = None,
        atlas: Atlas | None = None,
    ) -> None:
        """``start_shards(class_url)``: the shards (`Fleet`), told the class URL their links give; ``teacher_port``: the
        teacher's page on 127.0.0.1 (None: none; 0: any free port); ``lan``: this machine's address on the class
        network, when listening on all interfaces; ``max_tabs``: the most student tabs in the whole class."""
        self.host, self.lan = host, lan
        self.hall: Hall | None = None
        self.front = Front(host, port, self._place, max_tabs)
        self.hall = Hall(start_shards(self.class_url()), max_tabs)
        self.lab = Lab(WorkerPool(1), record_dir=record_dir, atlas=atlas)
        self.teacher: TeacherPage | None = None
        if teacher_port is not None:
            lan_url = self.url(lan) if lan else None
            self.teacher = TeacherPage(self.hall, teacher_port, self.lab.desk, self.class_url, lan_url)
        self.lab.loop.start()

    @property
    def port(self) -> int:
        return self.front.port

    def url(self, host: str | None = None) -> str:
        return f"http://{host or self.host}:{self.port}"

    def class_url(self) -> str:
        """Where students open the class: the LAN address when listening on all interfaces."""
        return self.url(self.lan) if self.lan else self.url()

    def _place(self, front_host: str) -> str | None:
        return self.hall.place(front_host) if self.hall is not None else None

    def sleep_forever(self) -> None:
        """Serve until interrupted (Ctrl-C)."""
        threading.Event().wait()

    def stop(self) -> None:
        """Stop the front, every shard (each keeps its running recordings), the teacher's page and robot."""
        self.front.stop()
        if self.hall is not None:
            self.hall.stop()
        self.lab.stop()
        if self.teacher is not None:
            self.teacher.stop()
