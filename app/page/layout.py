"""Projector mode (large fonts, thick chart lines, high contrast) and the layout of phones and tablets.

On a narrow view viser 1.1 shows only the main control panel, as a sheet at the
bottom that folds away, and none of the side panels. A tab's camera message carries
the size of its view: a narrow or portrait one gets a velocity chart at the top of
that sheet and a camera that frames the robot in the screen's upper part.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import viser

from app.page.language import N_
from app.page.plots import LivePlots
from app.page.scene import CAMERA_OFFSET, side_view
from app.viser_internals import accept_values_only

PROJECTOR_CSS = (
    "<style>html{font-size:135%}"
    ".mantine-Text-root,.mantine-InputWrapper-label,.mantine-Button-label{font-weight:600}"
    "body{color:#000}</style>"
)
"""What projector mode adds to the page: Mantine sizes everything in rem, so the root font size scales it all."""
LINE_WIDTH, PROJECTOR_LINE_WIDTH = 2.0, 5.0
"""Chart line widths (px): normal and projector."""
BRAND, PROJECTOR_BRAND = (30, 80, 150), (0, 40, 120)
"""The page's brand colour (RGB): normal and projector. viser makes a palette of it whose buttons and links
use a lighter shade: these give white on a button, and a link or outline button on white, at least 4.5:1
(docs/accessibility.md)."""
PAGE_CSS = "<style>html:root[data-mantine-color-scheme=light]{--mantine-color-dimmed:#5c636a}</style>"
"""Every page's labels (Mantine's "dimmed" text) at 6:1 on white instead of 3.3:1."""
PHONE_WIDTH = 900
"""Views narrower than this (CSS px) get the phone and tablet layout."""
PHONE_CHART_HEIGHT = 170
"""Height (px) of the velocity chart at the top of a phone's control panel."""
SMALL_LOOK, SMALL_DISTANCE = np.array([0.3, 0.0, -0.9]), 1.3
"""Where a phone's camera looks, relative to the robot (low, so the robot stands above the control sheet),
and how much farther than the default camera it stands."""


def set_up_page(server: viser.ViserServer) -> None:
    """A page's theme and its camera's first view (a class page or the teacher's); its shared panel takes
    only values from browsers (`accept_values_only`)."""
    accept_values_only(server.gui)
    set_theme(server.gui, projector=False)
    server.gui.add_html(PAGE_CSS)
    side_view(server.initial_camera)


def set_theme(gui: viser.GuiApi, projector: bool) -> None:
    """The panel's theme: wide controls, no share button, no viser logo (its image has no alt text), the brand
    colour (darker in projector mode)."""
    brand = PROJECTOR_BRAND if projector else BRAND
    gui.configure_theme(
        show_share_button=False, show_logo=False, control_width="large", brand_color=brand, dark_mode=False
    )


class Layout:
    """Projector mode and the small-screen layout of one page (a tab, or the teacher's page)."""

    def __init__(
        self,
        gui: viser.GuiApi,
        plots: LivePlots,
        side: viser.PanelHandle,
        call_soon: Callable[[Callable[[], None]], None],
        camera: viser.CameraHandle | None = None,
        first: float = 0.0,
    ) -> None:
        """``call_soon``: runs its argument in the loop thread, which owns the plots. ``first``: the order of
        the main panel's first element (the phone's chart goes above it)."""
        self._gui, self._plots, self._side = gui, plots, side
        self._css = gui.add_html("")
        self._chart = plots.velocity_view(gui, PHONE_CHART_HEIGHT, first - 1.0)
        self._chart.visible = False
        self.small: bool | None = None
        self._call_soon = call_soon
        if camera is not None:
            camera.on_update(lambda camera: call_soon(lambda: self._fit(camera)))

    def add_toggles(self, projector: bool) -> None:
        """A projector checkbox where the GUI context is now."""
        box = self._gui.add_checkbox(
            N_("Projector mode"), projector, hint=N_("Large fonts, thick chart lines, high contrast.")
        )
        box.on_update(lambda event: self._call_soon(lambda: self.set_projector(bool(event.target.value))))
        if projector:
            self.set_projector(True)

    def set_projector(self, on: bool) -> None:
        """Projector mode on or off (in the loop thread, or before the page's session runs)."""
        self._css.content = PROJECTOR_CSS if on else ""
        set_theme(self._gui, on)
        self._plots.set_line_width(PROJECTOR_LINE_WIDTH if on else LINE_WIDTH)

    def _fit(self, camera: viser.CameraHandle) -> None:
        width, height = camera.image_width, camera.image_height
        small = 0 < width < PHONE_WIDTH or 0 < width < height
        if not width or small == self.small:
            return
        self.small = small
        self._chart.visible = small
        self._plots.touch()  # The shown view gets the samples at the next refresh.
        if small:
            camera.position = SMALL_LOOK + SMALL_DISTANCE * CAMERA_OFFSET
            camera.look_at = SMALL_LOOK
        else:
            side_view(camera)
