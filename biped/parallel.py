"""One function over many items, on local worker processes or a Dask cluster: results in order, with progress.

Both back ends run the same picklable function and return the same results in
item order, so a grid gives the same rows bit for bit wherever it ran. A task
that raises becomes an error message for the caller to report with its item;
on a cluster, the tasks of a lost worker go to another worker, up to Dask's
`distributed.scheduler.allowed-failures` times (default 3), after which the
scheduler's KilledWorker is reported the same way.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, TextIO, TypeVar

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

CLUSTER_EXTRA = "--scheduler needs the cluster extra: pip install -e '.[cluster]'"
CONNECT_TIMEOUT = 10.0  # s to reach a scheduler before giving up

T = TypeVar("T")
R = TypeVar("R")
Outcome = tuple[int, bool, Any]  # (item index, succeeded, result or error message)


class ClusterError(Exception):
    """The cluster cannot be used: the extra is missing or the scheduler is out of reach."""


class TaskError(Exception):
    """A task raised and the caller gave no way to report it as a result."""


@dataclass(frozen=True)
class _Guarded:
    """fn lifted to (index, item) -> (index, True, fn(item)), or (index, False, message) if fn raised."""

    fn: Callable[[Any], Any]

    def __call__(self, pair: tuple[int, Any]) -> Outcome:
        try:
            return pair[0], True, self.fn(pair[1])
        except Exception as error:
            return pair[0], False, error_message(error)


def error_message(error: BaseException) -> str:
    """One line naming the exception's type and message."""
    return f"{type(error).__name__}: {error}".splitlines()[0]


def parallel_map(
    fn: Callable[[T], R],
    items: Sequence[T],
    jobs: int | None = None,
    progress: TextIO | None = None,
    scheduler: str | None = None,
    on_error: Callable[[T, str], R] | None = None,
    on_result: Callable[[int, R], None] | None = None,
) -> list[R]:
    """[fn(item) for item in items] on `jobs` local processes (default: every core) or the Dask `scheduler`.

    A task that raised gives on_error(item, message), or TaskError without it.
    `on_result(index, result)` sees each result as it arrives; `progress` gets a
    progress bar.
    """
    results: list[Any] = [None] * len(items)
    runs = _cluster(fn, items, scheduler) if scheduler else _local(fn, items, jobs)
    with _bar(len(items), progress) as advance:
        for index, ok, value in runs:
            if not ok:
                if on_error is None:
                    raise TaskError(f"{items[index]}: {value}")
                value = on_error(items[index], value)
            results[index] = value
            if on_result is not None:
                on_result(index, value)
            advance()
    return results


def _local(fn: Callable[[Any], Any], items: Sequence[Any], jobs: int | None) -> Iterator[Outcome]:
    jobs = max(1, min(jobs or os.cpu_count() or 1, len(items)))
    guarded = _Guarded(fn)
    if jobs == 1:
        yield from map(guarded, enumerate(items))
        return
    # Spawned, not forked: a caller with threads (a Dask client's, the server's) would fork their locks held.
    with multiprocessing.get_context("spawn").Pool(jobs) as pool:
        yield from pool.imap_unordered(guarded, enumerate(items))


def _cluster(fn: Callable[[Any], Any], items: Sequence[Any], address: str) -> Iterator[Outcome]:
    """Connects now (ClusterError if it cannot), then yields the tasks' outcomes as they complete."""
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise ClusterError(CLUSTER_EXTRA) from None
    try:
        client = Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
    except (OSError, ValueError, TypeError) as error:
        raise ClusterError(f"cannot reach the Dask scheduler at {address}: {error_message(error)}") from None

    def outcomes() -> Iterator[Outcome]:
        with client:
            futures = client.map(_Guarded(fn), list(enumerate(items)), pure=False)
            index = {future.key: i for i, future in enumerate(futures)}
            for future in as_completed(futures, loop=client.loop):
                if future.status == "error":  # Lost with its workers too often: KilledWorker.
                    yield index[future.key], False, error_message(future.exception())
                else:
                    yield future.result()
                future.release()

    return outcomes()


@contextmanager
def _bar(total: int, out: TextIO | None) -> Iterator[Callable[[], None]]:
    """A rich progress bar, `━━━━ 5/10 walks 0:00:03 0:00:03`, on `out`; redrawn live on a terminal."""
    if out is None:
        yield lambda: None
        return
    columns = (BarColumn(), MofNCompleteColumn(), TextColumn("walks"), TimeElapsedColumn(), TimeRemainingColumn())
    with Progress(*columns, console=Console(file=out)) as bar:
        task = bar.add_task("walks", total=total)
        yield lambda: bar.advance(task)
