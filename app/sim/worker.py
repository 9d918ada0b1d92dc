"""The server's worker process: ``python -m app.sim.worker FD`` serves a SimHost over the socket FD.

Each batch is answered with its results and the number of simulations the worker
holds. It imports ``biped``, :mod:`app.sim.host` and :mod:`app.sim.memory` only (no viser), and exits when
the server closes its end of the socket, so it never outlives the server.
"""

from __future__ import annotations

import signal
import socket
import sys
from multiprocessing.connection import Connection

from app.sim.host import Close, SimHost
from app.sim.memory import release_memory
from biped import servo_kernel

READY = "ready"
"""The worker's first message: it has compiled its servo and takes batches."""


def serve(connection: Connection) -> None:
    """Say READY once the servo is compiled, then answer batches until the other end closes the connection."""
    servo_kernel.compile_now()
    connection.send(READY)
    host = SimHost()
    while True:
        try:
            batch = connection.recv()
            results = host.handle(batch)
            connection.send((results, len(host)))
        except (EOFError, OSError):  # The server closed its end, perhaps while this batch ran.
            return
        if any(Close() in commands for commands in batch.values()):
            release_memory()  # After the answer: the loop draws meanwhile.


def main(argv: list[str]) -> None:
    """Serve the socket whose descriptor is ``argv[0]``; Ctrl-C is the server's to handle."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    serve(Connection(socket.socket(fileno=int(argv[0])).detach()))


if __name__ == "__main__":
    main(sys.argv[1:])
