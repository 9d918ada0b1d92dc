"""The lecture hall's class: the teacher's commands sent to every shard, their rows gathered, lost shards
restarted, and new tabs sent to the least-loaded shard (`app.hall.front`).

A shard is seen through :class:`Shard`: a process on this machine (`app.hall.process`) or
one on a Dask worker (`app.hall.cluster`). The hall keeps the teacher's class-wide rules and gives
them again to a shard that was restarted.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

from app.classroom.room import ClassRules, Row, RunPoint, ShardState
from app.hall.shard import ShardLostError
from app.page.folders import Value
from app.page.language import DEFAULT

WATCH_SECONDS = 0.25
"""Wall seconds between looks at every shard (alive, and how many tabs it serves)."""
PENDING_SECONDS = 5.0
"""How long a tab sent to a shard counts there before the shard lists it (a browser that never came)."""


class Shard(Protocol):
    """What the hall asks of one shard."""

    name: str

    def address(self, front_host: str) -> str:
        """``host:port`` of its class server, as a browser that reached the front at ``front_host`` reaches it."""
        ...

    def alive(self) -> bool: ...
    def call(self, method: str, *args: Any) -> Any:
        """``method`` of its class (`app.hall.shard.EXPOSED`); `ShardLostError` when it cannot answer."""
        ...

    def start(self) -> None:
        """Start it again on its own port."""
        ...

    def stop(self) -> None: ...


@dataclass
class Fleet:
    """The shards of a hall, and what frees what they share once they have stopped (a cluster's client)."""

    shards: list[Shard]
    release: Callable[[], None] = lambda: None


@dataclass
class _Seen:
    """What the hall knows of one shard."""

    tabs: int | None = 0
    pending: list[float] = field(default_factory=list)  # wall times of the tabs sent to it that it does not list yet
    rows: tuple[list[Row], dict[tuple, RunPoint]] = ([], {})
    lost: int = 0
    lost_at: float | None = None
    back_at: float | None = None

    def load(self, now: float) -> int:
        self.pending = [t for t in self.pending if now - t < PENDING_SECONDS]
        return (self.tabs or 0) + len(self.pending)

    def counted(self, tabs: int) -> None:
        """The shard lists ``tabs`` tabs: those it gained are no longer pending."""
        gained = tabs - (self.tabs or 0)
        if gained > 0:
            del self.pending[:gained]
        self.tabs = tabs


class Hall:
    """Every shard's class as one (`app.classroom.teacher.Class`), and the tabs' placement over the shards."""

    def __init__(self, fleet: Fleet, max_tabs: int | None = None) -> None:
        """``max_tabs``: the most student tabs in the whole class (None: no limit)."""
        self._shards, self._release, self.max_tabs = list(fleet.shards), fleet.release, max_tabs
        self._seen = {shard.name: _Seen() for shard in self._shards}
        self._rules = ClassRules()
        self._restarting: set[str] = set()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._watcher = threading.Thread(target=self._watch, name="biped-lab-hall", daemon=True)
        self._watcher.start()

    # -- the front's question -------------------------------------------------------------
    def place(self, front_host: str) -> str | None:
        """``host:port`` of the least-loaded shard for a new tab, counted there; None when the class is full."""
        now = time.monotonic()
        with self._lock:
            up = [s for s in self._shards if self._seen[s.name].tabs is not None]
            loads = {s.name: self._seen[s.name].load(now) for s in up}
            if not up or (self.max_tabs is not None and sum(loads.values()) >= self.max_tabs):
                return None
            shard = min(up, key=lambda s: loads[s.name])
            self._seen[shard.name].pending.append(now)
        return shard.address(front_host)

    # -- the teacher's commands -------------------------------------------------------------
    def _each(self, method: str, *args: Any) -> list[Any]:
        """``method`` on every shard that answers; what each answered."""
        answers = []
        for shard in self._shards:
            with contextlib.suppress(ShardLostError):  # The watcher restarts it, and gives it the rules.
                answers.append(shard.call(method, *args))
        return answers

    def send_setup(self, variant: str, values: dict[str, Value]) -> int:
        return sum(self._each("send_setup", variant, values))

    def reset_all(self) -> None:
        self._each("reset_all")

    def pause_all(self, paused: bool) -> None:
        self._each("pause_all", paused)

    def arrange_all(self, hidden: frozenset[str], locked: frozenset[str]) -> None:
        with self._lock:
            self._rules = replace(self._rules, hidden=hidden, locked=locked)
        self._each("arrange_all", hidden, locked)

    def allow_keys(self, allowed: bool) -> None:
        with self._lock:
            self._rules = replace(self._rules, keys=allowed)
        self._each("allow_keys", allowed)

    def set_language(self, code: str | None) -> None:
        with self._lock:
            self._rules = replace(self._rules, language=code)
        self._each("set_language", code)

    def _teach(self, shard: Shard) -> None:
        """Give a restarted shard the class-wide rules the teacher set."""
        with self._lock:
            rules = self._rules
        if (rules.hidden, rules.locked) != (frozenset(), frozenset()):
            shard.call("arrange_all", rules.hidden, rules.locked)
        if not rules.keys:
            shard.call("allow_keys", False)
        if rules.language is not None:
            shard.call("set_language", rules.language)

    # -- the class's state ------------------------------------------------------------------
    def refresh(self, lang: str = DEFAULT) -> None:
        """Each shard's rows and runs as it last refreshed them; ask them to refresh in the language ``lang`` (they
        do within a frame)."""
        for shard in self._shards:
            try:
                rows, runs = shard.call("snapshot")
                shard.call("refresh", lang)
            except ShardLostError:
                continue
            with self._lock:
                self._seen[shard.name].rows = (
                    [replace(row, shard=shard.name) for row in rows],
                    {(shard.name, *key): replace(point, shard=shard.name) for key, point in runs.items()},
                )

    def snapshot(self) -> tuple[list[Row], dict[tuple, RunPoint]]:
        with self._lock:
            seen = list(self._seen.values())
        rows = [row for s in seen for row in s.rows[0]]
        runs = {key: point for s in seen for key, point in s.rows[1].items()}
        return rows, runs

    def shards(self) -> list[ShardState]:
        with self._lock:
            return [
                ShardState(shard.name, shard.address(""), seen.tabs, seen.lost, seen.lost_at, seen.back_at)
                for shard in self._shards
                for seen in (self._seen[shard.name],)
            ]

    # -- watching ---------------------------------------------------------------------------
    def _watch(self) -> None:
        while not self._stop.wait(WATCH_SECONDS):
            for shard in self._shards:
                with self._lock:
                    if self._stop.is_set() or shard.name in self._restarting:
                        continue
                try:
                    if not shard.alive():
                        raise ShardLostError(shard.name)
                    tabs = shard.call("tabs")
                except ShardLostError:
                    with self._lock:
                        self._restarting.add(shard.name)
                    threading.Thread(target=self._restart, args=(shard,), daemon=True).start()
                    continue
                with self._lock:
                    self._seen[shard.name].counted(tabs)

    def _restart(self, shard: Shard) -> None:
        """Note the loss (the students it served), start it again on its port, and give it the rules."""
        with self._lock:
            seen = self._seen[shard.name]
            if seen.tabs is not None:
                seen.lost, seen.lost_at, seen.back_at = seen.tabs, time.monotonic(), None  # at the last look
            seen.tabs, seen.pending, seen.rows = None, [], ([], {})
        try:
            shard.stop()
            if not self._stop.is_set():
                shard.start()
                self._teach(shard)
                with self._lock:
                    seen.tabs, seen.back_at = 0, time.monotonic()
        except (ShardLostError, OSError):
            pass  # The next look tries again.
        finally:
            with self._lock:
                self._restarting.discard(shard.name)

    def stop(self) -> None:
        """Stop watching and stop every shard."""
        with self._lock:
            self._stop.set()
        self._watcher.join(timeout=5.0)
        with ThreadPoolExecutor(max_workers=len(self._shards) or 1) as stopping:  # each keeps its recordings
            list(stopping.map(lambda shard: shard.stop(), self._shards))
        self._release()
