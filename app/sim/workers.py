"""Where the loop's command batches run: worker processes (the server) or this process (tests).

Both take a batch with :meth:`submit` and hand its results out with :meth:`collect`,
so the loop can draw the last frame while the worker steps the next one: on a
multi-core machine the simulations and the drawing and sending then run in parallel.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
from multiprocessing.connection import Connection
from multiprocessing.context import SpawnProcess
from typing import Protocol

from app.sim.host import Batch, Close, Failure, Result, SimHost
from app.sim.worker import main as worker_main

WORKER_STOP_SECONDS = 5.0
"""How long a stopping server waits for its worker to exit before killing it."""
_SPAWN = multiprocessing.get_context("spawn")
"""Workers are spawned, not forked: a fork would copy the server's threads' locks (the loop's, viser's) as held."""


class BatchRunner(Protocol):
    """Where the loop's command batches run: :class:`WorkerPool` (the server) or :class:`InProcessRunner` (tests)."""

    simulations: int
    """Simulations held after the last batch collected."""

    def submit(self, batch: Batch) -> None:
        """Start running ``batch`` (at most one is outstanding)."""

    def collect(self) -> dict[int, Result]:
        """The results of the submitted batch (waits for them); empty if none is outstanding."""

    def close(self) -> None: ...


class InProcessRunner:
    """Runs batches at once, in this process: deterministic frames for tests, no second process."""

    def __init__(self) -> None:
        self.host = SimHost()
        self._results: dict[int, Result] = {}
        self.simulations = 0

    def submit(self, batch: Batch) -> None:
        self._results = self.host.handle(batch)
        self.simulations = len(self.host)

    def collect(self) -> dict[int, Result]:
        results, self._results = self._results, {}
        return results

    def close(self) -> None:
        self._results = {}


class WorkerRunner:
    """Runs batches in a worker process (:mod:`app.sim.worker`, spawned by multiprocessing), started again if it dies.

    The worker imports no viser and holds its sessions' simulations; it exits when
    this end of its pipe closes, so it never outlives the server.
    """

    def __init__(self) -> None:
        self._process, self._connection = self._start()
        self._pending: Batch | None = None
        self.restarts = 0
        self.simulations = 0

    @property
    def pid(self) -> int:
        pid = self._process.pid
        assert pid is not None  # Started in _start.
        return pid

    def submit(self, batch: Batch) -> None:
        self._pending = batch
        with contextlib.suppress(OSError):  # A dead worker: collect() reports it and starts another.
            self._connection.send(batch)

    def collect(self) -> dict[int, Result]:
        batch, self._pending = self._pending, None
        if batch is None:
            return {}
        try:
            results, self.simulations = self._connection.recv()
        except (EOFError, OSError):
            return self._restart(batch)
        return results

    def close(self) -> None:
        self._connection.close()
        self._process.join(WORKER_STOP_SECONDS)
        if self._process.exitcode is None:
            self._process.kill()
            self._process.join()

    def _restart(self, batch: Batch) -> dict[int, Result]:
        """Start a fresh worker; every session in ``batch`` lost its simulation and is told so."""
        with contextlib.suppress(OSError):
            self._connection.close()
        self._process.kill()
        self._process.join()
        code = self._process.exitcode
        self._process, self._connection = self._start()
        self.restarts += 1
        self.simulations = 0
        failure = Failure(f"the simulation process stopped (exit code {code}) and was restarted")
        return dict.fromkeys(batch, failure)

    @staticmethod
    def _start() -> tuple[SpawnProcess, Connection]:
        ours, theirs = _SPAWN.Pipe()
        process = _SPAWN.Process(target=worker_main, args=(theirs,), name="biped-lab-worker", daemon=True)
        process.start()
        theirs.close()  # The worker holds the only other end: its exit closes the pipe.
        with contextlib.suppress(EOFError, OSError):  # A worker that died at once: collect() restarts it.
            ours.recv()  # READY: its servo is compiled, so no tab's first frames wait for numba.
        return process, ours


def cores() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # Not Linux.
        return os.cpu_count() or 1


def default_workers() -> int:
    """Simulation workers for this machine: one per core but one (left to the server), at least one."""
    return max(1, cores() - 1)


class WorkerPool:
    """Several worker processes stepping in parallel; each session lives on one, a new one on the least loaded.

    A batch is split by worker, sent to all, and the results are merged; load is the
    number of sessions a worker holds.
    """

    def __init__(self, workers: int) -> None:
        self.workers = [WorkerRunner() for _ in range(max(1, workers))]
        self._home: dict[int, WorkerRunner] = {}
        self.simulations = 0

    @property
    def pids(self) -> list[int]:
        return [worker.pid for worker in self.workers]

    @property
    def restarts(self) -> int:
        """Workers started again after dying, in all."""
        return sum(worker.restarts for worker in self.workers)

    def load(self) -> list[int]:
        """Sessions on each worker."""
        homes = list(self._home.values())
        return [homes.count(worker) for worker in self.workers]

    def submit(self, batch: Batch) -> None:
        parts: dict[WorkerRunner, Batch] = {}
        for key, commands in batch.items():
            worker = self._home.get(key)
            if worker is None:
                if Close() in commands:
                    continue  # Never ran anywhere.
                load = self.load()
                worker = self._home[key] = self.workers[load.index(min(load))]
            parts.setdefault(worker, {})[key] = commands
            if Close() in commands:
                del self._home[key]
        for worker, part in parts.items():
            worker.submit(part)

    def collect(self) -> dict[int, Result]:
        results: dict[int, Result] = {}
        for worker in self.workers:
            results |= worker.collect()
        self.simulations = sum(worker.simulations for worker in self.workers)
        return results

    def close(self) -> None:
        for worker in self.workers:
            worker.close()
