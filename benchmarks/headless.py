"""A headless browser tab for the app's scripts: it opens the websocket as a browser does,
learns the panel from the messages it receives, and sends GUI input straight over the wire.

Scene numbers that arrive as msgpack floats (positions, orientations, node updates) are
checked as they come: any non-finite one is kept in ``Tab.non_finite``.
"""

from __future__ import annotations

import asyncio
import importlib.metadata
import math
import re
import time
from dataclasses import dataclass, field
from typing import Any

import msgspec
import websockets
import zstandard
from load_clients import SCENE_UPDATES, SIM_TIME, camera_message, decode

INPUTS = ("Slider", "Dropdown", "ButtonGroup", "Checkbox", "Button")
"""The GUI element kinds a tab can send input to (viser's Gui<kind>Message)."""


@dataclass
class Element:
    """One GUI element of the panel as the server announced it."""

    uuid: str
    kind: str
    label: str
    options: tuple[str, ...] = ()
    lo: float | None = None
    hi: float | None = None


def numbers(value: Any) -> list[float]:
    """Every float in a decoded message value (nested lists and dicts)."""
    if isinstance(value, float):
        return [value]
    if isinstance(value, dict):
        return [x for v in value.values() for x in numbers(v)]
    if isinstance(value, (list, tuple)):
        return [x for v in value for x in numbers(v)]
    return []


@dataclass
class Tab:
    """One headless tab: its connection, the panel it was sent and what it saw."""

    ws: websockets.ClientConnection
    elements: dict[str, Element] = field(default_factory=dict)
    status: str = ""
    sim_time: float | None = None
    sim_total: float = 0.0
    """Simulated seconds seen advancing, summed over resets."""
    frames: int = 0
    """Websocket frames that moved a scene node (as load_clients counts them)."""
    non_finite: list[str] = field(default_factory=list)
    theme: dict = field(default_factory=dict)
    """The page's theme as the server configured it (show_share_button, ...)."""
    _unzstd: zstandard.ZstdDecompressor = field(default_factory=zstandard.ZstdDecompressor)
    _camera: tuple[list[float], list[float]] = ([0.0, 0.0, 0.75], [-1.2, -6.0, 1.65])

    @classmethod
    async def open(cls, url: str) -> Tab:
        version = importlib.metadata.version("viser")
        ws = await websockets.connect(
            re.sub(r"^http", "ws", url.rstrip("/")),
            subprotocols=[websockets.Subprotocol(f"viser-v{version}")],
            max_size=None,
            compression=None,
        )
        tab = cls(ws)
        await ws.send(camera_message(*tab._camera))
        return tab

    async def pump(self, seconds: float) -> None:
        """Receive and handle messages for ``seconds`` (answering camera moves like a browser)."""
        stop = time.perf_counter() + seconds
        while (left := stop - time.perf_counter()) > 0:
            try:
                frame = await asyncio.wait_for(self.ws.recv(), timeout=left)
            except asyncio.TimeoutError:
                return
            assert isinstance(frame, bytes)
            look_at, position = self._camera
            moved = scene = False
            for message in decode(frame, self._unzstd):
                kind = message["type"]
                if kind == "SetCameraPositionMessage":
                    position, moved = list(message["position"]), True
                elif kind == "SetCameraLookAtMessage":
                    look_at, moved = list(message["look_at"]), True
                elif kind == "GuiUpdateMessage":
                    text = str(message["updates"].get("_markdown", ""))
                    if (t := SIM_TIME.search(text)) is not None:
                        self._sim_status(text, float(t.group(1)))
                elif kind == "ThemeConfigurationMessage":
                    self.theme = message
                elif kind.startswith("Gui") and "props" in message:
                    self._learn(message)
                elif "name" in message:
                    scene |= self._check(message)
            self.frames += scene
            if moved:
                self._camera = (look_at, position)
                await self.ws.send(camera_message(look_at, position))

    def _learn(self, message: dict) -> None:
        kind, props = message["type"][3:-7], message["props"]
        if kind in INPUTS and "label" in props:
            options = tuple(props.get("options") or ())
            self.elements[props["label"]] = Element(
                message["uuid"], kind, props["label"], options, props.get("min"), props.get("max")
            )

    def _sim_status(self, text: str, sim_time: float) -> None:
        if self.sim_time is not None and sim_time > self.sim_time:
            self.sim_total += sim_time - self.sim_time
        self.status, self.sim_time = text, sim_time

    def _check(self, message: dict) -> bool:
        """Keep any non-finite number; True if the message moves a node."""
        bad = [x for x in numbers({k: v for k, v in message.items() if k != "type"}) if not math.isfinite(x)]
        if bad:
            self.non_finite.append(f"{message['type']} {message.get('name')}: {bad[:3]}")
        return message["type"] in SCENE_UPDATES

    async def send(self, message: dict) -> None:
        await self.ws.send(msgspec.msgpack.encode(message))

    async def update(self, label: str, value: Any, prop: str = "value") -> None:
        """What a browser sends when an input changes (any value, any property)."""
        await self.send({"type": "GuiUpdateMessage", "uuid": self.elements[label].uuid, "updates": {prop: value}})

    async def click(self, label: str) -> None:
        await self.update(label, True)

    async def close(self) -> None:
        await self.ws.close()
