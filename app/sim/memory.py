"""Giving memory back after a tab closes, in the server and in its worker process, and collecting cycles rarely."""

from __future__ import annotations

import contextlib
import ctypes
import gc
import threading
from concurrent.futures import Executor


def trim_heap() -> None:
    """Hand the heap glibc keeps after frees back to the system (``malloc_trim``)."""
    with contextlib.suppress(OSError, AttributeError):  # Not glibc: nothing to trim.
        ctypes.CDLL(None).malloc_trim(0)


def release_memory() -> None:
    """Free what closed tabs left now (sessions sit in reference cycles), then hand freed heap back to the system."""
    gc.collect()
    trim_heap()


class Releaser:
    """Runs :func:`release_memory` on an executor, one run for all the tabs that closed meanwhile.

    A collection walks the whole heap and holds every thread up while it does: a class
    leaving (or reloading) at once would otherwise stall every other tab once per tab.
    The server makes one and passes it to every session, whose recordings' deliveries share it.
    """

    def __init__(self, executor: Executor) -> None:
        self._executor = executor
        self._queued = False
        self._lock = threading.Lock()
        self.runs = 0

    def request(self) -> None:
        """Release memory soon (no new run if one is already waiting)."""
        with self._lock:
            if self._queued:
                return
            self._queued = True
        self._executor.submit(self._run)

    def _run(self) -> None:
        with self._lock:
            self._queued = False
        self.runs += 1
        release_memory()


COLLECTION_THRESHOLDS = (100_000, 50, 1000)
"""Allocations before a young collection, and young (then middle) collections before an older one.
Python's defaults are a few hundred to a few thousand allocations and 10, 10."""


def collect_rarely() -> None:
    """Run the cyclic garbage collector less often in the server.

    The server's heap holds every tab's GUI and scene handles; a collection of the
    older generations walks all of it, in the middle of a frame. Closed tabs, the
    cycles that matter, are collected when they close (:func:`release_memory`).
    """
    gc.set_threshold(*COLLECTION_THRESHOLDS)
