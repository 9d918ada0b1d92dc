"""The viser 1.1 internals the app uses, in one place (pinned in pyproject; tests/test_app_internals.py).

viser's public setters check and copy every value and send one message per
property. A frame of the robot changes the same few properties of the same
nodes every time, so `place`, `update` and `set_chart_data` send them directly:
one message per node, already in the types viser would send. `websocket_path`
reads what a scenario link put in the page's websocket URL.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import viser
from viser import _messages


def place(node: viser.SceneNodeHandle, position: tuple[float, float, float]) -> None:
    """``node.position = position`` without the per-call checks (``position`` floats, ``node`` not removed)."""
    node._impl.position[:] = position
    node._impl.api._queue_scene_message(_messages.SetPositionMessage(node.name, position))


def update(node: viser.SceneNodeHandle, **props: Any) -> None:
    """Set several properties of ``node`` in one message (values already of the types viser keeps)."""
    for name, value in props.items():
        setattr(node._impl.props, name, value)
    node._impl.api._queue_scene_message(_messages.SceneNodeUpdateMessage(node.name, props))


def set_chart_data(chart: viser.GuiUplotHandle, columns: np.ndarray) -> None:
    """``chart.data = tuple(columns)``, sent as a list of numbers instead of raw float64 buffers.

    viser appends arrays to a message uncompressed; a list of rounded numbers goes
    through its compression (a chart window shrinks about fivefold).
    """
    chart._impl.props.data = tuple(columns)
    chart._queue_update("data", [column.tolist() for column in columns])


def websocket_path(server: viser.ViserServer, client: viser.ClientHandle) -> str:
    """The path and query of the websocket request a tab connected with ("/" if unknown).

    viser offers no public way to see the page's URL; its websocket request carries
    what a scenario link put in the ``?websocket=`` URL (see :mod:`app.scenario`).
    """
    connection = server._websock_server._live_connections.get(client.client_id)
    request = getattr(connection, "request", None)
    return getattr(request, "path", None) or "/"
