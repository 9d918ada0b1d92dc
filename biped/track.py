"""Tracking and push benchmarks over the foot-placement strategies.

`track`: every strategy at each desired speed: steps walked, fall, and the mean
velocity error from step 20 (`sweep.FROM_STEP`) on. `push_recovery`: single pushes at
several phases of a step, forward and backward, at a given velocity change:
survival and the steps needed to be back within 5 % of v_d.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, TextIO

from .params import STRATEGIES, Params
from .robot import total_mass
from .simulation import Simulation
from .sweep import WalkTask, parallel_map, run_walk

TRACK_SPEEDS: tuple[float, ...] = (0.3, 0.45, 0.6, 0.75, 0.9, 1.0)  # m/s
RECOVERY_BAND = 0.05  # a step is on target when its mean speed is within 5 % of v_d
RECOVERY_RUN = 4  # ... and it counts as recovered once RECOVERY_RUN steps in a row are
PUSH_AFTER_STEPS = 30  # pushes land in the step after this many steady steps
PUSH_WATCH_STEPS = 15  # steps walked after the pushed one


def track(
    base: Params,
    strategies: tuple[str, ...] = STRATEGIES,
    speeds: tuple[float, ...] = TRACK_SPEEDS,
    steps: int = 200,
    jobs: int | None = None,
    progress: TextIO | None = None,
) -> list[dict[str, Any]]:
    """One row per (strategy, v_d): the `sweep.run_walk` figures of each walk, in that order."""
    tasks = [WalkTask(base, (("strategy", s), ("v_d", v)), steps) for s in strategies for v in speeds]
    return parallel_map(run_walk, tasks, jobs, progress)


@dataclass(frozen=True)
class PushTrial:
    """One push: a velocity change (m/s, + forward) of the whole robot at a phase (0..1) of a step."""

    base: Params
    dv: float
    phase: float


def push_trial(trial: PushTrial) -> dict[str, Any]:
    """Walk PUSH_AFTER_STEPS steps, push the torso with dv times the robot's mass, then watch.

    recovery_steps: steps from the pushed one (counted as 0) to the first of
    RECOVERY_RUN steps in a row whose mean speed is within RECOVERY_BAND of v_d;
    None if that never happens in PUSH_WATCH_STEPS steps.
    """
    params = trial.base
    impulse = trial.dv * total_mass(params)
    sim = Simulation(params)
    _walk_until(sim, lambda: sim.step_count >= PUSH_AFTER_STEPS)
    t_push = sim.time + trial.phase * params.gait.T_step - 1e-9
    _walk_until(sim, lambda: sim.time >= t_push)
    pushed = sim.step_count + 1
    sim.push(impulse)
    _walk_until(sim, lambda: sim.step_count >= pushed + PUSH_WATCH_STEPS)
    v_d = params.gait.v_d
    on = [abs(s.v_mean - v_d) <= RECOVERY_BAND * abs(v_d) for s in sim.telemetry.steps if s.index >= pushed]
    recovery = next((i for i in range(len(on) - RECOVERY_RUN + 1) if all(on[i : i + RECOVERY_RUN])), None)
    return {
        "dv_mps": trial.dv,
        "impulse_Ns": impulse,
        "phase": trial.phase,
        "fell": sim.fall is not None,
        "recovery_steps": None if sim.fall else recovery,
    }


def _walk_until(sim: Simulation, done: Any) -> None:
    limit = sim.time + 60.0  # s, against a gait that stalls
    while sim.fall is None and not done() and sim.time < limit:
        sim.step()


def push_recovery(
    base: Params,
    dvs: tuple[float, ...],
    phases: int = 10,
    jobs: int | None = None,
    progress: TextIO | None = None,
) -> list[dict[str, Any]]:
    """Push trials for each velocity change in `dvs` (sign = direction) at `phases` phases of a step."""
    trials = [PushTrial(base, dv, i / phases) for dv in dvs for i in range(phases)]
    return parallel_map(push_trial, trials, jobs, progress)


def push_summary(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per velocity change: survived every phase, and the worst and mean recovery (steps)."""
    out = []
    for dv in dict.fromkeys(r["dv_mps"] for r in rows):
        mine = [r for r in rows if r["dv_mps"] == dv]
        recoveries = [r["recovery_steps"] for r in mine]
        done = [r for r in recoveries if r is not None]
        out.append(
            {
                "dv_mps": dv,
                "impulse_Ns": mine[0]["impulse_Ns"],
                "phases": len(mine),
                "falls": sum(r["fell"] for r in mine),
                "worst_recovery_steps": None if len(done) < len(mine) else max(done),
                "mean_recovery_steps": sum(done) / len(done) if done else None,
            }
        )
    return out
