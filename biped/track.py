"""Tracking benchmark over the foot-placement strategies.

`track`: every strategy at each desired speed: steps walked, fall, and the mean velocity
error from step 20 (`sweep.FROM_STEP`) on. The push trials are `biped.pushes`.
"""

from __future__ import annotations

from typing import Any, TextIO

from .params import STRATEGIES, Params
from .sweep import WalkTask, run_walks

TRACK_SPEEDS: tuple[float, ...] = (0.3, 0.45, 0.6, 0.75, 0.9, 1.0)  # m/s


def track(
    base: Params,
    strategies: tuple[str, ...] = STRATEGIES,
    speeds: tuple[float, ...] = TRACK_SPEEDS,
    steps: int = 200,
    jobs: int | None = None,
    progress: TextIO | None = None,
    scheduler: str | None = None,
) -> list[dict[str, Any]]:
    """One row per (strategy, v_d): the `sweep.run_walk` figures of each walk, in that order.

    Runs on `jobs` local processes, or on the Dask cluster at `scheduler`.
    """
    tasks = [WalkTask(base, (("strategy", s), ("v_d", v)), steps) for s in strategies for v in speeds]
    return run_walks(tasks, jobs, progress, scheduler)
