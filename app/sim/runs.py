"""What a session's current run has done so far: its steps, pushes and fall, for the lesson checks and the class."""

from __future__ import annotations

import copy
from collections import deque
from dataclasses import dataclass

from app.sim.host import Frame
from biped.engines.core import Fall
from biped.params import Params
from biped.telemetry import StepRecord

STEPS_KEPT = 400
"""Steps of one run kept for the checks (the most recent)."""
SETTLE_STEPS = 3
"""Steps at the start of a run left out of its mean speeds (the start-up transient)."""


@dataclass(frozen=True)
class PushRecord:
    impulse: float  # N s, + forward
    mass: float  # kg, the robot's total mass
    at_step: int  # steps completed when the push was given

    @property
    def delta_v(self) -> float:
        """Velocity change of the push, J / m (m/s)."""
        return self.impulse / self.mass


class RunLog:
    """The run since the last Reset: parameters at its start, steps, pushes and fall."""

    def __init__(self, params: Params) -> None:
        self.number = 0
        """Counts the runs of the session: a new number at each Reset."""
        self.restart(params)

    def restart(self, params: Params) -> None:
        self.number += 1
        self.params = params
        self.steps: deque[StepRecord] = deque(maxlen=STEPS_KEPT)
        self.pushes: list[PushRecord] = []
        self.fall: Fall | None = None
        self.step_count = 0
        self.time = 0.0

    def add(self, frame: Frame) -> None:
        if frame.params is not None:
            self.params = frame.params
        self.steps.extend(frame.steps)
        self.step_count, self.time, self.fall = frame.step_count, frame.time, frame.fall

    def snapshot(self) -> RunLog:
        """The run as it is now, apart from this log (which goes on growing)."""
        run = copy.copy(self)
        run.steps, run.pushes = deque(self.steps, maxlen=STEPS_KEPT), list(self.pushes)
        return run

    def push(self, impulse: float, mass: float) -> None:
        self.pushes.append(PushRecord(impulse, mass, self.step_count))

    def settled(self, last: int | None = None) -> list[StepRecord]:
        """The steps after the start-up transient (only the ``last`` ones if given)."""
        steps = [step for step in self.steps if step.index > SETTLE_STEPS]
        return steps[-last:] if last else steps

    def mean_speed(self, last: int | None = None) -> float | None:
        """Mean CoM speed over settled steps (m/s), None before any."""
        steps = self.settled(last)
        return sum(step.v_mean for step in steps) / len(steps) if steps else None

    def touchdown_speed(self, last: int | None = None) -> float | None:
        """Mean hip speed at the leg exchanges of settled steps (m/s): what the thesis's law aims v_d at."""
        steps = self.settled(last)
        return sum(step.v_touchdown for step in steps) / len(steps) if steps else None
