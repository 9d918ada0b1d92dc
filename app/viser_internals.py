"""The viser 1.1 internals the classroom needs (covered by tests/test_classroom.py)."""

from __future__ import annotations

import viser


def websocket_path(server: viser.ViserServer, client: viser.ClientHandle) -> str:
    """The path and query of the websocket request a tab connected with ("/" if unknown).

    viser offers no public way to see the page's URL; its websocket request carries
    what a scenario link put in the ``?websocket=`` URL (see :mod:`app.scenario`).
    """
    connection = server._websock_server._live_connections.get(client.client_id)
    request = getattr(connection, "request", None)
    return getattr(request, "path", None) or "/"
