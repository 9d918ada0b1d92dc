"""A session's actions for the loop thread: what its browser, its class or its server asks, queued from any
thread and run by the loop before a frame."""

from __future__ import annotations

import queue
from collections.abc import Callable

MAX_QUEUED = 1000
"""Actions from the browser a session holds; beyond them (a client flooding the server) they are dropped."""


class Actions:
    """A queue of actions, run in order by `run` (in the loop thread)."""

    def __init__(self) -> None:
        self._queue: queue.SimpleQueue[tuple[Callable[[], None], bool]] = queue.SimpleQueue()

    def __len__(self) -> int:
        """How many actions wait."""
        return self._queue.qsize()

    def put(self, action: Callable[[], None], heavy: bool = False) -> None:
        """Queue a browser's action; dropped while MAX_QUEUED wait (a flood). ``heavy``: it restarts the run or
        toggles a recording (each rebuilds the run or the scene), one a frame."""
        if self._queue.qsize() < MAX_QUEUED:
            self._queue.put((action, heavy))

    def soon(self, action: Callable[[], None]) -> None:
        """Queue the server's own ``action`` (never dropped)."""
        self._queue.put((action, False))

    def run(self) -> None:
        """Run the actions waiting, up to the first heavy one."""
        while not self._queue.empty():
            action, heavy = self._queue.get()
            action()
            if heavy:
                break
