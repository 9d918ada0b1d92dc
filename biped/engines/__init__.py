"""The physics engines a simulation can run on, side by side, and the one place that picks between them.

`core` is what every engine shares (`SimulationCore`, `Fall`, `Overlay`); `pymunk` is the
default engine, the app's too; `box2d`, the thesis's, is the optional `box2d` extra,
imported only when asked for. Only those two modules import a physics engine.
"""

from __future__ import annotations

from ..params import Params
from .core import SimulationCore

BOX2D_MISSING = "the box2d engine needs the extra: pip install -e '.[box2d]'"


class EngineMissingError(RuntimeError):
    """An engine whose optional package is not installed; the message says how to install it."""


def simulation_class(engine: str) -> type[SimulationCore]:
    """The Simulation class of `engine` ("pymunk" or "box2d"); raises EngineMissingError without its extra."""
    if engine == "box2d":
        try:
            from .box2d import Simulation as Box2DSimulation
        except ModuleNotFoundError as error:
            if error.name != "Box2D":
                raise
            raise EngineMissingError(BOX2D_MISSING) from None
        return Box2DSimulation
    from .pymunk import Simulation

    return Simulation


def make_simulation(
    params: Params, seed: int = 0, max_ticks: int | None = None, max_steps: int | None = None
) -> SimulationCore:
    """A simulation of `params` on the engine `params.sim.engine` names."""
    return simulation_class(params.sim.engine)(params, seed, max_ticks, max_steps)
