"""The robot in words: what the status shows and what happens to the run, as sentences for a screen reader.

The sentences go to a polite live region under the status: one element with
``aria-live="polite"`` that stays in the page while its text changes, so a screen
reader reads each new text when it is idle. Only a tab that turned descriptions on
(its panel, or ``describe=1`` in its link) has the region shown and sent; the others
are sent nothing more than the hidden element. Why once a step at most every
STEP_PERIOD seconds: docs/design.md, "The robot in words".
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from html import escape

import viser

from app.page.biped_texts import biped_text
from app.page.language import N_, Translate
from app.page.status import Status
from app.page.texts import Texts
from app.sim.runs import PushRecord, RunLog
from biped.engines.core import Fall
from biped.pushes import RECOVERY_BAND, SETTLED_RUN, recovery

TEXTS = {
    "standing": N_("The robot stands at the start: v_d {v_d:.2f} m/s."),
    "step": N_(
        "Step {steps}: mean speed {mean:.2f} m/s, touchdown speed {touchdown:.2f} m/s, v_d {v_d:.2f} m/s;"
        " {distance:.1f} m walked."
    ),
    "paused": N_("Paused at step {steps}, t = {time:.1f} s."),
    "playing": N_("Playing from step {steps}."),
    "reset": N_("Reset: a new run from t = 0 at v_d {v_d:.2f} m/s."),
    "push_forward": N_("Pushed forward at step {steps}: the speed changes by {dv:.2f} m/s."),
    "push_back": N_("Pushed back at step {steps}: the speed changes by {dv:.2f} m/s."),
    "recovered": N_(
        "Recovered from the push by step {steps}: mean speed {speed:.2f} m/s, within {band:.0f} % of"
        " the {before:.2f} m/s before the push."
    ),
    "recovered_v_d": N_(
        "Recovered from the push by step {steps}: mean speed {speed:.2f} m/s, within {band:.0f} % of v_d."
    ),
    "not_recovered": N_(
        "{count} steps after the push the robot walks on at {speed:.2f} m/s, not yet within"
        " {band:.0f} % of its speed before it."
    ),
    "fell": N_("The robot fell at step {steps}, t = {time:.1f} s: {reason}. Press Reset to restart."),
    "fell_auto": N_("The robot fell at step {steps}, t = {time:.1f} s: {reason}. Auto-reset restarts it."),
    "error": N_("Simulation error: press Reset to start again."),
}
"""Every sentence of the description, whole (each takes its figures by name)."""
REGION = (
    '<div role="status" aria-live="polite" aria-atomic="true" style="font-size:var(--mantine-font-size-sm)">'
    "{text}</div>"
)
"""The live region's markup (at the size of the status's text); it stays the same element while its text changes."""
STEP_PERIOD = 5.0
"""Wall seconds at least between two step sentences, and from an event to the next step sentence."""
WATCH_STEPS = 15
"""Steps after a push within which a recovery is announced; after them, that it has not come."""


@dataclass
class _Watch:
    """A push whose recovery is awaited."""

    push: PushRecord
    before: float | None  # m/s, mean speed of the last step before the push (None: none walked)


class Describer:
    """The live region of one panel, and what it last said."""

    def __init__(self, gui: viser.GuiApi) -> None:
        self.region = gui.add_markdown("", visible=False)
        self._t = Texts.of(gui)
        self.on = False
        self._said_at = -math.inf
        self._run = 0
        self._steps = 0
        self._paused = False
        self._pushes = 0
        self._fall: Fall | None = None
        self._error: str | None = None
        self._watch: _Watch | None = None

    def turn(self, on: bool) -> None:
        """Descriptions on (the region shown, the state said at the next update) or off (nothing more sent)."""
        if on != self.on:
            self.on = on
            self.region.visible = on
            self._run = 0  # The next update says where the run is.

    def update(self, now: float, status: Status, run: RunLog) -> None:
        """Say what happened since the last update (``now``: wall seconds), and the step at most every
        STEP_PERIOD seconds. Call only while on."""
        if not self._run:  # Descriptions just turned on: where the run is.
            said = self._state(status)
            self._follow(status, run)
        elif self._run != run.number:  # A new run, and what it did already (a point-footed robot falls at once).
            self._pushes, self._fall, self._error, self._watch = 0, None, None, None
            said = [self._t(TEXTS["reset"]).format(v_d=status.v_d), *self._events(status, run)]
        else:
            said = self._events(status, run)
        self._run = run.number
        if not said and status.steps > self._steps and now - self._said_at >= STEP_PERIOD:
            said = self._state(status)
        self._steps = status.steps
        if said:
            self._said_at = now
            self.region.content = REGION.format(text=escape(" ".join(said), quote=False))

    def _follow(self, status: Status, run: RunLog) -> None:
        """Take the run's state as said."""
        self._paused, self._pushes, self._fall, self._error = status.paused, len(run.pushes), status.fall, status.error

    def _state(self, status: Status) -> list[str]:
        """Where the run is: its fall or error, pause, or last step."""
        if status.error is not None:
            return [self._t(TEXTS["error"])]
        if status.fall is not None:
            return [_fell(status, self._t)]
        if status.paused:
            return [self._t(TEXTS["paused"]).format(steps=status.steps, time=status.time)]
        if status.last_step is None:
            return [self._t(TEXTS["standing"]).format(v_d=status.v_d)]
        mean, touchdown = status.last_step
        return [
            self._t(TEXTS["step"]).format(
                steps=status.steps, mean=mean, touchdown=touchdown, v_d=status.v_d, distance=status.distance
            )
        ]

    def _events(self, status: Status, run: RunLog) -> list[str]:
        """The sentences of what changed since the last update."""
        said: list[str] = []
        watch = self._watch
        for push in run.pushes[self._pushes :]:
            key = "push_forward" if push.impulse >= 0 else "push_back"
            said.append(self._t(TEXTS[key]).format(steps=push.at_step, dv=abs(push.delta_v)))
            before = [step.v_mean for step in run.steps if step.index <= push.at_step]
            watch = _Watch(push, before[-1] if before else None)
        if watch is not None and status.fall is None:
            recovered = _recovery(status, run, watch, self._t)
            said += recovered
            watch = None if recovered else watch
        if status.fall is not None and self._fall is None:
            said.append(_fell(status, self._t))
        if status.error is not None and self._error is None:
            said.append(self._t(TEXTS["error"]))
        if status.paused != self._paused and status.fall is None:
            said.append(
                self._t(TEXTS["paused" if status.paused else "playing"]).format(steps=status.steps, time=status.time)
            )
        self._follow(status, run)
        self._watch = None if status.fall is not None else watch
        return said


def _recovery(status: Status, run: RunLog, watch: _Watch, t: Translate) -> list[str]:
    """The recovery sentence once the steps after the push are back within RECOVERY_BAND of the speed before
    it (`biped.pushes.recovery`; a speed that never left the band: after SETTLED_RUN steps), or once WATCH_STEPS
    went by without it; else nothing yet."""
    after = [step for step in run.steps if step.index > watch.push.at_step]
    reference = status.v_d if watch.before is None else watch.before
    first, _ = recovery([step.v_mean for step in after], reference)
    band = 100 * RECOVERY_BAND
    if first is not None and (first > 0 or len(after) >= SETTLED_RUN):
        step = after[first]
        if watch.before is None:
            return [t(TEXTS["recovered_v_d"]).format(steps=step.index, speed=step.v_mean, band=band)]
        return [t(TEXTS["recovered"]).format(steps=step.index, speed=step.v_mean, band=band, before=watch.before)]
    if len(after) >= WATCH_STEPS:
        return [t(TEXTS["not_recovered"]).format(count=len(after), speed=after[-1].v_mean, band=band)]
    return []


def _fell(status: Status, t: Translate) -> str:
    assert status.fall is not None
    key = "fell_auto" if status.auto_reset else "fell"
    reason = biped_text(status.fall.reason, t)
    return t(TEXTS[key]).format(steps=status.fall.steps, time=status.fall.time, reason=reason)
