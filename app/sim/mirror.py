"""What a session knows of its simulation, which runs elsewhere: the state of the last frame received."""

from __future__ import annotations

from collections import deque

from app.sim.host import Frame, View
from biped.engines.core import Fall
from biped.params import Params
from biped.robot import body_sizes
from biped.telemetry import StepRecord, Tick
from biped.terrain import Terrain, terrain_profile


class SimMirror:
    """The last :class:`Frame` of one simulation, with the steps the panels show."""

    def __init__(self, params: Params, steps_kept: int) -> None:
        self.params = params
        """Parameters in use (those that wait for a step or Reset are not in them yet)."""
        self.time = 0.0
        self.step_count = 0
        self.start_x = 0.0
        self.fall: Fall | None = None
        self.last_tick: Tick | None = None
        self.view: View | None = None
        """What to draw; None until the run's first frame arrived."""
        self.steps: deque[StepRecord] = deque(maxlen=steps_kept)
        self._terrain: Terrain | None = None
        self._terrain_params = params.ground

    @property
    def terrain(self) -> Terrain:
        """The ground of the parameters in use (built again only when they change it)."""
        if self._terrain is None or self._terrain_params != self.params.ground:
            self._terrain, self._terrain_params = terrain_profile(self.params.ground), self.params.ground
        return self._terrain

    def climb(self) -> float:
        """Height climbed (m): the ground under the CoM now less the ground under it at the start."""
        tick = self.last_tick
        return 0.0 if tick is None else self.terrain.climb(self.start_x, tick.x_com)

    def body_sizes(self) -> dict[str, tuple[float, float]]:
        """Box size (along body x, along body z) of every body of the robot in use (m)."""
        return body_sizes(self.params)

    def update(self, frame: Frame) -> None:
        if frame.restarted:
            self.steps.clear()
            self.last_tick = None
        if frame.params is not None:
            self.params = frame.params
        self.time, self.step_count, self.start_x, self.fall = frame.time, frame.step_count, frame.start_x, frame.fall
        self.steps.extend(frame.steps)
        if frame.last is not None:
            self.last_tick = frame.last
        if frame.view is not None:
            self.view = frame.view
