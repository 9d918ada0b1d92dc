"""The viser 1.1 internals the app uses, in one place (pinned in pyproject; tests/app/test_viser_internals.py).

viser's public setters check and copy every value and send one message per property. A
frame of the robot changes the same few properties of the same nodes every time, so
`place`, `update` and `set_chart_data` send them directly: one message per node, already in
the types viser would send, and the first two serialize themselves (viser's serializer
walks every field against its type hints). `websocket_path` reads what a scenario link put
in the page's websocket URL, `request_header` a header of that request (the browser's
Accept-Language). `replay_serializer`, `unregister_replay` and `replay_size` record what one
browser sees, for a 3D replay. `set_tab_label` renames a tab (the page's language changed).
`set_marks` moves a slider's marks ("thesis" or "tuned") to the robot version's values.
`send_at_once` sends a tab's frame without viser's batching delay, `lean_senders` without the
bookkeeping of viser's wait; `held` queues a frame as ``atomic()`` does and `wake_held` wakes the senders of
every frame held, at once; `queued_and_taken` tells how far one browser's sender got,
`behind` counts the browsers whose sender has not yet taken what was queued for them.
`warm_up` does at start-up what viser otherwise does while the first tab's panel is built.
`share_prop_hints` works out a node's property types once per kind of node, not once per node.
`accept_values_only` keeps a browser from setting anything of a GUI handle but its value.
"""

from __future__ import annotations

import asyncio
import contextlib
import functools
import threading
from collections.abc import AsyncIterator, Iterable, Iterator
from typing import Any, get_type_hints

import msgspec
import numpy as np
import viser
import viser.infra
from viser import _assignable_props_api, _icons, _messages


def accept_values_only(gui: viser.GuiApi) -> None:
    """Let a browser's GUI updates to ``gui`` set an input's value and nothing else.

    viser's client only ever sends ``{"value": ...}``, but viser sets whatever field an
    update names on the handle's state (its callbacks, its removed flag): one hostile
    browser could break a panel, and on the shared panel everyone's.
    """
    handler = gui._handle_gui_updates

    async def values_only(client_id: int, message: _messages.GuiUpdateMessage) -> None:
        if isinstance(message.updates, dict) and message.updates.keys() <= {"value"}:
            await handler(client_id, message)

    gui._websock_interface.unregister_handler(_messages.GuiUpdateMessage, handler)
    gui._websock_interface.register_handler(_messages.GuiUpdateMessage, values_only)


class _Placed(_messages.SetPositionMessage):
    """A SetPositionMessage that serializes itself: its position is already a tuple of floats."""

    def redundancy_key(self) -> str:
        return f"scene:{self.name}:update:SetPositionMessage"  # viser's own: it replaces the node's last position

    def as_serializable_dict(self, binary_buffers: list[memoryview] | None = None) -> dict[str, Any]:
        return {"name": self.name, "position": self.position, "owner": self.owner, "type": "SetPositionMessage"}


class _Updated(_messages.SceneNodeUpdateMessage):
    """A SceneNodeUpdateMessage of array properties that serializes itself, as viser lays arrays out."""

    def as_serializable_dict(self, binary_buffers: list[memoryview] | None = None) -> dict[str, Any]:
        updates: dict[str, Any] = {}
        for name, array in self.updates.items():
            if binary_buffers is None:
                updates[name] = array.data
            else:
                updates[name] = {"__binary_index": len(binary_buffers), "dtype": array.dtype.str}
                binary_buffers.append(array.data)
        return {"name": self.name, "updates": updates, "owner": self.owner, "type": "SceneNodeUpdateMessage"}


def place(node: viser.SceneNodeHandle, position: tuple[float, float, float]) -> None:
    """``node.position = position`` without the per-call checks (``position`` floats, ``node`` not removed)."""
    node._impl.position[:] = position
    node._impl.api._queue_scene_message(_Placed(node.name, position))


def update(node: viser.SceneNodeHandle, **props: np.ndarray) -> None:
    """Set several array properties of ``node`` in one message (of the dtypes viser keeps)."""
    props = {name: np.ascontiguousarray(value) for name, value in props.items()}  # sent as their buffers
    for name, value in props.items():
        setattr(node._impl.props, name, value)
    node._impl.api._queue_scene_message(_Updated(node.name, props))


def set_chart_data(chart: viser.GuiUplotHandle, columns: np.ndarray) -> None:
    """``chart.data = tuple(columns)``, sent as lists of numbers instead of raw float64 buffers.

    viser appends arrays to a message uncompressed; lists of rounded numbers go
    through its compression, which they suit. They go
    already encoded (``msgspec.Raw``, the same bytes), which viser's serializer
    passes through instead of walking every number in Python.
    """
    chart._impl.props.data = tuple(columns)
    chart._queue_update("data", msgspec.Raw(msgspec.msgpack.encode(columns.tolist())))


def set_marks(slider: viser.GuiSliderHandle, marks: tuple[tuple[float, str], ...]) -> None:
    """The labelled marks under ``slider``, which viser's public API sets only when the slider is made."""
    value = tuple(_messages.GuiSliderMark(value=float(at), label=label) for at, label in marks)
    slider._impl.props._marks = value
    slider._queue_update("_marks", value)


def replay_serializer(server: viser.ViserServer, client: viser.ClientHandle | None) -> viser.infra.StateSerializer:
    """Start recording what one browser sees, for an offline 3D replay (``as_html()``).

    ``server.get_scene_serializer()`` records only the shared scene (``server.scene``
    with its state now: up axis, initial camera, theme), which is all there is in
    --shared mode. A per-browser scene goes through that browser's connection,
    which viser offers no public recorder for: we record the connection after
    the same snapshot of the shared state. The connection keeps no history of its own, so the caller must
    send its scene again right after this (``RobotScene.resend``).
    """
    if client is None:
        return server.get_scene_serializer()
    serializer = client._websock_connection.get_message_serializer(
        filter=lambda message: message.include_in_scene_serialization
    )
    shared = server._websock_server._broadcast_buffer
    with shared.buffer_lock:
        snapshot = list(shared.message_from_id.values())
    for message in snapshot:
        serializer._insert_message(message)
    return serializer


def unregister_replay(replay: viser.infra.StateSerializer) -> None:
    """Stop viser feeding a replay that was never serialized."""
    handler = replay._handler
    with handler._record_lock:
        if replay in handler._record_handles:
            handler._record_handles.remove(replay)


def replay_size(replay: viser.infra.StateSerializer) -> tuple[int, list[Any]]:
    """The messages a replay holds so far, and the binary buffers they carry (for a memory estimate)."""
    return len(replay._messages), replay._binary_buffers


def websocket_path(server: viser.ViserServer, client: viser.ClientHandle) -> str:
    """The path and query of the websocket request a tab connected with ("/" if unknown).

    viser offers no public way to see the page's URL; its websocket request carries
    what a scenario link put in the ``?websocket=`` URL (see :mod:`app.classroom.scenario`).
    """
    connection = server._websock_server._live_connections.get(client.client_id)
    request = getattr(connection, "request", None)
    return getattr(request, "path", None) or "/"


def request_header(server: viser.ViserServer, client: viser.ClientHandle, name: str) -> str:
    """A header of the websocket request a tab connected with ("" if absent or unknown).

    A browser sends its Accept-Language with the websocket's upgrade request too; viser offers
    no public way to see it (nor ``navigator.language``).
    """
    connection = server._websock_server._live_connections.get(client.client_id)
    headers = getattr(getattr(connection, "request", None), "headers", None)
    return (headers.get(name) if headers is not None else None) or ""


def set_tab_label(tab: viser.GuiTabHandle, label: str) -> None:
    """Rename a tab of a tab group or panel, which viser's public API names only when the tab is made."""
    with tab._parent._impl.gui_api._panel_lifecycle_lock:
        tab._label = label
        tab._parent._rebuild_tab_props()


def send_at_once(server: viser.ViserServer, client: viser.ClientHandle, wait: float = 0.0) -> None:
    """Send what is queued for this browser as soon as viser's sender is woken (or ``wait`` s after its last send).

    viser's sender waits a window (1/60 s) after each wake-up and each send for
    more messages to batch. A frame of the robot is queued all at once inside
    ``client.atomic()``, so that wait only delays it, and at the loop's 30 Hz it lets
    two frames fall into one send (the browser sees fewer frames).
    """
    state = server._websock_server._client_state_from_id.get(client.client_id)
    if state is not None:
        state.message_buffer.window_duration_sec = wait


def lean_senders(server: viser.ViserServer) -> None:
    """Give each browser that connects from now on a lean loop taking what is queued for it.

    viser's loop (``AsyncMessageBuffer.window_generator``) waits its batching window twice for every
    websocket message it sends, through ``asyncio.wait`` on a flush task, also when the window is zero
    (`send_at_once`): that bookkeeping cost a tab's frame more than compressing and sending it.
    This one takes what is queued the same way (not inside ``atomic()``, at most ``max_window_size``
    messages, moving the cursor viser's garbage collector reads), waits for the buffer's event
    when there is nothing, and sleeps the buffer's window after a send only when it is not zero.
    """

    def install(connection: viser.infra.WebsockClientConnection) -> None:
        buffer = connection._state.message_buffer
        if buffer.persistent_messages:
            return
        viser_own = buffer.window_generator

        def windows(client_id: int, backlog_done_message: Any = None) -> AsyncIterator[list[Any]]:
            if backlog_done_message is not None:  # A replay's end to mark: only viser's loop does that.
                return viser_own(client_id, backlog_done_message)
            return _windows(buffer, client_id)

        buffer.window_generator = windows

    server._websock_server.on_client_connect(install)


async def _windows(buffer: Any, client_id: int) -> AsyncIterator[list[Any]]:
    """What viser's window generator yields for one browser's buffer (which keeps no messages once sent)."""
    sent = -1
    buffer.generator_cursors[client_id] = sent
    try:
        while not buffer.done:
            window: list[Any] = []
            with buffer.buffer_lock:  # Once for the window; atomic_start takes it too, so no frame is half-queued.
                last = min(buffer.message_counter - 1, sent + buffer.max_window_size)
                if buffer.atomic_counter == 0 and last > sent:
                    for taken in range(sent + 1, last + 1):
                        message = buffer.pop_message_locked(taken)
                        if message is not None and message.excluded_self_client != client_id:
                            window.append(message)
                    sent = last
            buffer.generator_cursors[client_id] = sent
            if window:
                yield window
                if buffer.window_duration_sec > 0:
                    await asyncio.sleep(buffer.window_duration_sec)
            else:
                await buffer.message_event.wait()
                buffer.message_event.clear()
    finally:
        buffer.generator_cursors.pop(client_id, None)


_HELD: list[Any] = []
"""The message buffers `held` since the last `wake_held`."""
_HELD_LOCK = threading.Lock()


@contextlib.contextmanager
def held(handle: viser.ViserServer | viser.ClientHandle) -> Iterator[None]:
    """``handle.atomic()`` without the wake-up at its end: `wake_held` wakes the senders.

    viser's ``atomic()`` ends with a ``call_soon_threadsafe`` on its event loop for each browser
    (a write to the loop's wake-up socket, and a pass of its loop for each); the real-time loop draws
    every tab's frame, then wakes them all in one call.
    """
    socket = handle._websock_server if isinstance(handle, viser.ViserServer) else handle._websock_connection
    buffer = socket.get_message_buffer()
    buffer.atomic_start()
    try:
        yield
    finally:
        with buffer.buffer_lock:
            buffer.atomic_counter -= 1
        with _HELD_LOCK:
            _HELD.append(buffer)


def wake_held() -> None:
    """Wake the senders of every buffer `held` since the last call: one call to each event loop."""
    with _HELD_LOCK:
        buffers, _HELD[:] = list(_HELD), []
    by_loop: dict[asyncio.AbstractEventLoop, dict[int, Any]] = {}
    for buffer in buffers:
        by_loop.setdefault(buffer.event_loop, {})[id(buffer)] = buffer
    for loop, woken in by_loop.items():
        with contextlib.suppress(RuntimeError):  # The server stopped: nothing is left to wake.
            loop.call_soon_threadsafe(_set_events, woken.values())


def _set_events(buffers: Iterable[Any]) -> None:
    for buffer in buffers:
        buffer.message_event.set()


def queued_and_taken(server: viser.ViserServer, client: viser.ClientHandle) -> tuple[int, int] | None:
    """The id of the last message queued for this browser, and of the last one viser's sender has taken to send
    it (None: the browser is gone). The sender takes all that is queued at once, into one websocket message."""
    state = server._websock_server._client_state_from_id.get(client.client_id)
    if state is None:
        return None
    buffer = state.message_buffer
    return buffer.message_counter - 1, buffer.generator_cursors.get(client.client_id, -1)


def behind(server: viser.ViserServer) -> int:
    """How many browsers have messages queued that viser's sender has not yet taken."""
    count = 0
    for client_id, state in list(server._websock_server._client_state_from_id.items()):
        buffer = state.message_buffer
        cursor = buffer.generator_cursors.get(client_id)  # The last message id its sender took.
        count += cursor is not None and cursor < buffer.message_counter - 1
    return count


def warm_up(icons: Iterable[str]) -> None:
    """Read ``icons`` (`viser.Icon` names) into viser's icon cache before any tab connects.

    viser reads an icon from its zip archive the first time a button or tab shows it (each
    first read parses the archive's whole index): on a fresh server the first tab's panel waited for it.
    """
    for icon in icons:
        _icons.svg_from_icon(icon)


def share_prop_hints() -> None:
    """Make every handle of one kind share its props' type hints, which viser works out per handle.

    viser's handles check each property set against ``get_type_hints`` of their props class,
    cached per handle: that evaluation was half of what a new label cost (the ground's metre labels).
    """
    base = _assignable_props_api.AssignablePropsBase
    if getattr(base._prop_hints, "func", None) is _prop_hints:
        return
    hints = functools.cached_property(_prop_hints)
    hints.__set_name__(base, "_prop_hints")
    base._prop_hints = hints


def _prop_hints(handle: Any) -> dict[str, Any]:
    return _hints_of(type(handle._impl.props))


@functools.cache
def _hints_of(props: type) -> dict[str, Any]:
    return get_type_hints(props)
