"""Where the loop's command batches run: a worker process (the server) or this process (tests).

Both take a batch with :meth:`submit` and hand its results out with :meth:`collect`,
so the loop can draw the last frame while the worker steps the next one: on a
multi-core machine the simulations and the drawing and sending then run in parallel.
"""

from __future__ import annotations

import contextlib
import os
import socket
import subprocess
import sys
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Protocol

from .sim_host import Batch, Failure, Result, SimHost

WORKER_STOP_SECONDS = 5.0
"""How long a stopping server waits for its worker to exit before killing it."""


class Engine(Protocol):
    simulations: int
    """Simulations the engine held after the last batch collected."""

    def submit(self, batch: Batch) -> None:
        """Start running ``batch`` (at most one is outstanding)."""

    def collect(self) -> dict[int, Result]:
        """The results of the submitted batch (waits for them); empty if none is outstanding."""

    def close(self) -> None: ...


class LocalEngine:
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


class WorkerEngine:
    """Runs batches in a worker process (``python -m app.sim_worker``), started again if it dies.

    The worker imports no viser and holds every session's simulation; it exits when
    this end of its socket closes, so it never outlives the server.
    """

    def __init__(self) -> None:
        self._process, self._connection = self._start()
        self._pending: Batch | None = None
        self.restarts = 0
        self.simulations = 0

    @property
    def pid(self) -> int:
        return self._process.pid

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
        try:
            self._process.wait(timeout=WORKER_STOP_SECONDS)
        except subprocess.TimeoutExpired:
            self._process.kill()
            self._process.wait()

    def _restart(self, batch: Batch) -> dict[int, Result]:
        """Start a fresh worker; every session in ``batch`` lost its simulation and is told so."""
        with contextlib.suppress(OSError):
            self._connection.close()
        self._process.kill()
        code = self._process.wait()
        self._process, self._connection = self._start()
        self.restarts += 1
        self.simulations = 0
        failure = Failure(f"the simulation process stopped (exit code {code}) and was restarted")
        return dict.fromkeys(batch, failure)

    @staticmethod
    def _start() -> tuple[subprocess.Popen[bytes], Connection]:
        ours, theirs = socket.socketpair()
        root = str(Path(__file__).resolve().parent.parent)  # Where `app` is found, installed or not.
        path = os.pathsep.join(filter(None, (root, os.environ.get("PYTHONPATH"))))
        with theirs:
            process = subprocess.Popen(
                [sys.executable, "-m", "app.sim_worker", str(theirs.fileno())],
                pass_fds=(theirs.fileno(),),
                env={**os.environ, "PYTHONPATH": path},
            )
        return process, Connection(ours.detach())
