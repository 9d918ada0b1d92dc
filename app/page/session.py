"""One robot: its panel, plots and scene, and the commands for its simulation, driven by the loop thread only.

GUI callbacks (viser's thread pool) never touch the session's state: they call the
command methods below, which only store a slider value or queue an action. The
simulation itself runs in the loop's batch runner (the server's worker processes): each
frame the session sends it commands (:meth:`Session.prepare`), draws what it has
(:meth:`Session.draw`) and takes the resulting frame (:meth:`Session.receive`).
"""

from __future__ import annotations

import contextlib
import math
import sys
import threading
import traceback
from collections.abc import Callable
from concurrent.futures import Executor
from pathlib import Path

import viser

from app.page.actions import Actions
from app.page.analysis import STEPS_SHOWN
from app.page.atlas import Atlases
from app.page.biped_texts import biped_text
from app.page.choice import changed, chosen, engine_missing, loaded, off_panel
from app.page.controls import PUSH_IMPULSE, push_impulse
from app.page.delivery import Delivery
from app.page.facade import PageFacade
from app.page.folders import PARAMS, Value
from app.page.language import DEFAULT, Notice, language
from app.page.plots import SAMPLE_SECONDS
from app.page.recorder import Recorder
from app.page.robot_page import RobotPage
from app.page.scene_rate import SceneRate
from app.page.status import Status, pending_settings, run_status
from app.page.texts import Texts, TranslatedGui
from app.sim.host import Command, Failure, Push, Reset, Result, Run, SetParams
from app.sim.loop import Capacity, SimClock
from app.sim.memory import Releaser
from app.sim.mirror import SimMirror
from app.sim.runs import RunLog
from app.viser_internals import held, queued_and_taken
from biped.params import ParamError, Params, params_for_variant, with_overrides
from biped.robot import total_mass

AUTO_RESET_AFTER = 2.0
"""Wall seconds a fallen robot lies before auto-reset restarts it."""
STATUS_PERIOD = 0.5
"""Wall seconds between status refreshes."""
LOST_RECENT = 30.0
"""Wall seconds for which the status says what the run has lost to a busy server after it last lost some."""


class Session(PageFacade):
    """A simulation with its own panel and scene: one per browser tab, or one shared by all."""

    browser = True  # It draws for a page of its own.

    def __init__(
        self,
        server: viser.ViserServer,
        gui: viser.GuiApi,
        scene: viser.SceneApi,
        owner: viser.ClientHandle | None,
        files: Executor,
        releaser: Releaser,
        key: int,
        atlases: Atlases,
        record_dir: Path | None = None,
        capacity: Capacity | None = None,
        lang: str = DEFAULT,
    ) -> None:
        """``releaser``: the server's, which deliveries share; ``key``: the loop's for this simulation; ``atlases``:
        the Atlas tab's; ``record_dir``: where the server keeps a copy of every recording (None: nowhere);
        ``capacity``: the loop's, shown in the status when the server cannot keep up; ``lang``: the page's
        language (`app.page.language.choose`)."""
        self.texts = Texts(language(lang))
        """The page's language; every element of the page is made through ``self.gui``, which translates."""
        self.gui = gui = TranslatedGui(gui, self.texts)
        self._capacity = capacity
        self.key = key
        self.owner = owner
        self._held = server if owner is None else owner
        self._sender: Callable[[], tuple[int, int] | None] = (
            (lambda: None) if owner is None else (lambda: queued_and_taken(server, owner))
        )
        self.scene_rate = SceneRate()
        """The scene frames a second the tab's browser is really sent (measured only for a tab of its own)."""
        self._base = params_for_variant(Params().variant)
        self.actions = Actions()
        """What the browser, the class and the server ask of this session, for the loop thread."""
        self._commands: list[Command] = [Reset(self._base)]
        self._changes: dict[str, Value] = {}
        self._changes_lock = threading.Lock()
        self._update_lock = threading.Lock()
        self._values: dict[str, Value] = {name: self._base.get(name) for name in PARAMS}
        self._off_panel: dict[str, Value] = {}
        self._preset: str | None = None
        self.mirror = SimMirror(self._base, STEPS_SHOWN)
        """The state of the simulation's last frame (it runs in the loop's batch runner)."""
        self.clock = SimClock(self._base.sim.control_dt)
        self._lost_at, self._losing = -math.inf, False  # when the run last lost time; whether recently
        self.paused = False
        self.speed = 1.0
        self.follow = True
        self.auto_reset = False
        self.push_impulse = PUSH_IMPULSE
        self.error: str | None = None
        self.notice: Notice | None = None
        self.closed = False
        self._fell_at: float | None = None
        self._next_status = 0.0
        self._run_params = self._base
        self.runs = RunLog(self._base)
        """What the current run did, for the lesson's checks and the class."""
        self.page = RobotPage(gui, scene, self, self._values, self.mirror, files, atlases)
        self.page.show_push(self.push_impulse, self.mirror.params)
        delivery = Delivery(files, releaser, record_dir, self._report)
        self.recorder = Recorder(server, owner, delivery, self.say, self.page.controls.show_recording, self.page.resend)

    # -- commands: called from GUI callbacks, they only store values or queue actions --
    def set_param(self, name: str, value: Value) -> None:
        with self._changes_lock:
            self._changes[name] = value

    def reset(self) -> None:
        self.actions.put(self._reset, heavy=True)

    def toggle_pause(self) -> None:
        self.actions.put(self._toggle_pause)

    def step_once(self) -> None:
        self.actions.put(self._step_once)

    def set_speed(self, speed: float) -> None:
        self.actions.put(lambda: setattr(self, "speed", speed))

    def toggle_record(self, client: viser.ClientHandle | None) -> None:
        self.actions.put(lambda: self.recorder.toggle(client, self.mirror.params, lambda: self.closed), heavy=True)

    def push(self, direction: float) -> None:
        """Push the torso forward (+1) or back (-1) with the impulse of the slider."""
        self.actions.put(lambda: self._push(direction * self.push_impulse))

    def set_push_impulse(self, impulse: float) -> None:
        self.actions.put(lambda: self._set_push_impulse(impulse))

    def choose(self, variant: str | None = None, preset: str | None = None, engine: str | None = None) -> None:
        """Switch robot version, preset or physics engine (`app.page.choice.chosen`), or (none) restore the
        defaults; restarts the run."""
        self.actions.put(lambda: self._choose(variant, preset, engine), heavy=True)

    def load(self, variant: str, values: dict[str, Value]) -> None:
        """Switch to this robot version with these values over its defaults (checked already); restarts.
        An ``engine`` among the values brings that engine's defaults first (`biped.params.resolve`)."""
        self.actions.put(lambda: self._load(variant, values), heavy=True)

    def set_paused(self, paused: bool) -> None:
        self.actions.put(lambda: self._toggle_pause() if self.paused != paused else None)

    def call_soon(self, action: Callable[[], None]) -> None:
        """Run ``action`` in the loop thread before the next frame (where the session's state may be read)."""
        self.actions.soon(action)

    def setup(self) -> tuple[str, dict[str, Value]]:
        """The robot version, and the values of this run: the physics engine, any value off the panel
        that a link set (a motor, a friction), then the panel's (read in the loop thread)."""
        return self._base.variant, {"engine": self._base.sim.engine, **self._off_panel, **self._values}

    def set_follow(self, follow: bool) -> None:
        self.actions.put(lambda: setattr(self, "follow", follow))

    def set_auto_reset(self, auto_reset: bool) -> None:
        self.actions.put(lambda: setattr(self, "auto_reset", auto_reset))

    # -- the loop's side ---------------------------------------------------------------
    def prepare(self, now: float, wall_dt: float) -> tuple[Command, ...]:
        """Run queued actions; this frame's commands for the simulation: changes, pushes, the ticks due."""
        with self._update_lock:
            if self.closed:
                return ()
            self.actions.run()  # One restart or recording toggle a frame (each rebuilds the run or the scene).
            if self._changes:  # Also while paused, so Step and the status see them.
                self._apply_changes()
            running = not (self.paused or self.mirror.fall or self.error)
            dropped = self.clock.dropped
            ticks = self.clock.due(wall_dt, self.speed) if running else 0
            if self.clock.dropped > dropped:
                self._lost_at = now
            self._losing = now - self._lost_at < LOST_RECENT
            if ticks:
                # Only the ticks the charts plot come back, unless a recording needs them all.
                self._commands.append(Run(ticks, 0.0 if self.recorder.recording else SAMPLE_SECONDS))
            if running:
                self.clock.record(now, ticks * self.clock.control_dt)
            self._after_fall(now)
            commands, self._commands = tuple(self._commands), []
            return commands

    def draw(self, now: float) -> None:
        """Send the scene, plots and status of the last frame received to the browser(s), all at once; nothing
        while the tab's sender has not yet taken the last frame (what is not drawn waits for the next)."""
        with self._update_lock:
            if self.closed:
                return
            before = self._sender()
            if before is not None and before[1] < before[0] and self.recorder.recording is None:
                self.scene_rate.skipped(now)  # This frame would go out merged with the last, still unsent.
                return
            with held(self._held):  # The browser applies one frame's updates together; the loop wakes its sender.
                self._draw_frame(now)
            if before is not None and (after := self._sender()) is not None:
                queued, taken = before
                self.scene_rate.drew(now, taken, queued, after[0])

    def receive(self, result: Result | None) -> None:
        """Take the simulation's new frame: its ticks feed the plots and any recording."""
        with self._update_lock:
            if self.closed or result is None:
                return
            if isinstance(result, Failure):
                self.error = self.error or result.error
                return
            self.mirror.update(result)
            if result.view is not None and result.view.scene is not None:
                self.page.scene.take(result.view.scene)
            self.runs.add(result)
            completed = {step.index: step for step in result.steps}
            recording = self.recorder.recording
            for tick in result.ticks:
                self.page.plots.sample(tick, self.clock.control_dt)
                if recording is not None:
                    recording.add(tick, completed.pop(tick.step, None))
            if recording is not None and (limit := recording.full):
                self.recorder.stop(None, self.mirror.params, lambda: self.closed, limit)

    def fail(self, error: Exception) -> None:
        """Stop this session after an exception; its status says what happened."""
        self.error = f"{type(error).__name__}: {error}"
        traceback.print_exception(error, file=sys.stderr)
        with contextlib.suppress(Exception):  # The loop must survive a broken session.
            self._show_status()

    def close(self) -> None:
        """The browser left: stop for good (waits for a running update); a recording is kept on the server."""
        with self._update_lock:
            self.closed = True
        self.recorder.keep(self.mirror.params)

    def _report(self, notice: Notice) -> None:
        """Show ``notice`` in the status (from any thread: the loop thread sets it)."""
        self.call_soon(lambda: setattr(self, "notice", notice))

    def _apply_changes(self) -> None:
        with self._changes_lock:
            changes, self._changes = self._changes, {}
        try:
            values = changed(self._base, self._values, changes)
            params = with_overrides(self._base, values)
        except ParamError as error:  # Only a hostile client sends such a value: show the values in use.
            self._ignored(str(error))
            return
        moved, self._values, self.notice = values != {**self._values, **changes}, values, None
        self._commands.append(SetParams(params))
        if moved:  # The panel shows the gains that came with the law.
            self._show_values(self._preset)

    def _reset(self) -> None:
        if self._changes:
            self._apply_changes()
        recording = self.recorder.recording  # A recording restarts with the run, for the same client.
        if recording is not None:
            self.recorder.stop(None, self.mirror.params, lambda: self.closed)
        params = with_overrides(self._base, self._values)
        self._commands.append(Reset(params))
        self.clock.control_dt = params.sim.control_dt  # The engine's control tick.
        self.mirror = SimMirror(params, STEPS_SHOWN)  # Nothing to draw until the new run's first frame.
        self._run_params = params
        self.runs.restart(params)
        self.error, self._fell_at = None, None
        self.clock.clear()
        self.clock.dropped = 0.0
        self.page.restart(self.mirror, self.push_impulse)
        if recording is not None:
            self.recorder.start(recording.client)

    def _set_push_impulse(self, impulse: float) -> None:
        self.push_impulse = push_impulse(impulse)
        self.page.show_push(self.push_impulse, self.mirror.params)

    def _push(self, impulse: float) -> None:
        self._commands.append(Push(impulse))
        self.runs.push(impulse, total_mass(self.mirror.params))

    def _load(self, variant: str, values: dict[str, Value]) -> None:
        base, missing = loaded(variant, values)
        self._use(base, None)
        if missing:
            self.notice = lambda t: t(
                "This setup's engine is missing ({missing}): it runs on pymunk, with the thesis's gains."
            ).format(missing=missing)

    def _toggle_pause(self) -> None:
        self.paused = not self.paused
        self.clock.clear()
        self.page.controls.show_paused(self.paused)

    def _step_once(self) -> None:
        if self.paused and not (self.mirror.fall or self.error):
            self._commands.append(Run(1))

    def _choose(self, variant: str | None, preset: str | None, engine: str | None) -> None:
        if engine is not None and variant is None and preset is None and self._changes:
            self._apply_changes()  # A slider moved in the same frame is part of the run taken to the engine.
        try:
            base, preset = chosen(self._base, self.setup()[1], self._preset, variant, preset, engine)
        except ParamError as error:  # A name no dropdown offers: keep running, show the robot in use.
            self._ignored(str(error))
            return
        self._use(base, preset)

    def _use(self, base: Params, preset: str | None) -> None:
        """Run from ``base`` (its values on the panel); restarts. An engine whose extra is missing is refused."""
        if missing := engine_missing(base.sim.engine):  # Keep running on the engine in use; say how to install it.
            self._ignored(missing)
            return
        self._base, self._preset = base, preset
        self._values: dict[str, Value] = {name: self._base.get(name) for name in PARAMS}
        self._off_panel = off_panel(base, PARAMS)
        with self._changes_lock:
            self._changes.clear()
        self._show_values(preset)
        self._reset()

    def _ignored(self, error: str) -> None:
        """A change refused for ``error`` (biped's English, translated): say so, show the values in use."""
        self.notice = lambda t: t("Ignored: {error}").format(error=biped_text(error, t))
        self._show_values(self._preset)

    def _show_values(self, preset: str | None) -> None:
        """Move the panel to the values, robot version and engine in use."""
        self.page.controls.show_values(self._values, self._base, preset)

    def _after_fall(self, now: float) -> None:
        if self.mirror.fall is None:
            return
        if self._fell_at is None:
            self._fell_at = now
        elif self.auto_reset and now - self._fell_at >= AUTO_RESET_AFTER:
            self._reset()

    def _draw_frame(self, now: float) -> None:
        self.page.draw(now, self.mirror, self.follow, self.recorder.recording, broken=self.error is not None)
        if now >= self._next_status:
            self._next_status = now + STATUS_PERIOD
            self._show_status(now)

    def _show_status(self, now: float | None = None) -> None:
        """Show the run's status (and, at wall time ``now``, describe it in words if that is on)."""
        self.page.show_status(self.status(), self.mirror.params, self.recorder.seconds, self.runs, now)

    def status(self) -> Status:
        """A snapshot of the run for the status panel."""
        return run_status(
            self.mirror,
            paused=self.paused,
            real_time_factor=self.clock.real_time_factor,
            speed=self.speed,
            overload=self._capacity.message() if self._capacity is not None else None,
            lost=self.clock.dropped if self._losing else 0.0,
            auto_reset=self.auto_reset,
            error=self.error,
            pending=pending_settings({name: self._values[name] for name in PARAMS}, self._run_params),
            notice=self.notice(self.texts) if self.notice is not None else None,
            scene_hz=self.scene_rate.hz,
            texts=self.texts,
        )
