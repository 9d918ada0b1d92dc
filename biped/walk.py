"""Headless walks: run a simulation to a number of steps or seconds and summarise it."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

from .engines import make_simulation
from .engines.core import SimulationCore
from .params import Params
from .telemetry import SUMMARY_FROM_STEP, Telemetry, tracking


@dataclass(frozen=True)
class TimedPush:
    """A horizontal impulse on the torso (N s, + forward) at a simulated time (s)."""

    time: float
    impulse: float


@dataclass
class WalkResult:
    """What a headless walk produced: its summary and its telemetry."""

    summary: dict[str, Any]
    telemetry: Telemetry = field(repr=False)


def walk(
    params: Params,
    seed: int = 0,
    steps: int | None = None,
    seconds: float | None = None,
    pushes: tuple[TimedPush, ...] = (),
) -> WalkResult:
    """Walk until `steps` steps, `seconds` of simulated time or a fall, whichever comes first.

    With neither limit given, walks 200 steps.
    """
    if steps is None and seconds is None:
        steps = 200
    sim = make_simulation(params, seed)
    pending = sorted(pushes, key=lambda p: p.time)
    started = time.perf_counter()
    while sim.fall is None:
        if steps is not None and sim.step_count >= steps:
            break
        if seconds is not None and sim.time >= seconds - 1e-9:
            break
        while pending and pending[0].time <= sim.time + 1e-9:
            sim.push(pending.pop(0).impulse)
        sim.step()
    wall = time.perf_counter() - started
    return WalkResult(summarise(sim, params, seed, wall), sim.telemetry)


def summarise(sim: SimulationCore, params: Params, seed: int, wall_time: float) -> dict[str, Any]:
    """The run's figures: steps, fall, distance, mean velocity against v_d, speed of the run."""
    ticks, steps = list(sim.telemetry.ticks), list(sim.telemetry.steps)
    v_d = params.gait.v_d
    v_mean, error, touchdown = tracking(steps, ticks, v_d, SUMMARY_FROM_STEP)
    distance = ticks[-1].x_com - sim.start_x if ticks else 0.0
    return {
        "robot": params.variant,
        "engine": params.sim.engine,
        "steps": sim.step_count,
        "fell": sim.fall is not None,
        "fall_time_s": sim.fall.time if sim.fall else None,
        "fall_reason": sim.fall.reason if sim.fall else None,
        "sim_time_s": round(sim.time, 9),
        "distance_m": distance,
        "terrain": sim.terrain.spec,
        "climb_m": sim.climb(),
        "mean_velocity_mps": v_mean,
        "mean_velocity_from_step": SUMMARY_FROM_STEP,
        "v_d": v_d,
        "velocity_error_pct": error,
        "mean_touchdown_velocity_mps": touchdown,
        "seed": seed,
        "wall_time_s": wall_time,
        "real_time_factor": sim.time / wall_time if wall_time > 0 else None,
        "params": params.flat(),
    }


WALL_CLOCK_FIELDS = ("wall_time_s", "real_time_factor")
