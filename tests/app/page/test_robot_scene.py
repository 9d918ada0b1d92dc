"""The robot's 3D scene (`app.page.scene.RobotScene`) fed by the worker's frames (`app.sim.scene_frame`)."""

from __future__ import annotations

import numpy as np
import viser

from app.page.scene import RobotScene
from app.sim.scene_frame import SceneComposer
from biped.engines import make_simulation
from biped.params import Params


def test_a_scene_sent_again_shows_the_robot_where_it_was(server: viser.ViserServer) -> None:
    sim = make_simulation(Params(), max_ticks=0, max_steps=1)
    for _ in range(200):  # Into the walk: the LIPM leg rod is no longer its first length.
        sim.step()
    scene, composer = RobotScene(server.scene, sim.terrain), SceneComposer(sim.body_sizes(), sim.terrain)
    scene.build(sim.body_sizes())
    frame = composer.compose(sim.time, sim.poses(), sim.overlay(), sim.controller.plan_, sim.controller.lipm_path)
    assert frame is not None
    scene.take(frame)
    scene.draw(follow=True)
    assert scene.bodies is not None
    positions, scales = np.array(scene.bodies.batched_positions), np.array(scene.bodies.batched_scales)
    scene.resend()  # A recording starts, the robot paused: no new frame comes.
    scene.draw(follow=True)
    assert np.array_equal(scene.bodies.batched_positions, positions)
    assert np.array_equal(scene.bodies.batched_scales, scales)
