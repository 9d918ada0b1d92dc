"""The simulations of every session, stepped by command batches: in the server's worker process, or in-process.

The loop sends one batch a frame (session key -> commands, in the order the browser
asked for them) and gets one :class:`Frame` per session back. Everything that crosses
is a small picklable value, so the host can live in another process
(:mod:`app.sim.worker`); it imports ``biped`` only, never viser.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from app.sim.scene_frame import SceneComposer, SceneFrame
from biped.engines import make_simulation, simulation_class
from biped.engines.core import Fall, SimulationCore
from biped.params import Params
from biped.pickling import pickled_by_fields
from biped.telemetry import StepRecord, Tick


@dataclass(frozen=True, slots=True)
class Reset:
    """Start the run again with ``params`` (a new simulation if the session had none)."""

    params: Params


@dataclass(frozen=True, slots=True)
class SetParams:
    """Use ``params`` from the next control tick on (what waits for a step or Reset waits)."""

    params: Params


@dataclass(frozen=True, slots=True)
class Push:
    """An impulse on the torso (N s; negative pushes backwards)."""

    impulse: float


@dataclass(frozen=True, slots=True)
class Run:
    """Advance ``ticks`` control ticks (fewer if the robot falls).

    ``sample`` > 0: the frame carries only the ticks on that grid of simulated time
    (what the charts plot) and the last one; 0: every tick (a recording needs them all).
    """

    ticks: int
    sample: float = 0.0  # s of simulated time between the ticks sent back


@dataclass(frozen=True, slots=True)
class Close:
    """The session is gone: free its simulation."""


Command = Reset | SetParams | Push | Run | Close
Batch = dict[int, tuple[Command, ...]]


@pickled_by_fields
@dataclass(frozen=True, slots=True)
class View:
    """What the scene draws of a simulation now."""

    poses: dict[str, tuple[float, float, float]]  # body name -> (x m, z m, pitch rad)
    stance_x: float  # m, world x of the stance ankle
    scene: SceneFrame | None  # what the 3D view sends of this instant (None: nothing drawable)


@pickled_by_fields
@dataclass(frozen=True, slots=True)
class Frame:
    """A session's simulation after one batch."""

    time: float  # s, simulated
    step_count: int
    start_x: float  # m, CoM x at the start of the run
    fall: Fall | None
    ticks: tuple[Tick, ...]  # the ticks this batch ran that were asked for (see Run.sample), in order
    steps: tuple[StepRecord, ...]  # the steps completed during them
    restarted: bool  # the batch held a Reset
    params: Params | None = None  # the parameters in use, when the batch changed them
    view: View | None = None  # None when the simulation did not move
    last: Tick | None = None  # the last tick this batch ran


@dataclass(frozen=True, slots=True)
class Failure:
    """The session's simulation raised; it stays stopped until a Reset."""

    error: str


Result = Frame | Failure


NO_SIMULATION = Failure("this session has no simulation: press Reset")


class SimHost:
    """Owns one simulation per session key, on the engine its parameters name, and applies command batches to them.

    A session that failed has no simulation (it is dropped with the failure), so
    a missing simulation alone says the session must be Reset.
    """

    def __init__(self) -> None:
        self._sims: dict[int, SimulationCore] = {}
        self._scenes: dict[int, SceneComposer] = {}
        self._failures: dict[int, Failure] = {}

    def __len__(self) -> int:
        return len(self._sims)

    def handle(self, batch: Batch) -> dict[int, Result]:
        """Apply every session's commands in order; one session's exception fails that session only."""
        results: dict[int, Result] = {}
        for key, commands in batch.items():
            try:
                result = self._apply(key, commands)
            except Exception as error:  # Its simulation is dropped; Reset builds a new one.
                self._sims.pop(key, None)
                self._scenes.pop(key, None)
                result = self._failures[key] = Failure(f"{type(error).__name__}: {error}")
            if result is not None:
                results[key] = result
        return results

    def simulation(self, key: int) -> SimulationCore | None:
        """The session's simulation (for tests in the same process)."""
        return self._sims.get(key)

    def _stopped(self, key: int) -> Failure:
        """Why a session has no simulation: the failure that dropped it, or none was ever started."""
        return self._failures.get(key, NO_SIMULATION)

    def _apply(self, key: int, commands: tuple[Command, ...]) -> Result | None:
        ticks: list[Tick] = []
        steps: list[StepRecord] = []
        last: Tick | None = None
        restarted = changed = False
        for command in commands:
            if isinstance(command, Close):
                self._sims.pop(key, None)
                self._scenes.pop(key, None)
                self._failures.pop(key, None)
                return None
            if isinstance(command, Reset):
                self._failures.pop(key, None)
                sim = self._sims.get(key)
                if sim is None or type(sim) is not simulation_class(command.params.sim.engine):
                    self._sims[key] = make_simulation(command.params, max_ticks=0, max_steps=1)
                else:
                    sim.reset(command.params)
                sim = self._sims[key]
                self._scenes[key] = SceneComposer(sim.body_sizes(), sim.terrain)
                ticks.clear()
                steps.clear()
                last = None
                restarted = changed = True
            elif (sim := self._sims.get(key)) is None:
                return self._stopped(key)
            elif isinstance(command, SetParams):
                sim.set_params(command.params)
                changed = True
            elif isinstance(command, Push):
                sim.push(command.impulse)
            elif isinstance(command, Run):
                last = _run(sim, command, ticks, steps) or last
        sim = self._sims.get(key)
        if sim is None:
            return self._stopped(key)
        moved = restarted or last is not None
        scene = self._scenes[key]
        for step in steps:
            scene.landed(step)
        return Frame(
            time=sim.time,
            step_count=sim.step_count,
            start_x=sim.start_x,
            fall=sim.fall,
            ticks=tuple(ticks),
            steps=tuple(steps),
            restarted=restarted,
            params=sim.params if changed else None,
            view=_view(sim, scene) if moved else None,
            last=last,
        )


def on_grid(t: float, dt: float, period: float) -> bool:
    """Whether the tick at ``t`` (``dt`` after the one before) is the first of a new ``period`` of time."""
    return math.floor(t / period + 1e-6) != math.floor((t - dt) / period + 1e-6)


def _run(sim: SimulationCore, run: Run, ticks: list[Tick], steps: list[StepRecord]) -> Tick | None:
    """Run the ticks, keep those asked for; the last one run (None if none)."""
    last, dt = None, sim.params.sim.control_dt
    for _ in range(run.ticks):
        if sim.fall is not None:
            break
        before = sim.step_count
        last = sim.step()
        if run.sample <= 0.0 or on_grid(last.t, dt, run.sample):
            ticks.append(last)
        if sim.step_count != before:
            steps.append(sim.telemetry.steps[-1])
    return last


def _view(sim: SimulationCore, scene: SceneComposer) -> View:
    poses, controller = sim.poses(), sim.controller
    drawn = scene.compose(sim.time, poses, sim.overlay(), controller.plan_, controller.lipm_path)
    return View(poses, controller.plan_.stance_x, drawn)
