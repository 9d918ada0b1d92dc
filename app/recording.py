"""Record / stop: telemetry CSVs, a plotly report and a 3D replay of one browser's run."""

from __future__ import annotations

import time
from dataclasses import dataclass

import viser
import viser.infra

from biped.params import Params
from biped.report import html_report
from biped.telemetry import StepRecord, Telemetry, Tick

MAX_SECONDS = 120.0
"""Simulated seconds after which a recording stops by itself (it keeps files small)."""


def replay_serializer(server: viser.ViserServer, client: viser.ClientHandle | None) -> viser.infra.StateSerializer:
    """Start recording what one browser sees, for an offline 3D replay (``as_html()``).

    ``server.get_scene_serializer()`` records only the shared scene (``server.scene``
    with its state now: up axis, initial camera, theme), which is all there is in
    --shared mode. A per-browser scene goes through that browser's connection,
    which viser offers no public recorder for: we record the connection (viser
    1.1 internals, covered by the browser test) after the same snapshot of the
    shared state. The connection keeps no history of its own, so the caller must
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


@dataclass(frozen=True)
class Download:
    name: str
    content: bytes


class Recording:
    """Ticks and steps of a run from the moment Record was pressed, plus its 3D replay."""

    def __init__(self, replay: viser.infra.StateSerializer, client: viser.ClientHandle | None) -> None:
        self.client = client
        """The browser that started the recording: it gets the files unless another one stops it."""
        self.telemetry = Telemetry()
        self._replay = replay
        self._replay_time: float | None = None
        self.stamp = time.strftime("%Y%m%d-%H%M%S")

    @property
    def seconds(self) -> float:
        ticks = self.telemetry.ticks
        return ticks[-1].t - ticks[0].t if len(ticks) > 1 else 0.0

    @property
    def full(self) -> bool:
        return self.seconds >= MAX_SECONDS

    def add(self, tick: Tick, step: StepRecord | None) -> None:
        """Keep a tick, and the step record it completed if any."""
        self.telemetry.ticks.append(tick)
        if step is not None:
            self.telemetry.steps.append(step)

    def frame(self, sim_time: float) -> None:
        """Advance the replay's clock to ``sim_time`` before this frame's scene updates go out."""
        if self._replay_time is not None and sim_time > self._replay_time:
            self._replay.insert_sleep(sim_time - self._replay_time)
        self._replay_time = sim_time

    def finish(self, params: Params) -> list[Download]:
        """The files of this recording under ``params`` (call once, off the loop thread)."""
        stem = f"biped-lab-{self.stamp}"
        return [
            Download(f"{stem}-ticks.csv", self.telemetry.ticks_csv().encode()),
            Download(f"{stem}-steps.csv", self.telemetry.steps_csv().encode()),
            Download(f"{stem}-report.html", html_report(self.telemetry, params).encode()),
            Download(f"{stem}-replay3d.html", self._replay.as_html().encode()),
        ]
