"""The server's worker process: serves a SimHost over its end of a pipe from :class:`app.sim.workers.WorkerRunner`.

Each batch is answered with its results and the number of simulations the worker
holds. It imports ``biped``, :mod:`app.sim.host` (with :mod:`app.sim.scene_frame`) and
:mod:`app.sim.memory` only (no viser), and exits when the server closes its end of the
pipe, so it never outlives the server.
"""

from __future__ import annotations

import contextlib
import signal
from multiprocessing.connection import Connection

from app.sim.host import Close, SimHost
from app.sim.memory import release_memory
from biped import servo_kernel

READY = "ready"
"""The worker's first message: it has compiled its servo and takes batches."""


def serve(connection: Connection) -> None:
    """Say READY once the servo is compiled, then answer batches until the other end closes the connection."""
    servo_kernel.compile_now()
    host = SimHost()
    with contextlib.suppress(EOFError, OSError):  # The server closed its end, perhaps while a batch ran.
        connection.send(READY)
        while True:
            batch = connection.recv()
            connection.send((host.handle(batch), len(host)))
            if any(Close() in commands for commands in batch.values()):
                release_memory()  # After the answer: the loop draws meanwhile.


def main(connection: Connection) -> None:
    """The worker process's target: serve ``connection``; Ctrl-C is the server's to handle."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    serve(connection)
