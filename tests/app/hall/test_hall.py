"""The lecture hall's class over fake shards: placement, the class-wide limit, the commands, a lost shard."""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import Any

import pytest
from helpers import wait_until

from app.classroom.room import Row, RunPoint
from app.hall.hall import PENDING_SECONDS, Fleet, Hall
from app.hall.shard import ShardLostError


def row(name: str, v_d: float = 0.6) -> Row:
    return Row(name, "walking", 3, 0.5, v_d, "regression", "thesis", "pymunk", "joined", time.monotonic(), {})


class FakeShard:
    """A shard in memory: its tabs, its rows, the calls it got; ``up`` False plays a dead one."""

    def __init__(self, name: str, tabs: int = 0) -> None:
        self.name, self.tabs, self.up, self.starts = name, tabs, True, 0
        self.rows: list[Row] = []
        self.calls: list[tuple[str, tuple[Any, ...]]] = []

    def address(self, front_host: str) -> str:
        return f"{front_host}:{9000 + int(self.name)}"

    def alive(self) -> bool:
        return self.up

    def call(self, method: str, *args: Any) -> Any:
        if not self.up:
            raise ShardLostError(self.name)
        self.calls.append((method, args))
        answers = {"tabs": self.tabs, "snapshot": (self.rows, self._runs()), "send_setup": len(self.rows)}
        return answers.get(method)

    def _runs(self) -> dict[tuple[int, int], RunPoint]:
        return {
            (i, 1): RunPoint(r.name, r.v_d, 0.5, False, r.law, r.variant, r.engine, 0.4)
            for i, r in enumerate(self.rows)
        }

    def start(self) -> None:
        self.up, self.rows, self.tabs = True, [], 0
        self.starts += 1

    def stop(self) -> None:
        pass

    def called(self, method: str) -> list[tuple[Any, ...]]:
        return [args for name, args in self.calls if name == method]


@pytest.fixture
def shards() -> list[FakeShard]:
    return [FakeShard("1"), FakeShard("2")]


@pytest.fixture
def hall(shards: list[FakeShard]) -> Iterator[Hall]:
    hall = Hall(Fleet(list(shards)), max_tabs=5)
    yield hall
    hall.stop()


def test_a_new_tab_goes_to_the_least_loaded_shard_counting_those_on_their_way(
    hall: Hall, shards: list[FakeShard]
) -> None:
    shards[0].tabs = 2
    wait_until(lambda: hall.shards()[0].tabs == 2, what="the watcher to count shard 1's tabs")
    assert [hall.place("h") for _ in range(3)] == ["h:9002", "h:9002", "h:9001"]  # 2+0, 2+1, then 2+2: a tie


def test_a_tab_the_shard_lists_is_no_longer_counted_as_on_its_way(hall: Hall, shards: list[FakeShard]) -> None:
    assert hall.place("h") == "h:9001"
    shards[0].tabs = 1  # it arrived
    wait_until(lambda: hall.shards()[0].tabs == 1, what="the watcher to count it")
    assert hall.place("h") == "h:9002"  # shard 1 has 1 (not 2), shard 2 has 0
    assert hall.place("h") == "h:9001"  # 1 against 1: the first


def test_max_tabs_holds_for_the_whole_class(hall: Hall, shards: list[FakeShard]) -> None:
    shards[0].tabs, shards[1].tabs = 2, 2
    wait_until(lambda: [s.tabs for s in hall.shards()] == [2, 2], what="the watcher to count the tabs")
    assert hall.place("h") is not None
    assert hall.place("h") is None  # 5 of 5: full, whichever shard has room


def test_a_tab_that_never_came_stops_counting(shards: list[FakeShard], monkeypatch: pytest.MonkeyPatch) -> None:
    hall = Hall(Fleet(list(shards)), max_tabs=1)
    try:
        assert hall.place("h") is not None and hall.place("h") is None
        later = time.monotonic() + PENDING_SECONDS + 1
        monkeypatch.setattr(time, "monotonic", lambda: later)
        assert hall.place("h") is not None
    finally:
        hall.stop()


def test_the_teachers_commands_reach_every_shard_and_send_counts_every_tab(hall: Hall, shards: list[FakeShard]) -> None:
    shards[0].rows, shards[1].rows = [row("Ann"), row("Bo")], [row("Cy")]
    assert hall.send_setup("thesis", {"v_d": 0.9}) == 3
    hall.pause_all(True)
    hall.reset_all()
    for shard in shards:
        assert shard.called("send_setup") == [("thesis", {"v_d": 0.9})]
        assert shard.called("pause_all") == [(True,)] and shard.called("reset_all") == [()]


def test_the_class_is_every_shards_rows_each_named_with_its_shard(hall: Hall, shards: list[FakeShard]) -> None:
    shards[0].rows, shards[1].rows = [row("Ann"), row("Bo")], [row("Cy")]
    hall.refresh()
    rows, runs = hall.snapshot()
    assert sorted((r.name, r.shard) for r in rows) == [("Ann", "1"), ("Bo", "1"), ("Cy", "2")]
    assert sorted(runs) == [("1", 0, 1), ("1", 1, 1), ("2", 0, 1)]
    assert {p.shard for k, p in runs.items()} == {"1", "2"}
    assert all(shard.called("refresh") for shard in shards)


def test_a_lost_shard_is_named_with_its_students_restarted_and_given_the_class_rules(
    hall: Hall, shards: list[FakeShard]
) -> None:
    shards[1].rows, shards[1].tabs = [row("Cy"), row("Di")], 2
    wait_until(lambda: hall.shards()[1].tabs == 2, what="the hall to count shard 2's tabs")
    hall.arrange_all(frozenset({"Gait (LIPM)"}), frozenset())
    hall.allow_keys(False)
    shards[1].up = False
    assert hall.send_setup("thesis", {}) == 0  # the live shard answered; the lost one is skipped
    wait_until(lambda: hall.shards()[1].back_at is not None, what="shard 2 to be restarted")
    state = hall.shards()[1]
    assert (state.lost, state.tabs) == (2, 0) and state.lost_at is not None
    assert shards[1].starts == 1
    assert shards[1].called("arrange_all")[-1] == (frozenset({"Gait (LIPM)"}), frozenset())
    assert shards[1].called("allow_keys")[-1] == (False,)
    assert hall.shards()[0].lost_at is None and shards[0].starts == 0
