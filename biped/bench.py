"""Speed benchmark: physics alone against the full stack (physics, servo and controller)."""

from __future__ import annotations

import time
from typing import Any

from .engines import make_simulation
from .params import Params


def bench(params: Params, seconds: float = 20.0) -> dict[str, Any]:
    """Time `seconds` of simulated walking, then the same number of physics steps with motors off.

    Physics-only stepping starts from the same standing pose; with its motors off
    the robot folds onto the ground and rests there, so its contacts differ from
    walking: a floor for what pymunk alone costs, not an exact split.
    """
    sim = make_simulation(params)
    ticks = round(seconds / params.sim.control_dt)
    started = time.perf_counter()
    for _ in range(ticks):
        sim.step()
    full = time.perf_counter() - started
    n_physics = ticks * params.sim.substeps
    idle = make_simulation(params)
    started = time.perf_counter()
    idle.idle_physics(n_physics)
    physics = time.perf_counter() - started
    return {
        "sim_time_s": sim.time,
        "physics_steps": n_physics,
        "dt_s": params.sim.dt,
        "control_dt_s": params.sim.control_dt,
        "fell": sim.fall is not None,
        "physics_only_steps_per_s": n_physics / physics,
        "full_stack_steps_per_s": n_physics / full,
        "full_over_physics_ratio": (n_physics / full) / (n_physics / physics),
        "physics_only_real_time_factor": sim.time / physics,
        "full_stack_real_time_factor": sim.time / full,
        "full_stack_us_per_physics_step": 1e6 * full / n_physics,
        "walking_steps": sim.step_count,
    }
