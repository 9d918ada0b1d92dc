"""The viser internals of app.viser_internals still do what viser's public setters do, in one message."""

from __future__ import annotations

import asyncio
import contextlib
import importlib.metadata
import re
import time
from collections.abc import Iterator
from typing import get_type_hints

import msgspec
import numpy as np
import pytest
import viser
import viser.infra
import viser.uplot
import websockets
import websockets.sync.client
import zstandard
from helpers import ROOT, wait_until
from viser import _assignable_props_api, _icons, _messages  # the modules the app's internals use

from app.page.ground import LABELS, Ground
from app.server import ICONS
from app.viser_internals import (
    accept_values_only,
    behind,
    held,
    lean_senders,
    place,
    queued_and_taken,
    request_header,
    send_at_once,
    set_chart_data,
    set_marks,
    set_tab_label,
    share_prop_hints,
    update,
    wake_held,
    warm_up,
)
from biped.params import GroundParams
from biped.terrain import terrain_profile


def torso_and_bodies(server: viser.ViserServer) -> tuple[viser.FrameHandle, viser.BatchedMeshHandle]:
    """A frame and two batched boxes, as the robot's scene has them."""
    frame = server.scene.add_frame("/robot/torso", show_axes=False)
    boxes = server.scene.add_batched_meshes_simple(
        "/robot/bodies",
        np.zeros((3, 3), np.float32),
        np.array([[0, 1, 2]], np.uint32),
        batched_wxyzs=np.tile(np.float32([1, 0, 0, 0]), (2, 1)),
        batched_positions=np.zeros((2, 3), np.float32),
    )
    return frame, boxes


def test_place_and_update_set_the_handles_in_one_message_each(server: viser.ViserServer) -> None:
    frame, boxes = torso_and_bodies(server)
    replay = server.get_scene_serializer()
    snapshot = len(replay._messages)
    positions, wxyzs = np.float32([[1, 2, 3], [4, 5, 6]]), np.tile(np.float32([0, 0, 1, 0]), (2, 1))
    place(frame, (0.5, 0.0, 1.0))
    update(boxes, batched_positions=positions, batched_wxyzs=wxyzs)
    sent = [message for _, message in replay._messages[snapshot:]]
    assert [m["type"] for m in sent] == ["SetPositionMessage", "SceneNodeUpdateMessage"]
    assert set(sent[1]["updates"]) == {"batched_positions", "batched_wxyzs"}
    assert tuple(frame.position) == (0.5, 0.0, 1.0)
    assert np.array_equal(boxes.batched_positions, positions) and np.array_equal(boxes.batched_wxyzs, wxyzs)


def test_place_and_update_serialize_as_viser_serializes_its_own_messages(server: viser.ViserServer) -> None:
    """Fails if viser's messages gain, lose or rename a field, or viser keys a position's slot anew."""
    frame, boxes = torso_and_bodies(server)
    sent: list[viser.infra.Message] = []
    websock = server.scene._websock_interface
    original, websock.queue_message = websock.queue_message, sent.append
    try:
        place(frame, (0.5, 0.0, 1.0))
        update(
            boxes, batched_positions=np.float32([[1, 2, 3], [4, 5, 6]]), batched_wxyzs=np.float32([[0, 0, 1, 0]] * 2)
        )
    finally:
        websock.queue_message = original
    placed, updated = sent
    theirs = (
        _messages.SetPositionMessage(placed.name, placed.position),
        _messages.SceneNodeUpdateMessage(updated.name, updated.updates, updated.owner),
    )
    theirs[0].owner = placed.owner
    for ours, viser_own in zip(sent, theirs):
        assert isinstance(ours, type(viser_own))
        assert ours.redundancy_key() == viser_own.redundancy_key()
        our_buffers: list[memoryview] = []
        their_buffers: list[memoryview] = []
        assert ours.as_serializable_dict(our_buffers) == viser_own.as_serializable_dict(their_buffers)
        assert [bytes(b) for b in our_buffers] == [bytes(b) for b in their_buffers]
        assert msgspec.msgpack.encode(ours.as_serializable_dict()) == msgspec.msgpack.encode(
            viser_own.as_serializable_dict()
        )  # Arrays inline, as a recording keeps them.


def test_chart_data_is_kept_as_the_public_setter_keeps_it(server: viser.ViserServer) -> None:
    series = (viser.uplot.Series(label="t"), viser.uplot.Series(label="y"))
    chart = server.gui.add_uplot(data=(np.zeros(0), np.zeros(0)), series=series)
    columns = np.array([[0.0, 0.5, 1.0], [1.0, 0.25, -2.0]])
    sent: list[viser.infra.Message] = []
    websock = chart._impl.gui_api._websock_interface
    original, websock.queue_message = websock.queue_message, sent.append
    try:
        set_chart_data(chart, columns)
    finally:
        websock.queue_message = original
    assert len(chart.data) == 2 and all(np.array_equal(a, b) for a, b in zip(chart.data, columns))
    (message,) = sent
    on_the_wire = msgspec.msgpack.decode(msgspec.msgpack.encode(message.as_serializable_dict([])))
    assert on_the_wire["updates"] == {"data": columns.tolist()}  # What the browser decodes: lists of numbers.


def test_set_marks_sends_the_marks_as_add_slider_makes_them(server: viser.ViserServer) -> None:
    made = server.gui.add_slider("made", min=0.0, max=1.0, step=0.01, initial_value=0.5, marks=((0.25, "thesis"),))
    slider = server.gui.add_slider("moved", min=0.0, max=1.0, step=0.01, initial_value=0.5, marks=((0.7, "x"),))
    sent: list[viser.infra.Message] = []
    websock = slider._impl.gui_api._websock_interface
    original, websock.queue_message = websock.queue_message, sent.append
    try:
        set_marks(slider, ((0.25, "thesis"),))
    finally:
        websock.queue_message = original
    assert slider._impl.props._marks == made._impl.props._marks
    (message,) = sent
    on_the_wire = msgspec.msgpack.decode(msgspec.msgpack.encode(message.as_serializable_dict([])))
    assert on_the_wire["updates"] == {"_marks": [{"value": 0.25, "label": "thesis"}]}


CAMERA = {"type": "ViewerCameraMessage", "wxyz": [1.0, 0.0, 0.0, 0.0], "position": [0.0, -5.0, 1.0], "fov": 0.6}
CAMERA |= {"near": 0.01, "far": 100.0, "image_height": 720, "image_width": 1280, "look_at": [0.0, 0.0, 0.0]}
CAMERA |= {"up_direction": [0.0, 0.0, 1.0]}
"""What a browser sends first: viser counts a client from then on."""


@contextlib.contextmanager
def browser_tab(
    server: viser.ViserServer, headers: dict[str, str] | None = None
) -> Iterator[tuple[websockets.sync.client.ClientConnection, viser.ClientHandle]]:
    """A websocket that opens as a browser's does, and the client viser counts it as."""
    protocols = [websockets.Subprotocol(f"viser-v{importlib.metadata.version('viser')}")]
    url = f"ws://127.0.0.1:{server.get_port()}"
    with websockets.sync.client.connect(url, subprotocols=protocols, additional_headers=headers) as ws:
        ws.send(msgspec.msgpack.encode(CAMERA))
        wait_until(lambda: len(server.get_clients()) == 1, what="the client")
        yield ws, next(iter(server.get_clients().values()))


def test_send_at_once_drops_the_batching_wait_of_one_browser_only(server: viser.ViserServer) -> None:
    with browser_tab(server) as (_, client):
        buffer = server._websock_server._client_state_from_id[client.client_id].message_buffer
        assert buffer.window_duration_sec > 0  # viser's default: wait for more messages.
        send_at_once(server, client)
        assert buffer.window_duration_sec == 0.0
        assert server._websock_server._broadcast_buffer.window_duration_sec > 0  # Other buffers keep theirs.
        wait_until(lambda: behind(server) == 0, what="viser's sender to take the backlog")


def received_positions(ws: websockets.sync.client.ClientConnection, name: str, last: float) -> list[float]:
    """The x of each position of node ``name`` a browser receives, until it receives ``last``."""
    unzstd, xs = zstandard.ZstdDecompressor(), []
    while not xs or xs[-1] != last:
        frame = ws.recv(timeout=5.0)
        assert isinstance(frame, bytes)
        inner = unzstd.decompress(frame[16 : 16 + int.from_bytes(frame[8:16], "little")])
        messages = msgspec.msgpack.decode(inner)["messages"]
        xs += [m["position"][0] for m in messages if m["type"] == "SetPositionMessage" and m["name"] == name]
    return xs


def test_lean_senders_send_what_is_queued_as_viser_does(server: viser.ViserServer) -> None:
    lean_senders(server)
    with browser_tab(server) as (ws, client):
        send_at_once(server, client)
        frame = client.scene.add_frame("/probe", show_axes=False)
        for x in range(5):
            place(frame, (float(x), 0.0, 0.0))
        assert received_positions(ws, "/probe", 4.0)[-1] == 4.0
        with client.atomic():
            place(frame, (5.0, 0.0, 0.0))
            queued, taken = queued_and_taken(server, client) or (0, 0)
            time.sleep(0.1)
            assert taken < queued and queued_and_taken(server, client) == (queued, taken)  # Held, as viser holds.
        assert received_positions(ws, "/probe", 5.0) == [5.0]
        assert queued_and_taken(server, client) == (queued, queued)  # The cursor viser's garbage collector reads.
        send_at_once(server, client, wait=0.2)  # A window: one send, then nothing for 0.2 s.
        place(frame, (6.0, 0.0, 0.0))
        received_positions(ws, "/probe", 6.0)
        start = time.perf_counter()
        for x in (7.0, 8.0):
            place(frame, (x, 0.0, 0.0))
        assert received_positions(ws, "/probe", 8.0) == [8.0]  # Queued during the wait: 8 replaced 7, as in viser.
        assert time.perf_counter() - start > 0.1
    wait_until(lambda: queued_and_taken(server, client) is None, what="the browser gone")


def test_request_header_reads_the_websocket_requests_accept_language(server: viser.ViserServer) -> None:
    headers = {"Accept-Language": "de-DE,de;q=0.9,en;q=0.8"}
    with browser_tab(server, headers) as (_, client):
        said = request_header(server, client, "Accept-Language")
        assert said == headers["Accept-Language"], "viser no longer keeps the websocket request's headers"
        assert request_header(server, client, "X-Absent") == ""


def test_set_tab_label_renames_one_tab_as_add_tab_names_it(server: viser.ViserServer) -> None:
    panel = server.gui.add_panel()
    first, second = panel.add_tab("One"), panel.add_tab("Two")
    set_tab_label(second, "Zwei")
    assert panel._tab_labels == ("One", "Zwei") and first._label == "One"


def test_a_browser_sets_an_inputs_value_and_nothing_else(server: viser.ViserServer) -> None:
    slider = server.gui.add_slider("probe", min=0.0, max=1.0, step=0.1, initial_value=0.5)
    accept_values_only(server.gui)
    (handler,) = server._websock_server._incoming_handlers[_messages.GuiUpdateMessage]

    async def send(updates: dict) -> None:
        await handler(0, _messages.GuiUpdateMessage(slider._impl.uuid, updates))

    asyncio.run(send({"update_cb": "broken", "removed": True}))  # what no viser client sends
    asyncio.run(send({"value": 0.2, "min": 0.1}))
    assert slider._impl.update_cb == [] and not slider._impl.removed and slider.min == 0.0 and slider.value == 0.5
    asyncio.run(send({"value": 0.3}))
    assert slider.value == 0.3


def test_a_held_frame_is_taken_whole_once_every_sender_is_woken(server: viser.ViserServer) -> None:
    lean_senders(server)
    with browser_tab(server) as (ws, client):
        send_at_once(server, client)
        frame = client.scene.add_frame("/probe", show_axes=False)
        with held(client):
            place(frame, (1.0, 0.0, 0.0))
            queued, taken = queued_and_taken(server, client) or (0, 0)
            time.sleep(0.1)
            assert taken < queued and queued_and_taken(server, client) == (queued, taken)  # Held, as by atomic().
        wake_held()
        assert received_positions(ws, "/probe", 1.0) == [1.0]
        assert queued_and_taken(server, client) == (queued, queued)


def test_handles_of_one_kind_share_their_props_type_hints(server: viser.ViserServer) -> None:
    share_prop_hints()
    share_prop_hints()  # Twice is once.
    first, second = (server.scene.add_label(f"/probe/{k}", f"{k} m") for k in range(2))
    assert first._prop_hints is second._prop_hints
    assert first._prop_hints == get_type_hints(type(first._impl.props))
    frame = server.scene.add_frame("/probe/frame", show_axes=False)
    assert frame._prop_hints == get_type_hints(type(frame._impl.props))
    first.text = "3 m"  # A property set is still checked against them and sent.
    assert first.text == "3 m"


def test_every_private_name_the_app_uses_is_still_there(server: viser.ViserServer) -> None:
    """Fails with the missing name when a viser upgrade removes one (revisit the `<1.2` pin then)."""
    frame = server.scene.add_frame("/probe", show_axes=False)
    chart = server.gui.add_uplot(data=(np.zeros(1), np.zeros(1)), series=(viser.uplot.Series(label="t"),) * 2)
    slider = server.gui.add_slider("probe", min=0.0, max=1.0, step=0.1, initial_value=0.5)
    replay = server.get_scene_serializer()
    panel = server.gui.add_panel()
    websock = server._websock_server
    uses = {
        "viser._messages.SetPositionMessage": _messages,
        "viser._messages.SceneNodeUpdateMessage": _messages,
        "viser._icons.svg_from_icon": _icons,
        "AssignablePropsBase._prop_hints": _assignable_props_api.AssignablePropsBase,
        "node._impl.props": frame._impl,
        "node._impl.position": frame._impl,
        "node._impl.api._queue_scene_message": frame._impl.api,
        "chart._impl.props": chart._impl,
        "chart._queue_update": chart,
        "viser._messages.GuiSliderMark": _messages,
        "slider._impl.props._marks": slider._impl.props,
        "slider._queue_update": slider,
        "server._websock_server._broadcast_buffer": websock,
        "server._websock_server._live_connections": websock,
        "server._websock_server._client_state_from_id": websock,
        "message buffer .window_duration_sec": websock._broadcast_buffer,
        "message buffer .generator_cursors": websock._broadcast_buffer,
        "message buffer .message_counter": websock._broadcast_buffer,
        "message buffer .message_event": websock._broadcast_buffer,
        "message buffer .window_generator": websock._broadcast_buffer,
        "message buffer .pop_message_locked": websock._broadcast_buffer,
        "message buffer .max_window_size": websock._broadcast_buffer,
        "message buffer .persistent_messages": websock._broadcast_buffer,
        "message buffer .done": websock._broadcast_buffer,
        "message buffer .atomic_start": websock._broadcast_buffer,
        "message buffer .atomic_counter": websock._broadcast_buffer,
        "message buffer .event_loop": websock._broadcast_buffer,
        "server._websock_server.get_message_buffer": websock,
        "broadcast buffer .buffer_lock": websock._broadcast_buffer,
        "broadcast buffer .message_from_id": websock._broadcast_buffer,
        "connection .get_message_serializer": viser.infra.WebsockClientConnection,
        "replay._messages": replay,
        "replay._binary_buffers": replay,
        "replay._insert_message": replay,
        "replay._handler._record_lock": replay._handler,
        "replay._handler._record_handles": replay._handler,
        "gui._handle_gui_updates": server.gui,
        "gui._websock_interface": server.gui,
        "interface .unregister_handler": websock,
        "interface ._incoming_handlers": websock,
        "tab ._label": panel.add_tab("probe"),
        "panel ._rebuild_tab_props": panel,
        "gui._panel_lifecycle_lock": server.gui,
    }
    missing = [name for name, owner in uses.items() if not hasattr(owner, name.rsplit(".", 1)[-1])]
    assert not missing, f"viser no longer has: {', '.join(missing)} (app/viser_internals.py uses them)"


def test_every_icon_the_pages_show_is_read_at_start_up() -> None:
    app_dir = ROOT / "app"
    used = {
        name for path in app_dir.glob("*.py") for name in re.findall(r"viser\.Icon\.([A-Z_0-9]+)", path.read_text())
    }
    assert {getattr(viser.Icon, name) for name in used} == set(ICONS)
    _icons.svg_from_icon.cache_clear()
    warm_up(ICONS)
    assert _icons.svg_from_icon.cache_info().currsize == len(ICONS)


def test_the_ground_moves_its_chunks_ahead_instead_of_building_new_ones(server: viser.ViserServer) -> None:
    ground = Ground(server.scene, terrain_profile(GroundParams()))
    ground.cover(0.0)
    replay = server.get_scene_serializer()
    snapshot = len(replay._messages)
    for x in np.arange(0.0, 60.0, 0.5):  # A walk of 60 m.
        ground.cover(float(x))
    built = [m["name"] for _, m in replay._messages[snapshot:] if m["type"] == "BoxMessage"]
    assert built == [f"/world/ground/{slot}/strip" for slot in (3, 4, 5)]  # Only into empty slots: 6 chunks walked.
    sent = [m for _, m in replay._messages[snapshot:]]
    moved = [m["position"] for m in sent if m["type"] == "SetPositionMessage" and m["name"] == "/world/ground/0"]
    assert tuple(moved[-1]) == (80.0, 0.0, 0.0)  # Chunk 8: 25 m ahead of the robot at 59.5 m.


def test_the_ground_labels_the_metres_near_the_robot_with_one_pool_of_labels(server: viser.ViserServer) -> None:
    replay = server.get_scene_serializer()
    snapshot = len(replay._messages)
    ground = Ground(server.scene, terrain_profile(GroundParams()))
    for x in np.arange(0.0, 60.0, 0.5):  # A walk of 60 m.
        ground.cover(float(x))
    sent = [m for _, m in replay._messages[snapshot:]]
    made = [m["name"] for m in sent if m["type"] == "LabelMessage"]
    assert sorted(made) == sorted(f"/world/ground/label_{slot}" for slot in range(LABELS))  # Made once each.
    shown: dict[str, tuple[float, str]] = {}  # label -> (x, text), as the browser last got them
    for m in sent:
        if m.get("name", "").startswith("/world/ground/label_"):
            x, text = shown.get(m["name"], (None, None))
            if m["type"] == "LabelMessage":
                text = m["props"]["text"]  # Its position follows as a SetPositionMessage.
            elif m["type"] == "SetPositionMessage":
                x = m["position"][0]
            elif "updates" in m and "text" in m["updates"]:
                text = m["updates"]["text"]
            shown[m["name"]] = (x, text)
    assert sorted(text for _, text in shown.values()) == sorted(f"{metre} m" for metre in range(49, 70))
    assert all(text == f"{round(x)} m" for x, text in shown.values())


def test_a_new_terrain_moves_the_labels_to_its_heights(server: viser.ViserServer) -> None:
    ground = Ground(server.scene, terrain_profile(GroundParams()))
    ground.cover(0.0)
    stairs = terrain_profile(GroundParams(terrain="stairs", stair_rise=0.05, run_up=0.5))
    replay = server.get_scene_serializer()
    snapshot = len(replay._messages)
    ground.set_terrain(stairs)
    ground.cover(0.0)
    placed = {
        m["name"]: m["position"]
        for _, m in replay._messages[snapshot:]
        if m["type"] == "SetPositionMessage" and "/label_" in m["name"]
    }
    assert len(placed) == LABELS
    assert all(z == pytest.approx(stairs.height(x)) for x, _, z in placed.values())
    assert any(z > 0.0 for _, _, z in placed.values())
