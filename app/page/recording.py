"""Record / stop: telemetry CSVs, a plotly report and a 3D replay of one browser's run."""

from __future__ import annotations

import time
import weakref
from dataclasses import dataclass
from pathlib import Path

import viser
import viser.infra

from app.viser_internals import replay_size, unregister_replay
from biped.files import write_atomic
from biped.params import Params
from biped.report import html_report
from biped.telemetry import StepRecord, Telemetry, Tick

MAX_SECONDS = 120.0
"""Simulated seconds after which a recording stops by itself (it keeps files small)."""
MIN_SECONDS = 0.2
"""Simulated seconds a recording needs to be kept: shorter ones (Record pressed twice) build no files."""
MAX_MEGABYTES = 64.0
"""Estimated memory a recording may hold before it stops by itself (many tabs share the server)."""
TICK_BYTES, MESSAGE_BYTES = 1100, 500
"""Estimated bytes of one kept tick and of one recorded scene message (without its arrays), for MAX_MEGABYTES."""


@dataclass(frozen=True)
class Download:
    name: str
    content: bytes


class Recording:
    """Ticks and steps of a run from the moment Record was pressed, plus its 3D replay."""

    def __init__(
        self, replay: viser.infra.StateSerializer, client: viser.ClientHandle | None, session: str, number: int
    ) -> None:
        """``session``: the session's name in file names (unique in the server); ``number``: this recording's
        among the session's."""
        self.client = client
        """The browser that started the recording: it gets the files unless another one stops it."""
        self.telemetry = Telemetry()
        self._replay = replay
        # A dropped recording (too short, or replaced on Reset) is never serialized; viser would feed its
        # replay every later message of the connection (of the server in --shared mode) for good.
        weakref.finalize(self, unregister_replay, replay)
        self._replay_time: float | None = None
        self._buffers_seen, self._buffer_bytes = 0, 0
        self.stem = f"biped-lab-{time.strftime('%Y%m%d-%H%M%S')}-{session}-{number:04d}"
        """File name stem: start time, session and number, so recordings never overwrite each other."""

    @property
    def seconds(self) -> float:
        ticks = self.telemetry.ticks
        return ticks[-1].t - ticks[0].t if len(ticks) > 1 else 0.0

    @property
    def megabytes(self) -> float:
        """Estimated memory held: ticks, replay messages and the arrays they carry."""
        messages, _ = replay_size(self._replay)
        return (len(self.telemetry.ticks) * TICK_BYTES + messages * MESSAGE_BYTES + self._buffer_bytes) / 1e6

    @property
    def full(self) -> str | None:
        """Why the recording must stop now (a limit reached), or None."""
        if self.seconds >= MAX_SECONDS:
            return f"it reached the {MAX_SECONDS:g} s limit"
        if self.megabytes >= MAX_MEGABYTES:
            return f"it reached the {MAX_MEGABYTES:g} MB size limit"
        return None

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
        _, buffers = replay_size(self._replay)
        self._buffer_bytes += sum(buffer.nbytes for buffer in buffers[self._buffers_seen :])
        self._buffers_seen = len(buffers)

    def finish(self, params: Params) -> list[Download]:
        """The files of this recording under ``params`` (call once, off the loop thread)."""
        return [
            Download(f"{self.stem}-ticks.csv", self.telemetry.ticks_csv().encode()),
            Download(f"{self.stem}-steps.csv", self.telemetry.steps_csv().encode()),
            Download(f"{self.stem}-report.html", html_report(self.telemetry, params).encode()),
            Download(f"{self.stem}-replay3d.html", self._replay.as_html().encode()),
        ]


def keep(files: list[Download], directory: Path) -> Path:
    """Write a recording's files into ``directory`` (created on demand), each whole or not at all."""
    directory.mkdir(parents=True, exist_ok=True)
    for download in files:
        write_atomic(directory / download.name, download.content)
    return directory
