"""Live strip charts (viser's uPlot element): CoM velocity and joint/torso angles."""

from __future__ import annotations

import math

import numpy as np
import viser
import viser.uplot

from app.page.language import N_
from app.sim.host import on_grid
from app.viser_internals import set_chart_data
from biped.telemetry import Tick

WINDOW_SECONDS = 10.0
SAMPLE_SECONDS = 0.05
"""Simulated time between plotted samples (20 per second)."""
REFRESH_SECONDS = 0.25
"""Wall time between chart updates sent to the browser (4 Hz): each resends the whole window."""
QUANTUM = 2.0**-10
"""Values are sent rounded to this (about 1e-3, below a pixel of the charts): the trailing zero
bits of the rounded numbers let the compression shrink a chart update several times over."""

VELOCITY_SERIES = (
    (N_("v_d (desired)"), "#d62728", (6.0, 4.0)),
    (N_("v_ref (LIPM reference)"), "#7f7f7f", (2.0, 3.0)),
    (N_("v actual (CoM)"), "#1f77b4", None),
)
ANGLE_SERIES = (
    (N_("torso pitch"), "#444444", None),
    (N_("left hip desired"), "#ff7f0e", (6.0, 4.0)),
    (N_("left hip actual"), "#ff7f0e", None),
    (N_("left knee desired"), "#2ca02c", (6.0, 4.0)),
    (N_("left knee actual"), "#2ca02c", None),
)


def _series(specs: tuple[tuple[str, str, tuple[float, float] | None], ...]) -> tuple[viser.uplot.Series, ...]:
    out: list[viser.uplot.Series] = [viser.uplot.Series(label="t [s]")]
    for label, color, dash in specs:
        series = viser.uplot.Series(label=label, stroke=color, width=2.0)
        if dash is not None:
            series["dash"] = dash
        out.append(series)
    return tuple(out)


class Strip:
    """A ring buffer of samples behind one uPlot chart.

    The chart is never sent empty data: viser 1.1's chart keeps its x range relative
    to the data's span, and an empty chart's span of -inf leaves it blank for good. So
    the chart starts with one blank point, and a cleared chart keeps its old data
    until the new run's first sample replaces it.
    """

    def __init__(self, gui: viser.GuiApi, title: str, unit: str, specs: tuple, height: int) -> None:
        size = int(WINDOW_SECONDS / SAMPLE_SECONDS)
        self._data = np.full((len(specs) + 1, size), np.nan)
        self._next = 0  # the column the next sample goes in
        self._count = 0
        self._dirty = False
        self._title, self._unit, self._specs = title, unit, specs
        self._handles: list[viser.GuiUplotHandle] = []
        self.view(gui, height)

    def samples(self) -> np.ndarray:
        """The window's samples, a row per series (time first), oldest first."""
        size, data = self._data.shape[1], self._data
        return np.concatenate((data[:, self._next :], data[:, : self._next]), axis=1)[:, size - self._count :]

    def _shown(self) -> np.ndarray:
        """The window's samples, rounded for compression; one blank point at t = 0 while there are none."""
        if not self._count:
            return np.vstack((np.zeros(1), np.full((len(self._specs), 1), np.nan)))
        return np.round(self.samples() / QUANTUM) * QUANTUM

    def view(self, gui: viser.GuiApi, height: int, order: float | None = None) -> viser.GuiUplotHandle:
        """Another chart of the same samples where ``gui`` adds elements now (the first is made by the constructor)."""
        handle = gui.add_uplot(
            data=tuple(self._shown()),
            series=_series(self._specs),
            title=self._title,
            scales={"x": viser.uplot.Scale(time=False, auto=True)},
            axes=(viser.uplot.Axis(label=N_("simulated time [s]")), viser.uplot.Axis(label=self._unit)),
            legend=viser.uplot.Legend(show=True, live=False),
            height=height,
            aspect=1.6,
            order=order,
        )
        self._handles.append(handle)
        return handle

    def add(self, row: tuple[float, ...]) -> None:
        size = self._data.shape[1]
        self._data[:, self._next] = row
        self._next = (self._next + 1) % size
        self._count = min(self._count + 1, size)
        self._dirty = True

    def clear(self) -> None:
        self._data[:] = np.nan
        self._next = self._count = 0

    def touch(self) -> None:
        self._dirty = True

    def set_line_width(self, width: float) -> None:
        for handle in self._handles:
            handle.series = tuple({**s, "width": width} if i else s for i, s in enumerate(handle.series))

    def flush(self) -> None:
        if self._dirty and self._count:
            self._dirty = False
            data = self._shown()
            for handle in self._handles:
                if handle.visible:  # A hidden view (a phone's chart on a laptop) costs nothing.
                    set_chart_data(handle, data)


class LivePlots:
    """Samples ticks by simulated time and refreshes the charts at 4 Hz of wall time."""

    def __init__(self, gui: viser.GuiApi) -> None:
        self.caption = gui.add_markdown("")
        """What v_d means under the running strategy (set by the session)."""
        self._velocity = Strip(gui, N_("CoM velocity"), "m/s", VELOCITY_SERIES, 220)
        self._angles = Strip(gui, N_("Angles"), "rad", ANGLE_SERIES, 220)
        self._next_refresh = -math.inf

    def sample(self, tick: Tick, dt: float) -> None:
        """Keep this tick (``dt`` after the one before) if it is on the sampling grid."""
        if not on_grid(tick.t, dt, SAMPLE_SECONDS):
            return
        self._velocity.add((tick.t, tick.v_d, tick.v_ref, tick.vx_com))
        q_des, q = tick.q_des, tick.q
        self._angles.add((tick.t, tick.torso_pitch, q_des[0], q[0], q_des[1], q[1]))

    def clear(self) -> None:
        self._velocity.clear()
        self._angles.clear()

    def touch(self) -> None:
        """Send both charts' samples at the next refresh (a view was just shown)."""
        self._velocity.touch()
        self._angles.touch()

    def velocity_view(self, gui: viser.GuiApi, height: int, order: float) -> viser.GuiUplotHandle:
        """A second CoM velocity chart (for a phone's main panel, where the side panel does not show)."""
        return self._velocity.view(gui, height, order)

    def set_line_width(self, width: float) -> None:
        """Line width of both charts in pixels (thick for a projector)."""
        self._velocity.set_line_width(width)
        self._angles.set_line_width(width)

    def refresh(self, now: float) -> None:
        if now >= self._next_refresh:
            self._next_refresh = now + REFRESH_SECONDS
            self._velocity.flush()
            self._angles.flush()
