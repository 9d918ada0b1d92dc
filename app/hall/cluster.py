"""Shards on a Dask cluster: each an actor on a worker, which runs a shard process on that worker's machine
(`app.hall.process`), serving its students on the machine's own address.

The front and the teacher's page reach a shard through its actor. A shard that died is started
again by its actor; a worker that died takes its actor with it, and the shard is placed anew on
any worker that is left.
"""

from __future__ import annotations

import contextlib
from dataclasses import replace
from typing import Any
from urllib.parse import urlsplit

from app.hall.hall import Fleet, Shard
from app.hall.process import ShardProcess, Spares
from app.hall.shard import ShardLostError, ShardOptions
from biped.extras import require

CALL_SECONDS = 10.0
"""Longest wait for a shard's actor to answer before the shard is taken as lost."""
START_SECONDS = 120.0
"""Longest wait for an actor to start its shard."""


class ShardActor:
    """A Dask actor: a shard process on the worker it lives on."""

    def __init__(self, name: str, options: ShardOptions) -> None:
        distributed = require("distributed", "cluster", "--scheduler")
        host = urlsplit(distributed.get_worker().address).hostname or "127.0.0.1"
        listen = options.host if options.host in ("0.0.0.0", "::") else host
        self._host = host
        self._spares = Spares(options.workers)
        self._shard = ShardProcess(name, replace(options, host=listen), self._spares)

    def address(self) -> str:
        return self._shard.address(self._host)

    def alive(self) -> bool:
        return self._shard.alive()

    def call(self, method: str, args: tuple[Any, ...]) -> Any:
        return self._shard.call(method, *args)

    def start(self) -> None:
        self._shard.start()

    def stop(self) -> None:
        self._shard.stop()

    def retire(self) -> None:
        """Stop its shard and let its spare go: the hall is closing."""
        self._shard.stop()
        self._spares.close()


class DaskShard:
    """One shard on the cluster, as the hall sees it (`app.hall.hall.Shard`)."""

    def __init__(self, client: Any, name: str, options: ShardOptions, worker: str) -> None:
        self.name, self._client, self._options = name, client, options
        self._actor = self._place([worker])

    def _place(self, workers: list[str] | None) -> Any:
        future = self._client.submit(ShardActor, self.name, self._options, actor=True, workers=workers, pure=False)
        actor = future.result(timeout=START_SECONDS)
        self._address = actor.address().result(timeout=CALL_SECONDS)
        return actor

    def _ask(self, method: str, *args: Any, timeout: float = CALL_SECONDS) -> Any:
        try:
            return getattr(self._actor, method)(*args).result(timeout=timeout)
        except ShardLostError:
            raise
        except Exception as error:  # The actor's worker is gone, or does not answer in time.
            raise ShardLostError(f"shard {self.name} does not answer: {error}") from error

    def address(self, front_host: str) -> str:
        return self._address

    def alive(self) -> bool:
        try:
            return bool(self._ask("alive"))
        except ShardLostError:
            return False

    def call(self, method: str, *args: Any) -> Any:
        return self._ask("call", method, args)

    def start(self) -> None:
        """Start its process again, or, where its worker is gone, place it on any worker left."""
        try:
            self._ask("start", timeout=START_SECONDS)
        except ShardLostError:
            try:
                self._actor = self._place(None)
            except Exception as error:
                raise ShardLostError(f"shard {self.name} cannot be placed: {error}") from error

    def stop(self) -> None:
        with contextlib.suppress(ShardLostError):  # Its worker is gone, and its process with it.
            self._ask("stop", timeout=START_SECONDS)

    def retire(self) -> None:
        with contextlib.suppress(ShardLostError):
            self._ask("retire", timeout=START_SECONDS)


def cluster_shards(scheduler: str, count: int | None, options: ShardOptions) -> Fleet:
    """``count`` shards (None: one a worker) spread over the workers of the cluster at ``scheduler``; the fleet's
    release closes the client."""
    distributed = require("distributed", "cluster", "--scheduler")
    client = distributed.Client(scheduler, timeout="10s")
    workers = sorted(client.scheduler_info()["workers"])
    if not workers:
        raise ShardLostError(f"the cluster at {scheduler} has no worker")
    count = count or len(workers)
    shards = [
        DaskShard(client, str(i + 1), replace(options, port=options.port + i if options.port else 0), worker)
        for i in range(count)
        for worker in (workers[i % len(workers)],)
    ]

    def release() -> None:
        for shard in shards:
            shard.retire()
        client.close()

    return Fleet(list[Shard](shards), release)
