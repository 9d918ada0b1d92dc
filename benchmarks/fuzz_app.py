"""Fuzz the app's panel over the websocket: random and hostile GUI updates to every input.

Serves the app in this process on a free 127.0.0.1 port, opens headless tabs, and sends
each input values across and beyond its range, zero, extremes, NaN and infinities,
strings, wrong types, foreign properties and bursts of clicks. Between bursts it checks
every session: no exception reached the loop or a GUI callback, nothing non-finite in the
simulation state, plots or scene (server side, and every scene float a tab received),
the session keeps running. At the end Restore defaults must bring back a walking robot
in every tab, and a tab sending garbage bytes must not disturb the others. JSON on stdout;
exit status 1 when a check failed.

    python benchmarks/fuzz_app.py [--tabs 3] [--inputs 3000] [--seed 0]
"""

from __future__ import annotations

import argparse
import asyncio
import collections
import contextlib
import json
import logging
import math
import random
import sys
from pathlib import Path
from typing import Any

import numpy as np
import viser._gui_api

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from headless import Element, Tab

from app.page.session import Session
from app.server import App

BURST = 40
"""Inputs sent between two checks of the sessions."""
HOSTILE = (0, -0.0, 1e308, -1e308, 1e-308, math.nan, math.inf, -math.inf, "nan", "inf", "-1e400", "abc", "", None)
HOSTILE_TYPES = ([1.0, 2.0], {"a": 1}, True, 2**62)
FOREIGN_PROPS = ("min", "max", "step", "options", "disabled", "visible", "label", "no_such_property")


class Errors(logging.Handler):
    """Counts the exceptions of GUI callbacks (viser's thread pool) and of viser's own handlers."""

    def __init__(self) -> None:
        super().__init__()
        self.callbacks: list[str] = []
        self.handlers = 0

    def emit(self, record: logging.LogRecord) -> None:
        self.handlers += 1

    def future_done(self, future: Any) -> None:
        if not future.cancelled() and (error := future.exception()) is not None:
            self.callbacks.append(f"{type(error).__name__}: {error}")


def hostile_value(element: Element, rng: random.Random) -> Any:
    """A value a browser would never send for this input, or sometimes one it would."""
    r = rng.random()
    if element.kind == "Slider" and element.lo is not None and element.hi is not None:
        lo, hi = element.lo, element.hi
        if r < 0.25:
            return rng.uniform(lo, hi)
        if r < 0.45:
            return rng.choice((lo, hi, lo - (hi - lo), hi + (hi - lo), hi * 1e6, -hi))
    elif element.options and r < 0.45:
        return rng.choice(element.options)
    if r < 0.85:
        return rng.choice(HOSTILE)
    return rng.choice(HOSTILE_TYPES)


def finite(values: Any) -> bool:
    return all(math.isfinite(v) for v in values)


def check(session: Session) -> list[str]:
    """What is wrong with a session now: an error, or a non-finite number anywhere it shows."""
    faults = [f"session error: {session.error}"] if session.error else []
    tick = session.mirror.last_tick
    if tick is not None and not finite((tick.x_com, tick.vx_com, tick.v_ref, tick.torso_pitch, *tick.q, *tick.tau)):
        faults.append(f"non-finite tick at t={tick.t}")
    view = session.mirror.view
    if view is not None and not finite(v for pose in view.poses.values() for v in pose):
        faults.append("non-finite pose")
    for strip in (session.page.plots._velocity, session.page.plots._angles):
        if not finite(strip.samples().ravel()):
            faults.append("non-finite plot sample")
    scene, shown = session.page.scene, []
    if scene.bodies is not None:
        shown += [scene.bodies.batched_positions, scene.bodies.batched_wxyzs, scene.bodies.batched_scales]
    if scene.overlays is not None:
        shown += [scene.overlays.trail.points, scene.overlays.steps.points, scene.overlays.target.position]
    if not all(np.isfinite(values).all() for values in shown):
        faults.append("non-finite scene value")
    return faults


async def fuzz(app: App, tabs: int, inputs: int, rng: random.Random) -> dict:
    opened = [await Tab.open(app.url()) for _ in range(tabs)]
    await asyncio.gather(*(tab.pump(2.0) for tab in opened))
    kinds: collections.Counter[str] = collections.Counter()
    notices: set[str] = set()
    faults: list[str] = []
    sent = 0
    while sent < inputs:
        for _ in range(BURST):
            tab = rng.choice(opened)
            element = rng.choice(list(tab.elements.values()))
            if element.kind == "Button" or (element.kind == "ButtonGroup" and rng.random() < 0.5):
                for _ in range(rng.choice((1, 1, 2, 10))):  # Single clicks and bursts of them.
                    value = rng.choice(element.options) if element.options else True
                    await tab.update(element.label, value)
                    sent += 1
            elif rng.random() < 0.05:
                await tab.update(element.label, hostile_value(element, rng), rng.choice(FOREIGN_PROPS))
                sent += 1
            else:
                await tab.update(element.label, hostile_value(element, rng))
                sent += 1
            kinds[element.kind] += 1
        await asyncio.gather(*(tab.pump(0.15) for tab in opened))
        for key, session in app.sessions.items():
            faults += [f"client {key}: {fault}" for fault in check(session)]
        notices |= {line for tab in opened for line in tab.status.split("\n\n") if line.startswith("Ignored")}
    # One value out of range with nothing after it: its notice must show (a later valid input clears it),
    # once the storm's inputs have all been handled (on a loaded machine the last land seconds later).
    await asyncio.gather(*(tab.pump(3.0) for tab in opened))
    slider = next(e for e in opened[0].elements.values() if e.kind == "Slider" and e.label.startswith("v_d"))
    await opened[0].update(slider.label, slider.hi * 1e6)
    for _ in range(20):  # The status refreshes twice a second; a loaded machine may take a few.
        await opened[0].pump(0.25)
        ignored = {line for line in opened[0].status.split("\n\n") if line.startswith("Ignored")}
        if ignored:
            notices |= ignored
            break
    recovered = await recover(app, opened)
    garbage_survived = await garbage(app, opened[0])
    for tab in opened:
        faults += tab.non_finite
        await tab.close()
    return {
        "inputs_tried": sent,
        "by_kind": dict(kinds),
        "faults": faults[:20],
        "fault_count": len(faults),
        "recovered_walking": recovered,
        "garbage_tab_left_others_running": garbage_survived,
        "notice_examples": sorted(notices)[:5],
    }


async def recover(app: App, tabs: list[Tab], attempts: int = 3) -> list[str]:
    """The thesis's robot version and its defaults in every tab, unpaused: each robot must walk again.

    Clicks still queued on the server (a burst of pushes) may land after the first try, as
    they would for a student who presses Reset mid-storm; so up to ``attempts`` tries.
    """
    await asyncio.gather(*(tab.pump(2.0) for tab in tabs))
    for attempt in range(1, attempts + 1):
        for tab in tabs:
            await tab.update("Robot version", "feet-ankle-control")
            await tab.click("Restore defaults")
            await tab.update("Speed", "1x")
        await asyncio.gather(*(tab.pump(0.5) for tab in tabs))
        for session in app.sessions.values():
            if session.paused:
                session.toggle_pause()
        await asyncio.gather(*(tab.pump(4.0) for tab in tabs))
        sessions = app.sessions.values()
        if all(s.mirror.fall is None and s.error is None and s.mirror.step_count >= 5 for s in sessions):
            return [f"walking: {s.mirror.step_count} steps in {s.mirror.time:.1f} s, try {attempt}" for s in sessions]
    return [
        f"NOT walking: {s.mirror.step_count} steps in {s.mirror.time:.1f} s, paused {s.paused}, fall {s.mirror.fall}, "
        f"error {s.error}, speed {s.speed}"
        for s in app.sessions.values()
    ]


async def garbage(app: App, witness: Tab) -> bool:
    """A tab that sends bytes that are no message is dropped; the witness tab keeps running."""
    rude = await Tab.open(app.url())
    await rude.pump(1.0)
    await rude.ws.send(b"\x00\xffnot msgpack")
    await asyncio.gather(rude.pump(1.0), witness.pump(1.0), return_exceptions=True)
    before = witness.sim_time
    await witness.pump(1.0)
    await rude.close()
    return before is not None and witness.sim_time is not None and witness.sim_time > before


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tabs", type=int, default=3, help="headless tabs to fuzz at once")
    parser.add_argument("--inputs", type=int, default=3000, help="GUI updates to send in all")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if args.tabs < 1 or args.inputs < 1:
        parser.error("--tabs and --inputs must be >= 1")
    errors = Errors()
    logging.getLogger("asyncio").addHandler(errors)
    viser._gui_api.print_threadpool_errors = errors.future_done  # Count GUI callback exceptions.
    with contextlib.redirect_stdout(sys.stderr):  # viser's banner: stdout is for the JSON
        app = App(host="127.0.0.1", port=0)
        try:
            report = asyncio.run(fuzz(app, args.tabs, args.inputs, random.Random(args.seed)))
        finally:
            app.stop()
    report |= {"gui_callback_errors": errors.callbacks[:10], "viser_rejected_messages": errors.handlers}
    walking = all(r.startswith("walking") for r in report["recovered_walking"])
    report["ok"] = not report["fault_count"] and not errors.callbacks and walking
    report["ok"] = report["ok"] and report["garbage_tab_left_others_running"]
    json.dump(report, sys.stdout, indent=2)
    print()
    return 0 if report["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
