"""A ghost robot: a second simulation in the same scene, under another foot-placement law, from the same start.

The ghost is a :class:`~app.sim.loop.Steppable` of its own (its simulation runs in the
engine beside its owner's), restarted with every run of its owner, paused and sped
up with it. It is drawn as translucent boxes (one batched mesh) behind the owner's robot, under the
``/world`` frame that following shifts, and a chart plots both robots' speeds.
"""

from __future__ import annotations

import dataclasses
import math
import threading
from collections.abc import Callable
from typing import Protocol

import numpy as np
import viser

from app.page.language import N_, Notice
from app.page.plots import SAMPLE_SECONDS, Strip
from app.page.scene import add_boxes
from app.page.texts import Texts
from app.sim.host import Command, Failure, Reset, Result, Run, SetParams
from app.sim.loop import RealTimeLoop, SimClock
from app.sim.mirror import SimMirror
from app.sim.runs import RunLog
from app.sim.scene_frame import box_poses
from app.viser_internals import update
from biped.params import STRATEGIES, Params
from biped.robot import body_sizes

GHOST_Y, GHOST_OPACITY, GHOST_COLOR = 0.55, 0.35, (120, 200, 150)
"""The ghost stands behind the robot (the camera looks from -y), translucent green."""
ROUND = 2e-3
"""Positions and angles are sent rounded to this (m, rad), only when they changed."""
NONE = N_("(no ghost)")
SERIES = (
    (N_("v_d (desired)"), "#d62728", (6.0, 4.0)),
    (N_("v you (CoM)"), "#1f77b4", None),
    (N_("v ghost (CoM)"), "#2ca02c", None),
)


class GhostOwner(Protocol):
    """What a ghost reads of the session it walks beside (in the loop thread) and asks of it."""

    closed: bool
    paused: bool
    speed: float
    runs: RunLog
    mirror: SimMirror
    texts: Texts
    """The page's language (`app.page.texts.Texts`)."""

    @property
    def world(self) -> object: ...
    def locked(self, *folders: str) -> bool: ...
    def say(self, notice: Notice) -> None: ...
    def reset(self) -> None: ...
    def call_soon(self, action: Callable[[], None]) -> None: ...


def ghost_params(params: Params, strategy: str) -> Params:
    """The owner's parameters under another foot-placement law."""
    return dataclasses.replace(params, gait=dataclasses.replace(params.gait, strategy=strategy))


class Ghost:
    """The ghost's simulation and its boxes in the owner's scene."""

    browser = False  # It draws into its owner's page.

    def __init__(self, key: int, owner: GhostOwner, scene: viser.SceneApi, strategy: str, chart: Strip) -> None:
        self.key = key
        self.owner, self.strategy, self._scene, self._chart = owner, strategy, scene, chart
        self.mirror = SimMirror(ghost_params(owner.runs.params, strategy), 0)
        self.clock = SimClock(owner.mirror.params.sim.control_dt)
        self._run = -1  # the owner's run the ghost follows
        self._params = owner.mirror.params
        self._boxes: viser.BatchedMeshHandle | None = None
        self._names: tuple[str, ...] = ()
        self._sent: np.ndarray | None = None  # the rounded poses last sent
        self._world: object = None
        self._next_sample = -math.inf
        self.error: str | None = None

    def prepare(self, now: float, wall_dt: float) -> tuple[Command, ...]:
        owner, commands = self.owner, []
        if owner.closed:
            return ()
        if owner.runs.number != self._run:
            self._run, self._params = owner.runs.number, owner.mirror.params
            self.mirror = SimMirror(ghost_params(owner.runs.params, self.strategy), 0)
            self.clock.clear()
            self.clock.control_dt = self.mirror.params.sim.control_dt
            self.error, self._next_sample = None, -math.inf
            self._chart.clear()
            commands.append(Reset(self.mirror.params))
        elif owner.mirror.params is not self._params:  # The owner moved a slider: the ghost follows.
            self._params = owner.mirror.params
            commands.append(SetParams(ghost_params(owner.mirror.params, self.strategy)))
        if not (owner.paused or self.mirror.fall or self.error) and (ticks := self.clock.due(wall_dt, owner.speed)):
            commands.append(Run(ticks))
        return tuple(commands)

    def receive(self, result: Result | None) -> None:
        if isinstance(result, Failure):
            self.error = result.error
        elif result is not None:
            self.mirror.update(result)

    def draw(self, now: float) -> None:
        view, tick, mine = self.mirror.view, self.mirror.last_tick, self.owner.mirror.last_tick
        if view is None or self.owner.closed:
            return
        if self.owner.world is not self._world:  # The owner's scene was (re)built: so are the boxes.
            self._world = self.owner.world
            self._build()
        if self._boxes is not None and all(name in view.poses for name in self._names):
            poses = np.round(np.array([view.poses[name] for name in self._names]) / ROUND) * ROUND
            if not np.array_equal(poses, self._sent):
                self._sent = poses
                positions, wxyzs = box_poses(poses, GHOST_Y)
                update(self._boxes, batched_positions=positions, batched_wxyzs=wxyzs)
        if mine is not None and tick is not None and mine.t >= self._next_sample:
            self._next_sample = mine.t + SAMPLE_SECONDS
            self._chart.add((mine.t, mine.v_d, mine.vx_com, tick.vx_com))
        self._chart.flush()

    def _build(self) -> None:
        """The ghost's boxes: one batched mesh, one message a frame."""
        if self._boxes is not None:
            self._boxes.remove()
        sizes = body_sizes(self.mirror.params)
        self._names, self._sent = tuple(sizes), None
        scales = np.array([(sx, 0.05, sz) for sx, sz in sizes.values()], dtype=np.float32)
        self._boxes = add_boxes(self._scene, "/world/ghost/bodies", scales, GHOST_COLOR, opacity=GHOST_OPACITY)

    def fail(self, error: Exception) -> None:
        self.error = f"{type(error).__name__}: {error}"

    def close(self) -> None:
        """Remove the boxes (the loop frees the simulation)."""
        if self._boxes is not None:
            self._boxes.remove()
        self._boxes = None


class GhostTab:
    """The Side-by-side tab: which law the ghost walks under, and the chart of both speeds."""

    def __init__(self, gui: viser.GuiApi, owner: GhostOwner, scene: viser.SceneApi, loop: RealTimeLoop) -> None:
        self._owner, self._scene, self._loop = owner, scene, loop
        self._t = owner.texts
        gui.add_markdown(
            N_(
                "A **ghost** robot (translucent green, behind yours) walks the same setup from the same start "
                "under another foot-placement law. Reset restarts both."
            )
        )
        self.law = gui.add_dropdown(N_("Ghost's law"), (NONE, *STRATEGIES), initial_value=NONE)
        self.chart = Strip(gui, N_("CoM velocity: you and the ghost"), "m/s", SERIES, 220)
        self.ghost: Ghost | None = None
        self._closed = False
        self._lock = threading.Lock()  # `close` comes from viser's disconnect thread, `show` from the loop's
        self.law.on_update(lambda event: owner.call_soon(lambda: self.choose(str(event.target.value))))

    @property
    def strategy(self) -> str | None:
        return self.ghost.strategy if self.ghost is not None else None

    def choose(self, strategy: str) -> None:
        """The student's choice (in the loop thread): a new ghost restarts the run, unless Run is locked."""
        if strategy in STRATEGIES and self._owner.locked("Run"):
            self._owner.say(lambda t: t("Ignored: a ghost restarts the run, and the Run folder is locked."))
            self.law.value = self.strategy or self._t(NONE)
        else:
            self.show(strategy)

    def show(self, strategy: str | None) -> None:
        """Walk a ghost under ``strategy`` (None or NONE: no ghost); call in the loop thread."""
        with self._lock:
            if not self._closed:
                self._show(strategy if strategy in STRATEGIES else None)

    def _show(self, strategy: str | None) -> None:
        if strategy == self.strategy:
            return
        if self.ghost is not None:
            self._loop.remove(("ghost", self.ghost.key))
            self.ghost.close()
            self.ghost = None
        if strategy is not None:
            self.ghost = Ghost(self._loop.new_key(), self._owner, self._scene, strategy, self.chart)
            self._loop.add(("ghost", self.ghost.key), self.ghost)
            self._owner.reset()  # From the same start.
        self.law.value = strategy or self._t(NONE)

    def close(self) -> None:
        """Remove the ghost for good: a choice still queued when the tab closed makes none."""
        with self._lock:
            self._closed = True
            self._show(None)
