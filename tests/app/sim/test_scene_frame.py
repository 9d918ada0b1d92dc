"""The scene a worker composes: only what changed is sent, the rods are where the LIPM puts them, and a frame
crosses to the server unchanged."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

from app.sim.scene_frame import CAPTURE_HEIGHT, TRAIL_SAMPLE, SceneComposer, SceneFrame
from biped.engines import make_simulation
from biped.engines.core import SimulationCore
from biped.params import Params


def walked(seconds: float) -> tuple[SceneComposer, SimulationCore, list[SceneFrame | None]]:
    sim = make_simulation(Params(), max_ticks=0, max_steps=1)
    composer = SceneComposer(sim.body_sizes(), sim.terrain)
    frames = []
    while sim.time < seconds:
        for _ in range(7):
            before = sim.step_count
            sim.step()
            if sim.step_count != before:
                composer.landed(sim.telemetry.steps[-1])
        controller = sim.controller
        frames.append(composer.compose(sim.time, sim.poses(), sim.overlay(), controller.plan_, controller.lipm_path))
    return composer, sim, frames


def test_the_same_instant_twice_sends_nothing_the_second_time() -> None:
    composer, sim, _ = walked(1.0)
    asked: list[int] = []

    def predicted() -> list[tuple[float, float]]:
        asked.append(1)
        return sim.controller.lipm_path()

    again = composer.compose(sim.time, sim.poses(), sim.overlay(), sim.controller.plan_, predicted)
    assert again == SceneFrame(sim.overlay().hip[0])  # Every node unchanged.
    assert asked == []  # The same step's plan: its LIPM path is the one worked out already.


def test_the_rods_run_from_the_pivot_to_the_hip_and_stand_on_the_capture_point() -> None:
    _, sim, frames = walked(2.0)
    bodies = next(f.bodies for f in reversed(frames) if f is not None and f.bodies is not None)
    scales = next(f.scales for f in reversed(frames) if f is not None and f.scales is not None)
    overlay = sim.overlay()
    (px, pz), (hx, hz) = overlay.pivot, overlay.hip
    (positions, wxyzs), names = bodies, len(sim.body_sizes())
    assert positions.shape == (names + 2, 3) and wxyzs.shape == (names + 2, 4)
    w, y = wxyzs[names, 0], wxyzs[names, 2]
    axis = (2 * w * y, 1 - 2 * y**2)  # Where the leg rod's long axis points, in (x, z).
    along = np.array((hx - px, hz - pz)) / math.hypot(hx - px, hz - pz)
    assert np.dot(axis, along) == pytest.approx(1.0, abs=1e-3)
    assert positions[names, [0, 2]] == pytest.approx(((px + hx) / 2, (pz + hz) / 2), abs=2e-3)
    assert scales[names, 2] == pytest.approx(math.hypot(hx - px, hz - pz), abs=6e-3)
    ground = sim.terrain.height(overlay.capture_point)
    assert positions[names + 1, [0, 2]] == pytest.approx((overlay.capture_point, ground + CAPTURE_HEIGHT / 2), abs=2e-3)


def test_the_trail_is_sampled_every_trail_sample_of_simulated_time() -> None:
    _, sim, frames = walked(2.0)
    trails = sum(f is not None and f.trail is not None for f in frames)
    assert trails == pytest.approx(sim.time / TRAIL_SAMPLE, abs=1.5)


def test_a_frame_comes_back_equal_from_a_pickle() -> None:
    _, _, frames = walked(1.0)
    for frame in frames:
        assert pickle.loads(pickle.dumps(frame)) == frame
    assert any(f is not None and f.steps is not None for f in frames)
