"""The widgets and scene of one robot's page, built once: the panel, the side panel's tabs and the 3D view.

The session drives it from the loop thread: it draws each frame and shows the status. The
classroom reaches it only through the session (its `Pupil` methods).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Mapping
from concurrent.futures import Executor

import viser

from app.page.analysis import AnalysisPanel
from app.page.atlas import AtlasCommands, Atlases, AtlasPanel
from app.page.biped_texts import biped_text
from app.page.controls import Commands, Controls
from app.page.folders import Value
from app.page.help import add_help
from app.page.language import N_, language
from app.page.layout import Layout
from app.page.plots import LivePlots
from app.page.recording import Recording
from app.page.scene import RobotScene
from app.page.status import Status, status_text
from app.page.texts import Texts
from app.sim.mirror import SimMirror
from app.sim.runs import RunLog
from biped.analysis import v_d_meaning
from biped.params import Params
from biped.robot import total_mass

SIDE_WIDTH = 360
"""Width of the side panel (px)."""


class PageCommands(Commands, AtlasCommands):
    """What the page's widgets ask of their session."""


class RobotPage:
    """The panel (`Controls`), the side panel (live plots, analysis, atlas, help) and the robot's scene."""

    def __init__(
        self,
        gui: viser.GuiApi,
        scene: viser.SceneApi,
        commands: PageCommands,
        values: Mapping[str, Value],
        mirror: SimMirror,
        files: Executor,
        atlases: Atlases,
    ) -> None:
        """``values``: the panel's first values, those of ``mirror``'s run; ``files``: the analysis's worker;
        ``gui`` translates (`app.page.texts.TranslatedGui`), in the language of ``texts``."""
        self.texts = Texts.of(gui)
        self._own_language = False  # whether the student chose the language (a link, the dropdown)
        self.controls = Controls(gui, commands, values, mirror.params.variant)
        self.side = gui.add_panel()
        """The side panel: the classroom adds its tabs to it."""
        with self.side.add_tab(N_("Live plots"), icon=viser.Icon.CHART_LINE):
            self.plots = LivePlots(gui)
        with self.side.add_tab(N_("Analysis"), icon=viser.Icon.CHART_DOTS):
            self.analysis = AnalysisPanel(gui, files)
        with self.side.add_tab(N_("Atlas"), icon=viser.Icon.LAYOUT_GRID):
            self.atlas = AtlasPanel(gui, self.controls.inputs, commands, atlases)
        with self.side.add_tab(N_("How it works"), icon=viser.Icon.BOOK):
            add_help(gui)
        self.side.dock_left()
        self.side.set_width(SIDE_WIDTH)
        self.scene = RobotScene(scene, mirror.terrain)
        self.scene.build(mirror.body_sizes())
        self._status = ""
        self._drawn = -1.0
        self.dirty = True
        """True when the scene must be drawn at the next frame even if the run's time did not move."""

    def restart(self, mirror: SimMirror, impulse: float) -> None:
        """A new run: empty charts, the new ground and robot, nothing drawn until its first frame."""
        self.plots.clear()
        self.scene.set_terrain(mirror.terrain)
        self.scene.build(mirror.body_sizes())
        self.show_push(impulse, mirror.params)
        self.dirty = True

    def show_push(self, impulse: float, params: Params) -> None:
        """The push impulse and the velocity change it gives this robot."""
        self.controls.show_push(impulse, total_mass(params))

    def resend(self) -> None:
        """Send the whole scene again (a recording starts from it)."""
        self.scene.resend()
        self.dirty = True

    def draw(self, now: float, mirror: SimMirror, follow: bool, recording: Recording | None, broken: bool) -> None:
        """The scene of the last frame received (unless the run has not moved, or is ``broken`` by an error),
        the charts, analysis and atlas."""
        view = mirror.view
        if view is not None and not broken and (self.dirty or self._drawn != mirror.time):
            if view.scene is not None:
                if recording is not None:
                    recording.frame(mirror.time)
                self.scene.draw(follow)
            self._drawn, self.dirty = mirror.time, False
        self.plots.refresh(now)
        self.analysis.update(mirror.steps, mirror.params)
        self.atlas.update(mirror.params)

    def show_status(
        self, status: Status, params: Params, recorded: float | None, runs: RunLog, now: float | None
    ) -> None:
        """The status, the chart's caption, the seconds ``recorded`` (None: no recording) and, at wall time
        ``now`` (None: not now), the robot in words if the tab has that on."""
        t = self.texts
        text = status_text(status, t)
        if text != self._status:
            self._status = text
            self.controls.status.content = text
        meaning = biped_text(v_d_meaning(params), t)
        caption = t("Red dashes: v_d = {v_d:.2f} m/s; {meaning}.").format(v_d=params.gait.v_d, meaning=meaning)
        if caption != self.plots.caption.content:
            self.plots.caption.content = caption
        if recorded is not None:
            self.controls.show_recording(recorded)
        if now is not None and self.controls.describer.on:
            self.controls.describer.update(now, status, runs)

    def set_language(self, code: str, own: bool) -> None:
        """Show the page in the language ``code``: the student's own choice (a link, the dropdown), or
        (``own=False``) the class's, which a page whose student chose one keeps out of."""
        if own or not self._own_language:
            self._own_language = self._own_language or own
            self.texts.switch(language(code))
            self._status = ""  # said again at the next refresh

    def add_tab(self, title: str, icon: viser.Icon) -> contextlib.AbstractContextManager[object]:
        """A tab of the side panel, to build into."""
        return self.side.add_tab(title, icon=icon)

    def layout(
        self,
        gui: viser.GuiApi,
        call_soon: Callable[[Callable[[], None]], None],
        camera: viser.CameraHandle | None,
    ) -> Layout:
        """The page's layout toggles over this panel, built into ``gui``."""
        return Layout(gui, self.plots, self.side, call_soon, camera, self.controls.status.order)
