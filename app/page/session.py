"""One robot: its panel, plots and scene, and the commands for its simulation, driven by the loop thread only.

GUI callbacks (viser's thread pool) never touch the session's state: they call the
command methods below, which only store a slider value or queue an action. The
simulation itself runs in the loop's engine (the server's worker process): each
frame the session sends it commands (:meth:`Session.prepare`), draws what it has
(:meth:`Session.draw`) and takes the resulting frame (:meth:`Session.receive`).
"""

from __future__ import annotations

import contextlib
import itertools
import math
import queue
import sys
import threading
import traceback
from collections.abc import Callable
from concurrent.futures import Executor
from pathlib import Path

import viser

from app.classroom.scenario import off_defaults
from app.page.analysis import STEPS_SHOWN, AnalysisPanel
from app.page.atlas import AtlasPanel
from app.page.biped_texts import biped_text
from app.page.controls import PARAMS, PUSH_IMPULSE, PUSH_MAX, Controls, Value
from app.page.delivery import Delivery
from app.page.help import add_help
from app.page.language import DEFAULT, N_, language
from app.page.plots import SAMPLE_SECONDS, LivePlots
from app.page.recording import MIN_SECONDS, Recording
from app.page.scene import RobotScene
from app.page.status import Status, engine_line, status_text
from app.page.texts import Texts, TranslatedGui
from app.sim.host import Command, Failure, Push, Reset, Result, Run, SetParams
from app.sim.loop import Capacity, SimClock
from app.sim.mirror import SimView
from app.sim.runs import RunLog
from app.viser_internals import replay_serializer
from biped.analysis import hip_energy, v_d_meaning
from biped.engines import EngineMissingError, simulation_class
from biped.params import (
    PARAM_SPECS,
    ParamError,
    Params,
    params_for_preset,
    params_for_variant,
    resolve,
    thesis_gains,
    with_overrides,
)
from biped.reach import limits
from biped.robot import total_mass

AUTO_RESET_AFTER = 2.0
"""Wall seconds a fallen robot lies before auto-reset restarts it."""
STATUS_PERIOD = 0.5
"""Wall seconds between status refreshes."""
LOST_RECENT = 30.0
"""Wall seconds for which the status says what the run has lost to a busy server after it last lost some."""
MAX_QUEUED = 1000
"""Actions from the browser a session holds; beyond them (a client flooding the server) they are dropped."""
_KEYS = itertools.count(1)
"""Numbers the sessions of this server process: the engine's key for each one's simulation."""


class Session:
    """A simulation with its own panel and scene: one per browser tab, or one shared by all."""

    browser = True  # It draws for a page of its own.

    def __init__(
        self,
        server: viser.ViserServer,
        gui: viser.GuiApi,
        scene: viser.SceneApi,
        owner: viser.ClientHandle | None,
        files: Executor,
        record_dir: Path | None = None,
        capacity: Capacity | None = None,
        lang: str = DEFAULT,
    ) -> None:
        """``record_dir``: where the server keeps a copy of every recording (None: nowhere);
        ``capacity``: the loop's, shown in the status when the server cannot keep up; ``lang``: the page's
        language (`app.page.language.choose`)."""
        self.texts = Texts(language(lang))
        """The page's language; every element of the page is made through ``self.gui``, which translates."""
        self.gui = gui = TranslatedGui(gui, self.texts)
        self._own_language = False  # whether the student chose the language (a link, the dropdown)
        self._server = server
        self._capacity = capacity
        self.key = next(_KEYS)
        self.owner = owner
        self._delivery = Delivery(files, record_dir, self._report, self.texts)
        self._atomic = server.atomic if owner is None else owner.atomic
        self._base = params_for_variant(Params().variant)
        self._actions: queue.SimpleQueue[tuple[Callable[[], None], bool]] = queue.SimpleQueue()
        self._commands: list[Command] = [Reset(self._base)]
        self._changes: dict[str, Value] = {}
        self._changes_lock = threading.Lock()
        self._update_lock = threading.Lock()
        self._values: dict[str, Value] = {name: self._base.get(name) for name in PARAMS}
        self._off_panel: dict[str, Value] = {}
        self._preset: str | None = None
        self.sim = SimView(self._base, STEPS_SHOWN)
        self.clock = SimClock(self._base.sim.control_dt)
        self._lost_at, self._losing = -math.inf, False  # when the run last lost time; whether recently
        self.paused = False
        self.speed = 1.0
        self.follow = True
        self.auto_reset = False
        self.push_impulse = PUSH_IMPULSE
        self.error: str | None = None
        self.notice: str | None = None
        self.recording: Recording | None = None
        self.closed = False
        self._fell_at: float | None = None
        self._dirty = True
        self._next_status = 0.0
        self._status = ""
        self._drawn = -1.0
        self._run_params = self._base
        self.runs = RunLog(self._base)
        """What the current run did, for the lesson's checks and the class."""

        self.controls = Controls(gui, self, self._values, self._base.variant)
        side = gui.add_panel()
        with side.add_tab(N_("Live plots"), icon=viser.Icon.CHART_LINE):
            self.plots = LivePlots(gui)
        with side.add_tab(N_("Analysis"), icon=viser.Icon.CHART_DOTS):
            self.analysis = AnalysisPanel(gui, files)
        with side.add_tab(N_("Atlas"), icon=viser.Icon.LAYOUT_GRID):
            self.atlas = AtlasPanel(gui, self.controls.inputs, self)
        with side.add_tab(N_("How it works"), icon=viser.Icon.BOOK):
            add_help(gui)
        side.dock_left()
        side.set_width(360)
        self.side = side
        """The side panel: the classroom adds its tabs to it."""
        self.scene = RobotScene(scene, self.sim.terrain)
        self.scene.build(self.sim.body_sizes())
        self.controls.show_push(self.push_impulse, total_mass(self.sim.params))

    # -- commands: called from GUI callbacks, they only store values or queue actions --
    def set_param(self, name: str, value: Value) -> None:
        with self._changes_lock:
            self._changes[name] = value

    def reset(self) -> None:
        self._queue(self._reset, heavy=True)

    def toggle_pause(self) -> None:
        self._queue(self._toggle_pause)

    def step_once(self) -> None:
        self._queue(self._step_once)

    def set_speed(self, speed: float) -> None:
        self._queue(lambda: setattr(self, "speed", speed))

    def toggle_record(self, client: viser.ClientHandle | None) -> None:
        self._queue(lambda: self._toggle_record(client), heavy=True)

    def push(self, direction: float) -> None:
        """Push the torso forward (+1) or back (-1) with the impulse of the slider."""
        self._queue(lambda: self._push(direction * self.push_impulse))

    def set_push_impulse(self, impulse: float) -> None:
        self._queue(lambda: self._set_push_impulse(impulse))

    def choose(self, variant: str | None = None, preset: str | None = None, engine: str | None = None) -> None:
        """Switch robot version, preset or physics engine, or (none) restore the defaults; restarts the run.

        A version or preset runs on the engine in use; an engine runs this run's values there,
        with the gains of that engine's motor.
        """
        self._queue(lambda: self._choose(variant, preset, engine), heavy=True)

    def load(self, variant: str, values: dict[str, Value]) -> None:
        """Switch to this robot version with these values over its defaults (checked already); restarts.

        An ``engine`` among the values brings that engine's defaults first (`biped.params.resolve`).
        """
        self._queue(lambda: self._load(variant, values), heavy=True)

    def set_paused(self, paused: bool) -> None:
        self._queue(lambda: self._toggle_pause() if self.paused != paused else None)

    def call_soon(self, action: Callable[[], None]) -> None:
        """Run ``action`` in the loop thread before the next frame (where the session's state may be read)."""
        self._actions.put((action, False))

    def _queue(self, action: Callable[[], None], heavy: bool = False) -> None:
        """Queue a browser's action for the loop thread; dropped while MAX_QUEUED wait (a flood)."""
        if self._actions.qsize() < MAX_QUEUED:
            self._actions.put((action, heavy))

    def setup(self) -> tuple[str, dict[str, Value]]:
        """The robot version, and the values of this run: the physics engine, any value off the panel
        that a link set (a motor, a friction), then the panel's (read in the loop thread)."""
        return self._base.variant, {"engine": self._base.sim.engine, **self._off_panel, **self._values}

    def set_follow(self, follow: bool) -> None:
        self._queue(lambda: setattr(self, "follow", follow))

    def set_auto_reset(self, auto_reset: bool) -> None:
        self._queue(lambda: setattr(self, "auto_reset", auto_reset))

    def set_describe(self, on: bool) -> None:
        """The robot described in words under the status, or not (sent only while on)."""
        self._queue(lambda: self.controls.set_describe(on))

    def set_keys(self, on: bool) -> None:
        """This tab's single-key shortcuts on or off."""
        self._queue(lambda: self.controls.set_keys(on=on))

    def set_language(self, code: str, own: bool = True) -> None:
        """Show the page in the language ``code``: the student's own choice (a link, the dropdown), or
        (``own=False``) the class's, which a page whose student chose one keeps out of."""
        self._queue(lambda: self._set_language(code, own))

    def _set_language(self, code: str, own: bool) -> None:
        if own or not self._own_language:
            self._own_language = self._own_language or own
            self.texts.switch(language(code))
            self._status = ""  # said again at the next refresh

    # -- the loop's side ---------------------------------------------------------------
    def prepare(self, now: float, wall_dt: float) -> tuple[Command, ...]:
        """Run queued actions; this frame's commands for the simulation: changes, pushes, the ticks due."""
        with self._update_lock:
            if self.closed:
                return ()
            while not self._actions.empty():
                action, heavy = self._actions.get()
                action()
                if heavy:  # One restart or recording toggle a frame (each rebuilds the run or the scene).
                    break
            if self._changes:  # Also while paused, so Step and the status see them.
                self._apply_changes()
            running = not (self.paused or self.sim.fall or self.error)
            dropped = self.clock.dropped
            ticks = self.clock.due(wall_dt, self.speed) if running else 0
            if self.clock.dropped > dropped:
                self._lost_at = now
            self._losing = now - self._lost_at < LOST_RECENT
            if ticks:
                # Only the ticks the charts plot come back, unless a recording needs them all.
                self._commands.append(Run(ticks, 0.0 if self.recording else SAMPLE_SECONDS))
            if running:
                self.clock.record(now, ticks * self.clock.control_dt)
            self._after_fall(now)
            commands, self._commands = tuple(self._commands), []
            return commands

    def draw(self, now: float) -> None:
        """Send the scene, plots and status of the last frame received to the browser(s), all at once."""
        with self._update_lock:
            if not self.closed:
                with self._atomic():  # The browser applies one frame's updates together.
                    self._draw_frame(now)

    def receive(self, result: Result | None) -> None:
        """Take the simulation's new frame: its ticks feed the plots and any recording."""
        with self._update_lock:
            if self.closed or result is None:
                return
            if isinstance(result, Failure):
                self.error = self.error or result.error
                return
            self.sim.update(result)
            self.runs.add(result)
            completed = {step.index: step for step in result.steps}
            for tick in result.ticks:
                self.plots.sample(tick, self.clock.control_dt)
                if self.recording is not None:
                    self.recording.add(tick, completed.pop(tick.step, None))
            if self.recording is not None and (limit := self.recording.full):
                self._stop_recording(None, limit)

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
            recording, self.recording = self.recording, None
        if recording is not None:
            self._delivery.send(recording, None, self.sim.params, "the tab was closed", lambda: True)

    def _report(self, notice: str) -> None:
        """Show ``notice`` in the status (from any thread: the loop thread sets it)."""
        self.call_soon(lambda: setattr(self, "notice", notice))

    def _apply_changes(self) -> None:
        with self._changes_lock:
            changes, self._changes = self._changes, {}
        values = {**self._values, **changes}
        try:
            params = with_overrides(self._base, values)
        except ParamError as error:  # Only a hostile client sends such a value: show the values in use.
            self.notice = self.texts("Ignored: {error}").format(error=biped_text(str(error), self.texts))
            self._show_values(self._preset)
            return
        self._values, self.notice = values, None
        self._commands.append(SetParams(params))

    def _reset(self) -> None:
        if self._changes:
            self._apply_changes()
        restart = self.recording is not None
        client = self.recording.client if restart else None  # who gets the next files
        if restart:
            self._stop_recording(None)
        params = with_overrides(self._base, self._values)
        self._commands.append(Reset(params))
        self.clock.control_dt = params.sim.control_dt  # The engine's control tick.
        self.sim = SimView(params, STEPS_SHOWN)  # Nothing to draw until the new run's first frame.
        self._run_params = params
        self.runs.restart(params)
        self.error, self._fell_at, self._dirty = None, None, True
        self.clock.clear()
        self.clock.dropped = 0.0
        self.plots.clear()
        self.scene.clear_trail()
        self.scene.set_terrain(self.sim.terrain)
        self.scene.build(self.sim.body_sizes())
        self.controls.show_push(self.push_impulse, total_mass(self.sim.params))
        if restart:
            self._start_recording(client)

    def _set_push_impulse(self, impulse: float) -> None:
        try:
            value = float(impulse)
        except (TypeError, ValueError):
            value = math.nan
        self.push_impulse = min(max(value, 0.0), PUSH_MAX) if math.isfinite(value) else PUSH_IMPULSE
        self.controls.show_push(self.push_impulse, total_mass(self.sim.params))

    def _push(self, impulse: float) -> None:
        self._commands.append(Push(impulse))
        self.runs.push(impulse, total_mass(self.sim.params))

    def _load(self, variant: str, values: dict[str, Value]) -> None:
        missing = _engine_missing(str(values.get("engine", Params().sim.engine)))
        if missing:  # A setup for an engine this server lacks: the rest of it on pymunk, its gains the thesis's.
            values = {name: value for name, value in values.items() if name not in _with_engine(variant)}
        self._use(resolve({"variant": variant, **values}), None)
        if missing:
            self.notice = self.texts(
                "This setup's engine is missing ({missing}): it runs on pymunk, with the thesis's gains."
            ).format(missing=missing)

    def _toggle_pause(self) -> None:
        self.paused = not self.paused
        self.clock.clear()
        self.controls.show_paused(self.paused)

    def _step_once(self) -> None:
        if self.paused and not (self.sim.fall or self.error):
            self._commands.append(Run(1))

    def _choose(self, variant: str | None, preset: str | None, engine: str | None) -> None:
        switch = engine is not None and variant is None and preset is None
        engine = engine or self._base.sim.engine
        try:
            if preset:
                base = params_for_preset(preset, engine)
            elif switch:  # This run on another engine: its values, but the gains, which go with the motor.
                if self._changes:  # A slider moved in the same frame is part of the run.
                    self._apply_changes()
                bound = _with_engine(self._base.variant)
                kept = {name: value for name, value in self.setup()[1].items() if name not in bound}
                base, preset = resolve({"variant": self._base.variant, **kept, "engine": engine}), self._preset
            else:
                base = resolve({"variant": variant or self._base.variant, "engine": engine})
        except ParamError as error:  # A name no dropdown offers: keep running, show the robot in use.
            self.notice = self.texts("Ignored: {error}").format(error=biped_text(str(error), self.texts))
            self._show_values(self._preset)
            return
        self._use(base, preset)

    def _use(self, base: Params, preset: str | None) -> None:
        """Run from ``base`` (its values on the panel); restarts. An engine whose extra is missing is refused."""
        if missing := _engine_missing(base.sim.engine):  # Keep running on the engine in use; say how to install it.
            self.notice = self.texts("Ignored: {error}").format(error=missing)
            self._show_values(self._preset)
            return
        self._base, self._preset = base, preset
        self._values: dict[str, Value] = {name: self._base.get(name) for name in PARAMS}
        self._off_panel = off_panel(base)
        with self._changes_lock:
            self._changes.clear()
        self._show_values(preset)
        self._reset()

    def _show_values(self, preset: str | None) -> None:
        """Move the panel to the values, robot version and engine in use."""
        self.controls.show_values(self._values, self._base, preset)

    def _toggle_record(self, client: viser.ClientHandle | None) -> None:
        if self.recording is not None:
            self._stop_recording(client)
        elif self._delivery.busy:  # One recording's files at a time: a click storm queues no more.
            self.notice = self.texts(
                "The last recording's files are still on their way: press Record again in a moment."
            )
        else:
            self._start_recording(client)

    def _start_recording(self, client: viser.ClientHandle | None) -> None:
        replay = replay_serializer(self._server, self.owner)
        if self.owner is not None:
            self.scene.resend()  # A per-browser connection keeps no scene history to start from.
            self._dirty = True
        session = "shared" if self.owner is None else f"c{self.owner.client_id}"
        self.recording = Recording(replay, client or self.owner, session)
        self.controls.show_recording(0.0)

    def _stop_recording(self, client: viser.ClientHandle | None, limit: str | None = None) -> None:
        recording, self.recording = self.recording, None
        self.controls.show_recording(None)
        if recording is not None and recording.seconds < MIN_SECONDS:  # A double click, or a click storm.
            self.notice = self.texts("Recording dropped: shorter than {seconds} s.").format(seconds=f"{MIN_SECONDS:g}")
        elif recording is not None:
            if limit is not None:
                limited = biped_text(limit, self.texts)
                self.notice = self.texts("**Recording stopped by itself:** {limit}. Its files follow.").format(
                    limit=limited
                )
            self._delivery.send(recording, client or recording.client, self.sim.params, limit, lambda: self.closed)

    def _after_fall(self, now: float) -> None:
        if self.sim.fall is None:
            return
        if self._fell_at is None:
            self._fell_at = now
        elif self.auto_reset and now - self._fell_at >= AUTO_RESET_AFTER:
            self._reset()

    def _draw_frame(self, now: float) -> None:
        view = self.sim.view
        if view is not None and self.error is None and (self._dirty or self._drawn != self.sim.time):
            if all(map(math.isfinite, view.overlay.hip)):
                if self.recording is not None:
                    self.recording.frame(self.sim.time)
                landings = [(step.x_target, step.x_touchdown) for step in self.sim.steps]
                self.scene.draw(self.sim.time, view.poses, view.overlay, self.follow, view.lipm_path, landings)
            self._drawn, self._dirty = self.sim.time, False
        self.plots.refresh(now)
        self.analysis.update(self.sim.steps, self.sim.params)
        self.atlas.update(self.sim.params.get)
        if now >= self._next_status:
            self._next_status = now + STATUS_PERIOD
            status = self._show_status()
            if self.controls.describer.on:
                self.controls.describer.update(now, status, self.runs)

    def _show_status(self) -> Status:
        """Show the run's status; the status shown."""
        status = self.status()
        text = status_text(status, self.texts)
        if text != self._status:
            self._status = text
            self.controls.status.content = text
        v_d = self.sim.params.gait.v_d
        meaning = biped_text(v_d_meaning(self.sim.params), self.texts)
        caption = self.texts("Red dashes: v_d = {v_d:.2f} m/s; {meaning}.").format(v_d=v_d, meaning=meaning)
        if caption != self.plots.caption.content:
            self.plots.caption.content = caption
        if self.recording is not None:
            self.controls.show_recording(self.recording.seconds)
        return status

    def status(self) -> Status:
        """A snapshot of the run for the status panel."""
        sim, tick = self.sim, self.sim.last_tick
        energy = None
        if tick is not None and sim.view is not None:
            energy = hip_energy(tick.x_hip, tick.vx_hip, sim.view.stance_x, sim.params)
        return Status(
            time=sim.time,
            steps=sim.step_count,
            distance=tick.x_com - sim.start_x if tick is not None else 0.0,
            paused=self.paused,
            real_time_factor=self.clock.real_time_factor,
            speed=self.speed,
            overload=self._capacity.message() if self._capacity is not None else None,
            lost=self.clock.dropped if self._losing else 0.0,
            v_d=sim.params.gait.v_d,
            v_d_meaning=v_d_meaning(sim.params),
            terrain=None if sim.terrain.flat else sim.terrain.spec,
            climb=sim.climb(),
            last_step=(sim.steps[-1].v_mean, sim.steps[-1].v_touchdown) if sim.steps else None,
            energy=energy,
            fall=sim.fall,
            auto_reset=self.auto_reset,
            error=self.error,
            pending=tuple(
                _assignment(name, self._values[name])
                for name in PARAMS
                if PARAM_SPECS[name].applies == "reset" and self._values[name] != self._run_params.get(name)
            ),
            notice=self.notice,
            engine=engine_line(sim.params, self.texts),
            limits=limits(sim.params),
        )

    def status_text(self) -> str:
        """The status panel's Markdown (`app.page.status.status_text` of `status()`)."""
        return status_text(self.status(), self.texts)


def off_panel(params: Params) -> dict[str, Value]:
    """The values of ``params`` that no panel input shows and that differ from its robot version's
    defaults on its engine (`off_defaults`): what a link set beyond the panel, which a setup carries on."""
    hidden = {name: params.get(name) for name in PARAM_SPECS if name not in {*PARAMS, "variant"}}
    return {name: value for name, value in off_defaults(params.variant, hidden).items() if name != "engine"}


def _with_engine(variant: str) -> set[str]:
    """The values that go with the physics engine: it, its motor and step rate, and the gains."""
    return {"engine", "motor", "dt", "substeps", *thesis_gains(variant)}


def _engine_missing(engine: str) -> str | None:
    """Why ``engine`` cannot run on this server (the install line of its missing extra), else None."""
    try:
        simulation_class(engine)
    except EngineMissingError as error:
        return str(error)
    return None


def _assignment(name: str, value: Value) -> str:
    """``symbol = value`` of a parameter (its name where it has no symbol)."""
    symbol = PARAM_SPECS[name].symbol
    return f"{name if symbol == '-' else symbol} = {value:g}" if isinstance(value, float) else f"{name} = {value}"
