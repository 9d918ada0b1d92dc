"""The panel's Accessibility folder: the page's language, the robot described in words, and the single-key
shortcuts on or off.

No link and no teacher can lock or hide it (it is not among `app.page.controls.FOLDERS`):
a student can always turn the description on and the shortcuts off. The teacher can
turn the shortcuts off for the whole class; a student cannot turn them back on then.
docs/accessibility.md lists every key.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import viser

from app.page.describe import STEP_PERIOD
from app.page.language import LANGUAGES, N_, page_language
from app.page.texts import Texts

TITLE = N_("Accessibility")
LANGUAGE = N_("Language")
LANGUAGE_HINT = N_("The language of this page; also lang=de (en, de, es, fr, zh) in a link.")
DESCRIBE = N_("Describe the robot in words")
DESCRIBE_HINT = N_(
    "A screen reader reads the robot's state once a step (at most every {period:g} s) and what happens to it: a"
    " fall and its cause, a push and the recovery, a reset. Also: describe=1 in a link."
)
KEYS = N_("Single-key shortcuts")
KEYS_HINT = N_(
    "Off: Space and the letters below do nothing on this page (they clash with screen readers); every button"
    " still works with Tab and Enter, and Ctrl/Cmd+K lists every command. Also: keys=off in a link."
)
KEYS_ON_TEXT = N_(
    "Keys: **Space** play / pause, **R** reset, **S** one control tick while paused, **C** record start / stop,"
    " **F** camera follows on / off, **B** push back, **N** push forward; **Ctrl/Cmd+K** lists every command."
)
KEYS_OFF_TEXT = N_("Single-key shortcuts are off; **Ctrl/Cmd+K** lists every command.")
KEYS_CLASS_OFF_TEXT = N_(
    "Your teacher turned single-key shortcuts off for the class; **Ctrl/Cmd+K** lists every command."
)
"""The folder's texts."""


class Choices(Protocol):
    """What the folder asks of its session; each call only queues work for the loop."""

    def set_describe(self, on: bool) -> None: ...
    def set_keys(self, on: bool) -> None: ...
    def set_language(self, code: str) -> None: ...


class AccessFolder:
    """The folder's inputs, built where ``gui`` adds elements now."""

    def __init__(self, gui: viser.GuiApi, choices: Choices) -> None:
        self._t = t = Texts.of(gui)
        names = {**LANGUAGES, t.code: t.language.name}  # a link's hidden pseudo-locale shows as its code
        with gui.add_folder(TITLE):
            self.language = gui.add_dropdown(
                LANGUAGE, tuple(names.values()), initial_value=t.language.name, hint=LANGUAGE_HINT
            )
            self.describe = gui.add_checkbox(DESCRIBE, False, hint=t(DESCRIBE_HINT).format(period=STEP_PERIOD))
            self.keys = gui.add_checkbox(KEYS, True, hint=KEYS_HINT)
            self.text = gui.add_markdown(KEYS_ON_TEXT)
            self.page_language = gui.add_html(page_language(t.code))
        _on_tick(self.describe, choices.set_describe)
        _on_tick(self.keys, choices.set_keys)
        codes = {name: code for code, name in names.items()}
        _on_choice(self.language, lambda name: choices.set_language(codes[name]) if name in codes else None)

    def show(self, describe: bool, keys: bool, keys_allowed: bool) -> None:
        """Tick the boxes as the session has them; the shortcuts' box is disabled while the teacher has them off."""
        if self.describe.value != describe:
            self.describe.value = describe
        if self.keys.value != keys:
            self.keys.value = keys
        self.keys.disabled = not keys_allowed
        if self.describe.hint != (hint := self._t(DESCRIBE_HINT).format(period=STEP_PERIOD)):
            self.describe.hint = hint
        if self.language.value != self._t.language.name:
            self.language.value = self._t.language.name
        if self.page_language.content != (lang := page_language(self._t.code)):
            self.page_language.content = lang
        text = self._t(KEYS_CLASS_OFF_TEXT if not keys_allowed else KEYS_ON_TEXT if keys else KEYS_OFF_TEXT)
        if self.text.content != text:
            self.text.content = text


def _on_tick(box: viser.GuiCheckboxHandle, choose: Callable[[bool], None]) -> None:
    async def callback(event: viser.GuiEvent) -> None:
        # In input order on viser's event loop (see `Controls._wire`); the panel's own echo has no client,
        # and a disabled box's input is a hostile client's.
        if event.client_id is not None and not box.disabled:
            choose(event.target.value is True)

    box.on_update(callback)


def _on_choice(dropdown: viser.GuiDropdownHandle, choose: Callable[[str], None]) -> None:
    async def callback(event: viser.GuiEvent) -> None:
        if event.client_id is not None:  # In input order; the panel's own echo has no client.
            choose(str(event.target.value))

    dropdown.on_update(callback)
