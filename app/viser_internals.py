"""The viser 1.1 internals the scene uses to send a frame cheaply (pinned in pyproject; see the test).

viser's public setters check and copy every value and send one message per
property. A frame of the robot changes the same few properties of the same
nodes every time, so these send them directly: one message per node, already
in the types viser would send.
"""

from __future__ import annotations

from typing import Any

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
