"""BipedLab-v0's human render mode: a viser page that shows the running episode.

`biped.gym` imports this module only when an env renders for a person, so the
library itself loads no web code. The page draws the robot with the lab's own scene
(`scene.RobotScene`); the LIPM overlay is what a policy's episode has of it: the
hip over the feet in contact and the capture point of the CoM, since no plan exists.
"""

from __future__ import annotations

import os
import sys
import webbrowser

import viser

from app.page.layout import set_up_page
from app.page.scene import RobotScene, side_view
from app.sim.scene_frame import SceneComposer
from biped.engines.core import Overlay, SimulationCore
from biped.lipm import capture_point, time_constant

FIRST_PORT = 8090  # the page's first port to try; viser moves on to the next free one


class EpisodeView:
    """A viser page on 127.0.0.1 drawing one simulation each time `draw` is called."""

    def __init__(self, port: int = FIRST_PORT, open_browser: bool | None = None) -> None:
        """`open_browser` None: open the page where there is a desktop to open it on."""
        self.server = viser.ViserServer(host="127.0.0.1", port=port, label="BipedLab-v0", verbose=False)
        set_up_page(self.server)
        self.server.on_client_connect(lambda client: side_view(client.camera))
        self._status = self.server.gui.add_markdown("Waiting for the episode…")
        self._scene: RobotScene | None = None
        self._composer: SceneComposer | None = None
        self._terrain: object = None
        print(f"BipedLab-v0 episode: {self.url}", flush=True)
        desktop = sys.platform in ("darwin", "win32") or os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
        if open_browser or (open_browser is None and desktop):
            webbrowser.open(self.url)

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.server.get_port()}"

    def draw(self, sim: SimulationCore) -> None:
        """Show the simulation's current state."""
        if self._scene is None or self._composer is None or self._terrain is not sim.terrain:
            if self._scene is None:
                self._scene = RobotScene(self.server.scene, sim.terrain)
            else:
                self._scene.set_terrain(sim.terrain)
            self._terrain = sim.terrain
            self._scene.build(sim.body_sizes())
            self._composer = SceneComposer(sim.body_sizes(), sim.terrain)
        frame = self._composer.compose(sim.time, sim.poses(), policy_overlay(sim), None, list)
        with self.server.atomic():
            if frame is not None:
                self._scene.take(frame)
                self._scene.draw(follow=True)
            fall = f", fell: {sim.fall.reason}" if sim.fall is not None else ""
            self._status.content = f"**BipedLab-v0** t = {sim.time:.2f} s, {sim.climb():+.2f} m climbed{fall}"

    def close(self) -> None:
        self.server.stop()


def policy_overlay(sim: SimulationCore) -> Overlay:
    """The LIPM picture of an episode under a policy: the pivot between the feet in contact, the CoM's capture point."""
    obs = sim.observation()
    hip, (vx, _) = obs.hip, obs.hip_velocity
    on = [ankle for ankle, contact in zip(obs.ankles, obs.contacts) if contact]
    ground = sim.terrain.height
    pivot = (sum(x for x, _ in on) / len(on), sum(z for _, z in on) / len(on)) if on else (hip[0], ground(hip[0]))
    x_cp = capture_point(hip[0], vx, time_constant(sim.params.gait.h_c, sim.params.robot.g))
    z_line = ground(hip[0]) + sim.params.gait.h_c
    return Overlay(
        stance="left",
        stance_foot=pivot,
        pivot=pivot,
        hip=hip,
        target_foot=(x_cp, ground(x_cp)),
        swing_path=[pivot],
        capture_point=x_cp,
        constraint_line=((hip[0] - 0.3, z_line), (hip[0] + 0.3, z_line)),
    )
