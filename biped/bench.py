"""Speed benchmark: physics alone against the full stack (physics, servo and controller)."""

from __future__ import annotations

import statistics
import time
from typing import Any

from . import servo_kernel
from .engines import make_simulation
from .engines.core import SimulationCore
from .engines.pymunk import Simulation
from .params import Params


def _simulation(params: Params, compiled: bool = False) -> SimulationCore:
    """A simulation on `params`'s engine; on pymunk, with or without the compiled servo."""
    return Simulation(params, compiled=compiled) if params.sim.engine == "pymunk" else make_simulation(params)


def _time_walk(params: Params, ticks: int, compiled: bool) -> tuple[SimulationCore, float]:
    """A walk of `ticks` control ticks and the wall-clock seconds it took."""
    sim = _simulation(params, compiled)
    started = time.perf_counter()
    for _ in range(ticks):
        sim.step()
    return sim, time.perf_counter() - started


def _time_idle(params: Params, n_physics: int) -> float:
    """Wall-clock seconds of `n_physics` physics steps with the motors off."""
    idle = _simulation(params)
    started = time.perf_counter()
    idle.idle_physics(n_physics)
    return time.perf_counter() - started


def bench(params: Params, seconds: float = 20.0, rounds: int = 5) -> dict[str, Any]:
    """Time `seconds` of simulated walking against the same number of physics steps with motors off.

    The full stack runs with the compiled servo when numba is there (compiled, or loaded
    from numba's cache, before the clock starts, as the app's workers do when they start)
    and with the Python servo. The three are timed in turn, `rounds` times, and each
    figure is the median of its rounds, so a load that comes and goes on the machine
    weighs on all three alike. Physics-only stepping starts from the same standing
    pose; with its motors off the robot folds onto the ground and rests there, so
    its contacts differ from walking: a floor for what pymunk alone costs, not an
    exact split.
    """
    servo_kernel.compile_now()
    ticks = round(seconds / params.sim.control_dt)
    n_physics = ticks * params.sim.substeps
    compiled = servo_kernel.AVAILABLE and params.sim.motor == "torque" and params.sim.engine == "pymunk"
    full, python_full, physics = [], [], []
    for _ in range(rounds):
        sim, seconds_taken = _time_walk(params, ticks, compiled)
        full.append(seconds_taken)
        python_full.append(_time_walk(params, ticks, False)[1] if compiled else seconds_taken)
        physics.append(_time_idle(params, n_physics))
    full_s, python_s, physics_s = (statistics.median(v) for v in (full, python_full, physics))
    return {
        "engine": params.sim.engine,
        "sim_time_s": sim.time,
        "physics_steps": n_physics,
        "dt_s": params.sim.dt,
        "control_dt_s": params.sim.control_dt,
        "rounds": rounds,
        "fell": sim.fall is not None,
        "walking_steps": sim.step_count,
        "compiled_servo": compiled,
        "real_time_factor": sim.time / full_s,
        "python_servo_real_time_factor": sim.time / python_s,
        "compiled_over_python_servo_ratio": python_s / full_s,
        "physics_only_real_time_factor": sim.time / physics_s,
        "full_over_physics_ratio": physics_s / full_s,
        "full_stack_us_per_physics_step": 1e6 * full_s / n_physics,
        "physics_only_steps_per_s": n_physics / physics_s,
    }
