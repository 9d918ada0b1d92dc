"""Tune the point-feet robot's gains for Box2D's speed motor at 50 Hz under the default law.

The thesis's point feet fall within a few steps and so do they under its law here;
under the default (regression) law the gains scaled from the final robot's run away near
2 m/s and fall at step 25 (docs/experiments.md, "The robot versions without a driven ankle").
This searches the joint and posture gains with CMA-ES (the `cma` package, in log space,
seed 1, population 8), from the scaled gains with some damping and filtering, each candidate
rounded to two significant figures and held to its parameter's range. Each candidate walks
250 steps from the version's start x0 = 0.25 and the final robot's 0.173, from 0.25 with
0.05 m/s of seeded noise on its initial speed, and from 0.25 with every K_p 20 % down and up;
the worst walk counts: steps short of 250, else the mean speed's miss of v_d. Generation 8
gives `params.BOX2D_SPEED_GAINS_POINT_FEET`.

Usage: python scripts/tune_box2d_point_feet.py [--generations N] [--jobs N]
(each generation's best so far goes to stdout as a JSON line)
Needs the box2d and tune extras (pip install -e '.[box2d,tune]').
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from biped.parallel import parallel_map
from biped.params import PARAM_SPECS, resolve
from biped.walk import walk

STEPS = 250
KEYS = ("kp_hip", "kd_hip", "kp_knee", "kd_knee", "a", "kp_posture", "kd_posture")
# The scaled gains (`params.motor_gains`), with the hip's damping and the rate filter raised from
# 0.00062 and 1.0 so that the search's log-space steps reach them.
START = {
    "kp_hip": 10.4,
    "kd_hip": 0.02,
    "kp_knee": 11.0,
    "kd_knee": 0.055,
    "a": 0.5,
    "kp_posture": 0.03,
    "kd_posture": 0.2,
}
# (x0, noise, seed, every K_p scaled by)
STARTS = ((0.25, 0.0, 0, 1.0), (0.173, 0.0, 0, 1.0), (0.25, 0.05, 1, 1.0), (0.25, 0.0, 0, 0.8), (0.25, 0.0, 0, 1.2))

Walk = tuple[dict[str, float], tuple[float, float, int, float]]


def run(task: Walk) -> tuple[int, float]:
    """(steps, mean speed) of point feet on Box2D's speed motor under the default law with these gains."""
    gains, (x0, noise, seed, scale) = task
    scaled = {k: v * scale if k.startswith("kp_") else v for k, v in gains.items()}
    params = resolve({"variant": "point-feet", "engine": "box2d", **scaled, "x0": x0, "init_noise": noise})
    summary = walk(params, seed=seed, steps=STEPS).summary
    return summary["steps"], summary["mean_velocity_mps"] or 0.0


def cost(results: list[tuple[int, float]], v_d: float) -> float:
    """The worst walk's shortfall: steps short of 250 (from 1 up), else the mean speed's miss of v_d."""
    return max((1.0 - steps / STEPS) * 10.0 + 1.0 if steps < STEPS else abs(v - v_d) for steps, v in results)


def from_log(x: list[float]) -> dict[str, float]:
    """Gains from the search's log-space point, to two significant figures, each within its parameter's range."""
    return {k: min(max(float(f"{math.exp(v):.2g}"), PARAM_SPECS[k].lo), PARAM_SPECS[k].hi) for k, v in zip(KEYS, x)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--generations", type=int, default=8, help="CMA-ES generations (default 8)")
    parser.add_argument("--jobs", type=int, default=2, help="local worker processes (default 2)")
    args = parser.parse_args(argv)
    try:
        import cma
    except ModuleNotFoundError:
        print("tuning needs the tune extra: pip install -e '.[tune]'", file=sys.stderr)
        return 2
    v_d = resolve({"variant": "point-feet", "engine": "box2d"}).gait.v_d
    es = cma.CMAEvolutionStrategy([math.log(START[k]) for k in KEYS], 0.5, {"seed": 1, "popsize": 8, "verbose": -9})
    best: tuple[float, dict[str, float], list[tuple[int, float]]] = (math.inf, START, [])
    for _ in range(args.generations):
        points = es.ask()
        candidates = [from_log(list(x)) for x in points]
        results = parallel_map(run, [(c, s) for c in candidates for s in STARTS], jobs=args.jobs)
        walks = [results[i * len(STARTS) : (i + 1) * len(STARTS)] for i in range(len(candidates))]
        costs = [cost(w, v_d) for w in walks]
        es.tell(points, costs)
        i = min(range(len(costs)), key=costs.__getitem__)
        if costs[i] < best[0]:
            best = (costs[i], candidates[i], walks[i])
        print(json.dumps({"generation": es.countiter, "cost": best[0], "gains": best[1], "walks": best[2]}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
