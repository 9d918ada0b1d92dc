"""A shard as a process on this machine: started, watched, restarted on its own port, stopped, and called
through its control channel (`app.hall.shard`)."""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import selectors
import subprocess
import sys
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from multiprocessing.managers import BaseProxy
from typing import Any

from app.hall.hall import Fleet, Shard
from app.hall.shard import EXPOSED, KEY_VARIABLE, ControlManager, ShardLostError, ShardOptions
from app.sim.workers import cores

START_SECONDS = 60.0
"""Longest wait for a shard to say it serves (its first start imports the whole app)."""
STOP_SECONDS = 10.0
"""Longest wait for a shard to stop cleanly (keeping running recordings) before it is killed."""
CORES_PER_SHARD = 2
"""A shard's server takes about a core at its capacity and its simulation workers about as much again
(docs/design.md, "A lecture hall"): one shard per this many cores."""
CALL_ERRORS = (OSError, EOFError)
"""What a call to a shard that died raises (a refused or reset connection, a closed pipe)."""
ControlManager.register("classroom", exposed=EXPOSED)  # this end of every shard's control channel


class Spares:
    """Shard processes started ahead (``python -m app.hall.shard``): one is always waiting, its app imported and
    its workers started, to become the next shard started."""

    def __init__(self, workers: int) -> None:
        self._workers = workers
        self.key = secrets.token_bytes(16)
        """The key of every shard's control channel."""
        self._lock = threading.Lock()
        self._ready: subprocess.Popen[str] | None = None

    def _spawn(self) -> subprocess.Popen[str]:
        environment = {**os.environ, KEY_VARIABLE: self.key.hex()}
        command = [sys.executable, "-m", "app.hall.shard", str(self._workers)]
        return subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=environment)

    def take(self) -> subprocess.Popen[str]:
        """A spare (started now if the one waiting died), and a new one started to wait in its place."""
        with self._lock:
            ready, self._ready = self._ready, self._spawn()
        return ready if ready is not None and ready.poll() is None else self._spawn()

    def close(self) -> None:
        """Let the waiting spare go (it stops its workers and exits)."""
        with self._lock:
            ready, self._ready = self._ready, None
        if ready is not None:
            _close(ready)


class ShardProcess:
    """One shard process, a spare given its options; its port stays the same across restarts."""

    def __init__(self, name: str, options: ShardOptions, spares: Spares) -> None:
        self.name, self._options, self._spares = name, options, spares
        self._process: subprocess.Popen[str] | None = None
        self._proxy: BaseProxy | None = None
        self._lock = threading.Lock()
        self.start()

    def address(self, front_host: str) -> str:
        """``host:port`` of its class server: on the front's host, as the browser named it."""
        return f"{front_host or self._options.host}:{self._options.port}"

    @property
    def pid(self) -> int | None:
        return self._process.pid if self._process is not None else None

    def start(self) -> None:
        """Give a spare this shard's options and wait until it serves (`ShardLostError` if it does not)."""
        process = self._spares.take()
        assert process.stdin is not None
        with contextlib.suppress(OSError):  # It died: it says nothing, and that is reported below.
            process.stdin.write(self._options.line())
            process.stdin.flush()
        line = _first_line(process, START_SECONDS)
        try:
            said = json.loads(line)
        except ValueError:
            process.kill()
            raise ShardLostError(f"shard {self.name} did not start (it said {line!r})") from None
        self._options = replace(self._options, port=said["port"])  # the same port when it is restarted
        manager = ControlManager(address=("127.0.0.1", said["control"]), authkey=self._spares.key)
        manager.connect()
        with self._lock:
            self._process, self._proxy = process, manager.classroom()

    def alive(self) -> bool:
        return self._process is not None and self._process.poll() is None

    def call(self, method: str, *args: Any) -> Any:
        """``method`` of the shard's class (one of `app.hall.shard.EXPOSED`), `ShardLostError` if it cannot answer."""
        with self._lock:
            proxy = self._proxy
        if proxy is None:
            raise ShardLostError(f"shard {self.name} is not running")
        try:
            return getattr(proxy, method)(*args)
        except CALL_ERRORS as error:
            raise ShardLostError(f"shard {self.name} does not answer: {error}") from error

    def stop(self) -> None:
        """Close its input (it stops as a server does on Ctrl-C), and kill it if it has not stopped in time."""
        with self._lock:
            process, self._process, self._proxy = self._process, None, None
        if process is not None:
            _close(process)


def _close(process: subprocess.Popen[str]) -> None:
    """Close its input (it stops as a server does on Ctrl-C), and kill it if it has not stopped in time."""
    if process.stdin is not None:
        with contextlib.suppress(OSError):  # It died: nothing reads it.
            process.stdin.close()
    try:
        process.wait(timeout=STOP_SECONDS)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()


def _first_line(process: subprocess.Popen[str], timeout: float) -> str:
    """The first line the process prints, or "" if it prints none within ``timeout`` seconds or exits."""
    assert process.stdout is not None
    with selectors.DefaultSelector() as selector:
        selector.register(process.stdout, selectors.EVENT_READ)
        if not selector.select(timeout):
            return ""
    return process.stdout.readline().strip()


def default_shards() -> int:
    """Shards for this machine: one per `CORES_PER_SHARD` cores, at least one."""
    return max(1, cores() // CORES_PER_SHARD)


def workers_per_shard(shards: int) -> int:
    """Simulation workers of each of ``shards`` shards on this machine: its share of the cores but one (its
    server's), at least one."""
    return max(1, cores() // shards - 1)


def local_shards(count: int, options: ShardOptions) -> Fleet:
    """``count`` shards on this machine, started side by side, and a spare; the first on ``options.port`` (0: any
    free port) and each next one on the port after."""
    spares = Spares(options.workers)

    def start(index: int) -> Shard:
        port = options.port + index if options.port else 0
        return ShardProcess(str(index + 1), replace(options, port=port), spares)

    with ThreadPoolExecutor(max_workers=count) as pool:
        return Fleet(list(pool.map(start, range(count))), spares.close)
