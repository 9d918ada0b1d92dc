"""The analysis tab: biped.analysis's per-step plotly figures, redrawn once a step while shown.

Plotly's JavaScript (several MB) goes to a browser only when its user ticks
"Show analysis figures", and the figures are built on the session's background
worker (shared with recordings), not the loop: a redraw is queued when a step has ended since the last one and
none is still being built, so a busy worker skips steps instead of piling up.
"""

from __future__ import annotations

import sys
import traceback
from collections.abc import Sequence
from concurrent.futures import Executor

import plotly.graph_objects as go
import viser

from app.page.biped_texts import translated_figure
from app.page.language import N_
from app.page.texts import Texts
from biped.analysis import analysis_figures
from biped.params import Params
from biped.telemetry import StepRecord

STEPS_SHOWN = 60
"""The figures show the last this many steps."""
INTRO = N_(
    "Once a step: the **speed** of each step against v_d, the **touchdown return map** (where each step "
    "starts, over the LIPM's orbital-energy contours; a steady gait returns to one point) and the "
    "**landing offset** the foot-placement law commanded against the one the foot really reached."
)
LAYOUT = {
    "margin": {"l": 45, "r": 10, "t": 60, "b": 40},
    "font": {"size": 10},
    "title": {"font": {"size": 12}},
    "legend": {"orientation": "h", "y": -0.2},
}
"""Fits the figures into the narrow side panel."""
CONFIG = {"displayModeBar": False}


def compact(figure: go.Figure) -> go.Figure:
    """The figure laid out for the side panel, its title broken after the first colon."""
    figure.update_layout(LAYOUT, title_text=(figure.layout.title.text or "").replace(": ", ":<br>", 1))
    return figure


class AnalysisPanel:
    """Builds the tab's contents into ``gui`` (inside the tab) and redraws its figures."""

    def __init__(self, gui: viser.GuiApi, jobs: Executor) -> None:
        self._gui = gui
        self._t = Texts.of(gui)
        self._jobs = jobs
        gui.add_markdown(INTRO)
        self.show = gui.add_checkbox(
            N_("Show analysis figures"),
            False,
            hint=N_("Loads plotly (about 4 MB) once; the figures then follow each step."),
        )
        self.show.on_update(lambda event: setattr(self, "wanted", event.target.value is True))
        self.wanted = False
        """Set by the checkbox's callback, read by the loop."""
        self._figures = gui.add_folder(N_("Figures"), visible=False)
        self._shown = False  # What the folder's visibility was last set to (reading a handle's prop costs more).
        self._handles: list[viser.GuiPlotlyHandle] = []
        self._drawn: object = ()
        self._busy = False
        self.updates = 0
        """Redraws done so far."""

    def update(self, steps: Sequence[StepRecord], params: Params) -> None:
        """From the loop, every frame: queue a redraw if shown and a step ended (or was reset) since the last."""
        if self._shown != self.wanted:
            self._figures.visible = self._shown = self.wanted
        latest = steps[-1] if steps else None
        if self.wanted and not self._busy and latest is not self._drawn:
            self._drawn, self._busy = latest, True
            self._jobs.submit(self._draw, list(steps)[-STEPS_SHOWN:], params)

    def _draw(self, steps: list[StepRecord], params: Params) -> None:
        """Build and send the figures (on the worker: it reads only its own snapshot)."""
        try:
            figures = [compact(translated_figure(figure, self._t)) for figure in analysis_figures(steps, params)]
            if not self._handles:
                with self._figures:
                    self._handles = [self._gui.add_plotly(f, aspect=1.1, config=CONFIG) for f in figures]
            else:
                for handle, figure in zip(self._handles, figures):
                    handle.figure = figure
            self.updates += 1
        except Exception as error:  # Say so on stderr and keep serving.
            traceback.print_exception(error, file=sys.stderr)
        finally:
            self._busy = False
