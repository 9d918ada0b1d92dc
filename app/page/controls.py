"""The control panel of one session: status and its description in words, run buttons, robot choice, parameter
sliders, hotkeys."""

from __future__ import annotations

import math
from collections.abc import Awaitable, Callable, Mapping
from typing import Literal, Protocol

import viser

from app.page.access import AccessFolder, Choices
from app.page.describe import Describer
from app.page.folders import FOLDERS, PARAMS, Value
from app.page.inputs import CHOICE_LABELS, MARK, decimals, default_mark, hint, slider_label, slider_step
from app.page.language import N_, Translate
from app.page.texts import Texts
from app.viser_internals import set_marks
from biped.params import (
    ENGINES,
    PARAM_SPECS,
    PRESETS,
    VARIANTS,
    Params,
    ParamSpec,
    resolve,
)

HotKey = Literal["space", "R", "S", "C", "F", "B", "N"]
"""The single keys of the panel's commands."""

SPEEDS = {"0.1x": 0.1, "0.25x": 0.25, "0.5x": 0.5, "1x": 1.0, "2x": 2.0}
PUSHES = {N_("◀ push back"): -1.0, N_("push forward ▶"): 1.0}
"""Direction of each push button; the impulse slider sets its size."""
PUSH_IMPULSE, PUSH_MAX = 0.338, 1.0
"""Default and largest horizontal impulse on the torso (N s): 0.338 is 0.5 m/s for the 0.68 kg robot."""
CHOOSE = N_("(choose)")


class Commands(Choices, Protocol):
    """What the panel asks of its session; every call only queues work for the loop."""

    def set_param(self, name: str, value: Value) -> None: ...
    def reset(self) -> None: ...
    def toggle_pause(self) -> None: ...
    def step_once(self) -> None: ...
    def set_speed(self, speed: float) -> None: ...
    def toggle_record(self, client: viser.ClientHandle | None) -> None: ...
    def push(self, direction: float) -> None: ...
    def set_push_impulse(self, impulse: float) -> None: ...
    def choose(self, variant: str | None = None, preset: str | None = None, engine: str | None = None) -> None: ...
    def set_follow(self, follow: bool) -> None: ...
    def set_auto_reset(self, auto_reset: bool) -> None: ...


def push_impulse(value: object) -> float:
    """A push impulse from the slider (N s): clipped to [0, PUSH_MAX], the default where it is not a number."""
    try:
        impulse = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return PUSH_IMPULSE
    return min(max(impulse, 0.0), PUSH_MAX) if math.isfinite(impulse) else PUSH_IMPULSE


class Controls:
    """Builds the panel into ``gui`` and shows the session's state in it."""

    def __init__(
        self,
        gui: viser.GuiApi,
        commands: Commands,
        values: Mapping[str, Value],
        variant: str,
    ) -> None:
        self._gui = gui
        self._t = Texts.of(gui)
        self._paused, self._recorded = False, None  # what the Pause and Record buttons say
        self._locked: frozenset[str] = frozenset()
        self._defaults = defaults = resolve({"variant": variant})
        self._marks = {
            name: default_mark(name, defaults, self._mark) for name in PARAMS if PARAM_SPECS[name].choices is None
        }
        self.status = gui.add_markdown(N_("Starting…"))
        self.describer = Describer(gui)
        """The robot in words, under the status (shown and sent only while on)."""
        self._keys, self._keys_allowed = True, True  # the tab's choice; the teacher's for the class
        self._hotkeys: list[tuple[viser.CommandHandle, HotKey]] = []
        self.folders: dict[str, viser.GuiFolderHandle] = {}
        """Every folder of the panel by title."""
        with gui.add_folder(N_("Run")) as self.folders["Run"]:
            self.reset = gui.add_button(
                N_("Reset"), icon=viser.Icon.REFRESH, hint=N_("Restart the run from t = 0 (R).")
            )
            self.pause = gui.add_button(N_("Pause"), icon=viser.Icon.PLAYER_PAUSE, hint=N_("Pause or play (space)."))
            self.step = gui.add_button(
                N_("Step"),
                icon=viser.Icon.PLAYER_TRACK_NEXT,
                disabled=True,
                hint=N_("While paused: one control tick (S)."),
            )
            self.speed = gui.add_button_group(N_("Speed"), tuple(SPEEDS), hint=N_("Slow motion or fast forward."))
            self.record = gui.add_button(
                N_("Record"),
                icon=viser.Icon.PLAYER_RECORD,
                hint=N_("Start/stop a recording (C). On stop you get a CSV, a plotly report and a 3D replay."),
            )
            self.push = gui.add_button_group(
                N_("Push the torso"),
                tuple(PUSHES),
                hint=N_("A horizontal shove of the impulse below, at the next tick."),
            )
            self.push_impulse = gui.add_slider(
                N_("Push impulse [N s]"),
                min=0.0,
                max=PUSH_MAX,
                step=0.001,
                initial_value=PUSH_IMPULSE,
                hint=N_("Impulse J of a push; it changes the robot's velocity by J / (total mass)."),
            )
            self.push_effect = gui.add_markdown("")
            self.follow = gui.add_checkbox(N_("Camera follows robot"), True, hint=N_("Off: the camera stays put (F)."))
            self.auto_reset = gui.add_checkbox(N_("Auto-reset after a fall"), False)
        with gui.add_folder(N_("Robot")) as self.folders["Robot"]:
            self.variant = gui.add_dropdown(
                N_("Robot version"),
                VARIANTS,
                initial_value=variant,
                hint=N_("The thesis's robot versions; restarts the run."),
            )
            self.preset = gui.add_dropdown(
                N_("Preset"),
                (CHOOSE, *PRESETS),
                initial_value=CHOOSE,
                hint=N_("Runs from the thesis, and the robot on each terrain; restarts the run."),
            )
            self.engine = gui.add_dropdown(
                N_("Physics engine"),
                ENGINES,
                initial_value=ENGINES[0],
                hint=N_(
                    "pymunk (Biped Lab's), or box2d: the thesis's own engine, one step a 50 Hz tick, its speed"
                    " motor and the gains tuned for it (needs the box2d extra). Restarts this run there, its values"
                    " and preset kept but the gains, which go with the engine's motor; versions and presets then run"
                    " on it."
                ),
            )
            self.defaults = gui.add_button(
                N_("Restore defaults"),
                hint=N_(
                    "This robot version's defaults on this engine (the thesis's values; on box2d its tuned gains);"
                    " restarts."
                ),
            )
        self.inputs: dict[str, viser.GuiSliderHandle[float] | viser.GuiDropdownHandle[str]] = {}
        for folder, names in FOLDERS.items():  # All open: viser's folder header is not reachable by Tab.
            with gui.add_folder(folder) as self.folders[folder]:
                for name in names:
                    self.inputs[name] = self._input(PARAM_SPECS[name], values[name], self._marks.get(name, ()))
        self.access = AccessFolder(gui, commands)  # last, as a page's preferences are (PhET's, a browser's)
        self.members: dict[str, tuple[viser.GuiInputHandle | viser.GuiButtonHandle, ...]] = {
            "Run": (
                self.reset,
                self.pause,
                self.step,
                self.speed,
                self.record,
                self.push,
                self.push_impulse,
                self.follow,
                self.auto_reset,
            ),
            "Robot": (self.variant, self.preset, self.engine, self.defaults),
            **{folder: tuple(self.inputs[name] for name in names) for folder, names in FOLDERS.items()},
        }
        """The inputs of every folder, which a lock disables."""
        self._wire(commands)
        self._add_hotkeys(commands)
        self._t.on_switch(self._say_again)

    def _say_again(self) -> None:
        """After a switch of language: the texts the panel made on the fly, in the new one."""
        for name, handle in self.inputs.items():
            handle.hint = hint(PARAM_SPECS[name], self._t)
            if isinstance(handle, viser.GuiSliderHandle) and self._marks[name] != (
                mark := default_mark(name, self._defaults, self._mark)
            ):
                set_marks(handle, mark)
                self._marks[name] = mark
        self.show_paused(self._paused)
        self.show_recording(self._recorded)
        self.set_keys()

    def _mark(self, label: str) -> str:
        return self._t.language.pgettext(MARK, label)

    def _input(
        self, spec: ParamSpec, value: Value, marks: tuple[tuple[float, str], ...]
    ) -> viser.GuiSliderHandle[float] | viser.GuiDropdownHandle[str]:
        if spec.choices is not None:
            label = CHOICE_LABELS.get(spec.name, spec.name)
            return self._gui.add_dropdown(label, spec.choices, initial_value=str(value), hint=hint(spec, self._t))
        assert spec.lo is not None and spec.hi is not None
        return self._gui.add_slider(
            slider_label(spec, PARAM_SPECS["motor"].default),
            min=float(spec.lo),
            max=float(spec.hi),
            step=slider_step(spec),
            initial_value=float(min(max(float(value), spec.lo), spec.hi)),
            marks=marks,
            hint=hint(spec, self._t),
        )

    def _wire(self, commands: Commands) -> None:
        Handle = viser.GuiInputHandle | viser.GuiButtonHandle | viser.GuiButtonGroupHandle

        def on(handle: Handle, action: Callable[[viser.GuiEvent], object]) -> None:
            folder = next(title for title, handles in self.members.items() if any(h is handle for h in handles))

            async def callback(event: viser.GuiEvent) -> None:
                # A coroutine: viser runs it on its event loop in the order the browser sent its
                # input (plain callbacks race on its thread pool: a click sent before Reset could
                # land after it). It only queues work for the loop, so it never blocks. A value the
                # panel set itself comes back without a client; input to a locked folder (a button
                # group cannot be disabled) or a disabled input is a hostile client's.
                if event.client_id is not None and not self.locked(folder) and not handle.disabled:
                    action(event)

            clickable = isinstance(handle, viser.GuiButtonHandle | viser.GuiButtonGroupHandle)
            (handle.on_click if clickable else handle.on_update)(callback)

        def choose_preset(name: str) -> None:
            if name != self._t(CHOOSE):
                commands.choose(preset=name)

        on(self.reset, lambda _: commands.reset())
        on(self.pause, lambda _: commands.toggle_pause())
        on(self.step, lambda _: commands.step_once())
        on(self.speed, _choice(SPEEDS, commands.set_speed, self._t))
        on(self.record, lambda event: commands.toggle_record(event.client))
        on(self.push, _choice(PUSHES, commands.push, self._t))
        on(self.push_impulse, lambda event: commands.set_push_impulse(event.target.value))
        on(self.follow, lambda event: commands.set_follow(event.target.value))
        on(self.auto_reset, lambda event: commands.set_auto_reset(event.target.value))
        on(self.variant, lambda event: commands.choose(variant=event.target.value))
        on(self.preset, lambda event: choose_preset(event.target.value))
        on(self.engine, lambda event: commands.choose(engine=event.target.value))
        on(self.defaults, lambda _: commands.choose())
        for name, handle in self.inputs.items():
            on(handle, _setter(commands, name))

    def _add_hotkeys(self, commands: Commands) -> None:
        """The commands of Ctrl/Cmd+K, each with its single key (`HotKey`; docs/accessibility.md lists them)."""
        keys: tuple[tuple[str, HotKey, Callable[[viser.CommandEvent], object]], ...] = (
            (N_("Play / pause"), "space", lambda _: commands.toggle_pause()),
            (N_("Reset"), "R", lambda _: commands.reset()),
            (N_("Step (while paused)"), "S", lambda _: commands.step_once()),
            (N_("Record start / stop"), "C", lambda event: commands.toggle_record(event.client)),
            (N_("Camera follows robot on / off"), "F", lambda _: self.toggle_follow(commands)),
            (N_("Push back"), "B", lambda _: commands.push(-1.0)),
            (N_("Push forward"), "N", lambda _: commands.push(1.0)),
        )
        for label, key, action in keys:
            command = self._gui.add_command(label, hotkey=key)
            command.on_trigger(_in_order(self._unless_locked("Run", action)))
            self._hotkeys.append((command, key))

    def set_keys(self, on: bool | None = None, allowed: bool | None = None) -> None:
        """The tab's single-key shortcuts on or off (``on``: its own choice; ``allowed``: the teacher's for the
        class); they work while both are on. Off, the browser is told the commands have no key: Ctrl/Cmd+K
        still lists them."""
        self._keys = self._keys if on is None else on
        self._keys_allowed = self._keys_allowed if allowed is None else allowed
        for command, key in self._hotkeys:
            hotkey = key if self._keys and self._keys_allowed else None
            if command.hotkey != hotkey:
                command.hotkey = hotkey
        self.access.show(self.describer.on, self._keys, self._keys_allowed)

    def set_describe(self, on: bool) -> None:
        """The robot in words on or off (`Describer`)."""
        self.describer.turn(on)
        self.access.show(self.describer.on, self._keys, self._keys_allowed)

    def _unless_locked(
        self, folder: str, action: Callable[[viser.CommandEvent], object]
    ) -> Callable[[viser.CommandEvent], object]:
        return lambda event: None if self.locked(folder) else action(event)

    def locked(self, *folders: str) -> bool:
        """True if any of these folders (titles) is locked or hidden: its input is ignored, wherever it comes from."""
        return any(folder in self._locked for folder in folders)

    def arrange(self, hidden: frozenset[str], locked: frozenset[str]) -> None:
        """Leave the ``hidden`` folders (titles) off the panel and disable the inputs of the ``locked`` ones.

        Button groups cannot be disabled in viser: a lock ignores their clicks (`locked`) instead.
        """
        self._locked = locked | hidden
        for title, folder in self.folders.items():
            folder.visible = title not in hidden
            for handle in self.members[title]:
                if not isinstance(handle, viser.GuiButtonGroupHandle):
                    handle.disabled = self.locked(title) or (
                        handle is self.step and self.pause.label == self._t("Pause")
                    )

    def toggle_follow(self, commands: Commands) -> None:
        self.follow.value = not self.follow.value
        commands.set_follow(self.follow.value)

    def show_values(self, values: Mapping[str, Value], base: Params, preset: str | None) -> None:
        """Move the inputs to these values, and the version, preset and engine dropdowns to ``base``'s (their echo
        is ignored). Each slider's step hits its value, a joint gain's unit is that of ``base``'s motor, and
        its mark is the robot version's value on that engine and motor (`default_mark`)."""
        self.variant.value = base.variant
        self.preset.value = preset or self._t(CHOOSE)
        self.engine.value = base.sim.engine
        self._defaults = defaults = resolve(
            {
                "variant": base.variant,
                "engine": base.sim.engine,
                "motor": base.sim.motor,
                "strategy": base.gait.strategy,
            }
        )
        for name, handle in self.inputs.items():
            if isinstance(handle, viser.GuiSliderHandle):
                spec = PARAM_SPECS[name]
                step, label = slider_step(spec, float(values[name])), slider_label(spec, base.sim.motor)
                if handle.step != step:
                    handle.step, handle.precision = step, decimals(step)
                if handle.label != label:
                    handle.label = label
                if self._marks.get(name) != (mark := default_mark(name, defaults, self._mark)):
                    set_marks(handle, mark)
                    self._marks[name] = mark
            handle.value = values[name]

    def show_paused(self, paused: bool) -> None:
        self._paused = paused
        self.pause.label = self._t("Play") if paused else self._t("Pause")
        self.pause.icon = viser.Icon.PLAYER_PLAY if paused else viser.Icon.PLAYER_PAUSE
        self.step.disabled = not paused or self.locked("Run")

    def show_push(self, impulse: float, mass: float) -> None:
        """Say what velocity change the push impulse gives a robot of this mass."""
        self.push_effect.content = f"Δv = J / m = {impulse:.3f} N s / {mass:.3f} kg = **{impulse / mass:.2f} m/s**"

    def show_recording(self, seconds: float | None) -> None:
        """The Record button as Record, or as Stop with the seconds recorded (in the brand colour: white on
        Mantine's red would be 3.3:1)."""
        t, self._recorded = self._t, seconds
        label = t("Record") if seconds is None else t("Stop recording ({seconds} s)").format(seconds=f"{seconds:.1f}")
        if self.record.label != label:
            self.record.label = label
        icon = viser.Icon.PLAYER_RECORD if seconds is None else viser.Icon.PLAYER_STOP
        if self.record.icon != icon:
            self.record.icon = icon


def _choice(
    table: Mapping[str, float], action: Callable[[float], None], t: Translate
) -> Callable[[viser.GuiEvent], None]:
    """A button-group callback of ``table``'s labels as ``t`` shows them; it ignores any other label (only a
    hostile client sends one)."""

    def callback(event: viser.GuiEvent) -> None:
        label = next((label for label in table if t(label) == event.target.value), None)
        if label is not None:
            action(table[label])

    return callback


def _in_order(action: Callable[[viser.CommandEvent], object]) -> Callable[[viser.CommandEvent], Awaitable[None]]:
    """A hotkey callback as a coroutine, run in input order on viser's event loop (see Controls._wire)."""

    async def callback(event: viser.CommandEvent) -> None:
        action(event)

    return callback


def _setter(commands: Commands, name: str) -> Callable[[viser.GuiEvent], None]:
    return lambda event: commands.set_param(name, event.target.value)
