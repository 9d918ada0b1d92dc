"""One shard of a lecture hall: a class server (`app.server.App`) in a process of its own, its class reachable by
its parent through a `multiprocessing.managers.BaseManager` on the loopback.

``python -m app.hall.shard WORKERS`` starts a spare: it imports the app and starts its simulation
workers, then waits for one JSON line of `ShardOptions` on its standard input (the key of its
control channel in the environment's ``BIPED_LAB_SHARD_KEY``). Given them, it serves, prints one
JSON line with the ports it listens on, and runs until its standard input closes (its parent
stopped or died), then stops as ``python -m app`` does. A spare lets a lost shard be replaced in
the time a server takes to open its port.
"""

from __future__ import annotations

import json
import os
import sys
import threading
from dataclasses import asdict, dataclass
from multiprocessing.managers import BaseManager
from pathlib import Path

KEY_VARIABLE = "BIPED_LAB_SHARD_KEY"
"""The environment variable that carries the control channel's key (hex) to a shard."""
EXPOSED = (
    "send_setup", "reset_all", "pause_all", "arrange_all", "allow_keys", "set_language", "refresh", "snapshot",
    "tabs",
)  # fmt: skip
"""What a shard's class answers on its control channel: the teacher's commands (`app.classroom.teacher.Class`)."""


@dataclass(frozen=True)
class ShardOptions:
    """How a shard serves: its address, its simulation workers, and the class URL its links point at."""

    host: str  # address its class server listens on
    port: int  # its class server's port (0: any free one)
    front: str  # the lecture hall's class URL, which its "Copy link" and QR code give
    workers: int  # simulation worker processes
    record_dir: str | None = None  # where recordings are also kept
    atlas: str | None = None  # a `biped sweep` CSV for the Atlas tab (None: each engine's own)

    def line(self) -> str:
        """The options as the line a spare reads."""
        return json.dumps(asdict(self)) + "\n"


class ShardLostError(Exception):
    """A shard cannot be reached: it did not start, it died, or its machine did."""


class ControlManager(BaseManager):
    """The control channel of a shard: one object, its `Classroom`."""


def serve(workers: int) -> None:
    """Wait as a spare with ``workers`` started, then run the shard its options describe until standard input
    closes."""
    said = os.fdopen(os.dup(sys.stdout.fileno()), "w")  # the pipe its parent reads the ports from
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())  # What viser or anything else prints goes to the terminal.
    from app.page.atlas import load_atlas
    from app.server import ICONS, App
    from app.sim.memory import collect_rarely
    from app.sim.workers import WorkerPool
    from app.viser_internals import warm_up

    collect_rarely()
    warm_up(ICONS)
    pool = WorkerPool(workers)
    line = sys.stdin.readline()
    if not line:  # The hall stopped before it needed this spare.
        pool.close()
        return
    options = ShardOptions(**json.loads(line))
    atlas = load_atlas(options.atlas) if options.atlas else None
    record_dir = Path(options.record_dir) if options.record_dir else None
    app = App(host=options.host, port=options.port, record_dir=record_dir, atlas=atlas, front=options.front,
              pool=pool)  # fmt: skip
    ControlManager.register("classroom", callable=lambda: app.classroom, exposed=EXPOSED)
    manager = ControlManager(address=("127.0.0.1", 0), authkey=bytes.fromhex(os.environ[KEY_VARIABLE]))
    server = manager.get_server()
    threading.Thread(target=server.serve_forever, name="biped-lab-control", daemon=True).start()
    with said:
        said.write(json.dumps({"port": app.port, "control": server.address[1]}) + "\n")
    try:
        sys.stdin.read()  # returns when the parent closes it, or dies
    finally:
        app.stop()


if __name__ == "__main__":
    serve(int(sys.argv[1]))
