"""The physics engines a simulation can run on, and the one place that picks between them.

pymunk is the default, the app's too; Box2D, the thesis's, is the optional
`box2d` extra, imported only when asked for.
"""

from __future__ import annotations

from .params import Params
from .sim_core import SimulationCore

BOX2D_MISSING = "the box2d engine needs the extra: pip install -e '.[box2d]'"


class EngineMissingError(RuntimeError):
    """An engine whose optional package is not installed; the message says how to install it."""


def simulation_class(engine: str) -> type[SimulationCore]:
    """The Simulation class of `engine` ("pymunk" or "box2d"); raises EngineMissingError without its extra."""
    if engine == "box2d":
        try:
            from .simulation_box2d import Simulation as Box2DSimulation
        except ModuleNotFoundError as error:
            if error.name != "Box2D":
                raise
            raise EngineMissingError(BOX2D_MISSING) from None
        return Box2DSimulation
    from .simulation import Simulation

    return Simulation


def make_simulation(
    params: Params, seed: int = 0, max_ticks: int | None = None, max_steps: int | None = None
) -> SimulationCore:
    """A simulation of `params` on the engine `params.sim.engine` names."""
    return simulation_class(params.sim.engine)(params, seed, max_ticks, max_steps)
