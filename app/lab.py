"""What builds and runs robots in one process: the real-time loop, its worker processes, the file worker, the
memory releaser and the atlases. The class server (`app.server.App`) and the lecture hall's front
(`app.hall.hall`) each have one."""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import viser

from app.page.atlas import Atlas, Atlases
from app.page.language import DEFAULT
from app.page.session import Session
from app.sim.loop import Capacity, RealTimeLoop
from app.sim.memory import Releaser
from app.sim.workers import WorkerPool
from app.viser_internals import wake_held

TEACHER = "teacher"
"""The loop's key of the teacher's own robot."""


class Lab:
    """The loop over the ``workers``' simulation processes, and a robot (`Session`) on any viser page."""

    def __init__(
        self,
        workers: WorkerPool,
        behind: Callable[[], int] = lambda: 0,
        record_dir: Path | None = None,
        atlas: Atlas | None = None,
    ) -> None:
        """``behind``: how many browsers viser has not yet sent what was queued (`RealTimeLoop`);
        ``record_dir``: where recordings are also kept; ``atlas``: the Atlas tab's (None: each engine's own)."""
        self.workers = workers
        """The worker processes that run the sessions' simulations."""
        self.loop: RealTimeLoop[Session] = RealTimeLoop(self.workers, behind=behind, drawn=wake_held)
        self.files = ThreadPoolExecutor(max_workers=1, thread_name_prefix="biped-lab-files")
        """Writes recordings and frees memory, off the loop thread."""
        self.releaser = Releaser(self.files)
        """Frees memory on the file worker after tabs close and recordings are delivered: one for all."""
        self._record_dir = record_dir
        self._atlases = Atlases(atlas)

    def session(
        self,
        server: viser.ViserServer,
        owner: viser.ClientHandle | None,
        capacity: Capacity | None,
        lang: str = DEFAULT,
    ) -> Session:
        """A new robot on ``server``'s page (``owner``'s tab, or None: everyone's), in the language ``lang``."""
        gui, scene = (server.gui, server.scene) if owner is None else (owner.gui, owner.scene)
        return Session(
            server,
            gui,
            scene,
            owner,
            self.files,
            self.releaser,
            self.loop.new_key(),
            self._atlases,
            self._record_dir,
            capacity,
            lang=lang,
        )

    def desk(self, server: viser.ViserServer) -> Session:
        """The teacher's own robot on ``server``'s page, run by the loop (`TeacherPage`'s ``new_session``)."""
        session = self.session(server, None, None)
        self.loop.add(TEACHER, session)
        return session

    def stop(self) -> None:
        """Stop the loop and its workers, and keep any running recordings (waits for the file worker)."""
        self.loop.stop()
        for session in self.loop.sessions().values():
            session.close()
        self.files.shutdown(wait=True)
