"""Push trials: single pushes at several phases of a step, and the largest push survived.

`push_recovery`: pushes forward and backward at a given velocity change: survival, the
first step back within 5 % of v_d, and the step from which the speed stays within 5 %
(`push_trial`). `largest_push`: the largest velocity change survived at every phase, in one
direction.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, TextIO

from .engines import make_simulation
from .engines.core import SimulationCore
from .parallel import parallel_map
from .params import Params
from .robot import total_mass

RECOVERY_BAND = 0.05  # a step is on target when its mean speed is within 5 % of v_d
SETTLED_RUN = 4  # settled: on target from a step to the end of the watch, at least SETTLED_RUN steps
PUSH_AFTER_STEPS = 30  # pushes land in the step after this many steady steps
PUSH_WATCH_STEPS = 15  # steps walked after the pushed one


@dataclass(frozen=True)
class PushTrial:
    """One push: a velocity change (m/s, + forward) of the whole robot at a phase (0..1) of a step."""

    base: Params
    dv: float
    phase: float


def push_trial(trial: PushTrial) -> dict[str, Any]:
    """Walk PUSH_AFTER_STEPS steps, push the torso with dv times the robot's mass, then watch.

    Steps count from the pushed one (0) to PUSH_WATCH_STEPS after it, on each
    step's mean CoM speed. first_in_band_steps: the first step back within
    RECOVERY_BAND of v_d after the push took the speed out of it (0 if it never
    did). recovery_steps: the first step from which every watched step is within
    RECOVERY_BAND, at least SETTLED_RUN of them. Either is None if it does not
    happen or the robot falls.
    """
    params = trial.base
    impulse = trial.dv * total_mass(params)
    sim = make_simulation(params)
    _walk_until(sim, lambda: sim.step_count >= PUSH_AFTER_STEPS)
    t_push = sim.time + trial.phase * params.gait.T_step - 1e-9
    _walk_until(sim, lambda: sim.time >= t_push)
    pushed = sim.step_count + 1
    sim.push(impulse)
    _walk_until(sim, lambda: sim.step_count >= pushed + PUSH_WATCH_STEPS)
    means = [s.v_mean for s in sim.telemetry.steps if s.index >= pushed]
    fell = sim.fall is not None
    first, settled = (None, None) if fell else recovery(means, params.gait.v_d)
    return {
        "dv_mps": trial.dv,
        "impulse_Ns": impulse,
        "phase": trial.phase,
        "fell": fell,
        "first_in_band_steps": first,
        "recovery_steps": settled,
        "step_means_mps": means,
    }


def recovery(means: list[float], v_d: float) -> tuple[int | None, int | None]:
    """(first_in_band, settled) step indices of per-step mean speeds after a push (`push_trial`)."""
    on = [abs(v - v_d) <= RECOVERY_BAND * abs(v_d) for v in means]
    out = next((i for i, ok in enumerate(on) if not ok), None)
    first = 0 if out is None else next((i for i in range(out, len(on)) if on[i]), None)
    settled = next((i for i in range(len(on) - SETTLED_RUN + 1) if all(on[i:])), None)
    return first, settled


def _walk_until(sim: SimulationCore, done: Any) -> None:
    limit = sim.time + 60.0  # s, against a gait that stalls
    while sim.fall is None and not done() and sim.time < limit:
        sim.step()


def push_recovery(
    base: Params,
    dvs: tuple[float, ...],
    phases: int = 10,
    jobs: int | None = None,
    progress: TextIO | None = None,
    scheduler: str | None = None,
) -> list[dict[str, Any]]:
    """Push trials for each velocity change in `dvs` (sign = direction) at `phases` phases of a step.

    Runs on `jobs` local processes, or on the Dask cluster at `scheduler`; a trial that raises raises TaskError.
    """
    trials = [PushTrial(base, dv, i / phases) for dv in dvs for i in range(phases)]
    return parallel_map(push_trial, trials, jobs, progress, scheduler)


def push_summary(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per velocity change: falls over the phases, and the worst and mean first-in-band and settled steps."""
    out = []
    for dv in dict.fromkeys(r["dv_mps"] for r in rows):
        mine = [r for r in rows if r["dv_mps"] == dv]
        summary: dict[str, Any] = {"dv_mps": dv, "impulse_Ns": mine[0]["impulse_Ns"], "phases": len(mine)}
        summary["falls"] = sum(r["fell"] for r in mine)
        for key, name in (("first_in_band_steps", "first_in_band"), ("recovery_steps", "recovery")):
            done = [r[key] for r in mine if r[key] is not None]
            summary[f"worst_{name}_steps"] = None if len(done) < len(mine) else max(done)
            summary[f"mean_{name}_steps"] = sum(done) / len(done) if done else None
        out.append(summary)
    return out


def largest_push(
    base: Params,
    direction: int,
    phases: int = 10,
    jobs: int | None = None,
    step: float = 0.25,
    resolution: float = 0.025,
    limit: float = 3.0,
    scheduler: str | None = None,
) -> dict[str, Any]:
    """The largest velocity change (m/s) in `direction` (+1 forward, -1 backward) survived at every phase.

    Raises |dv| by `step` until a push at one of `phases` phases of a step fells
    the robot (or |dv| passes `limit`), then bisects between the last survived
    and the first felling |dv| down to `resolution`. Assumes survival falls off
    with |dv| (it is not checked in between).
    """

    def survives(dv: float) -> tuple[bool, list[dict[str, Any]]]:
        rows = push_recovery(base, (direction * dv,), phases, jobs, scheduler=scheduler)
        return not any(r["fell"] for r in rows), rows

    good, good_rows = 0.0, []
    bad: float | None = None
    while bad is None and good + step <= limit + 1e-9:
        ok, rows = survives(good + step)
        if ok:
            good, good_rows = good + step, rows
        else:
            bad = good + step
    while bad is not None and bad - good > resolution + 1e-9:
        middle = round((good + bad) / 2.0, 6)
        ok, rows = survives(middle)
        if ok:
            good, good_rows = middle, rows
        else:
            bad = middle
    summary = push_summary(good_rows)[0] if good_rows else {}
    return {
        "direction": "forward" if direction > 0 else "backward",
        "dv_mps": direction * good,
        "impulse_Ns": direction * good * total_mass(base),
        "felled_at_dv_mps": None if bad is None else direction * bad,
        "phases": phases,
        "worst_recovery_steps": summary.get("worst_recovery_steps"),
    }
