"""Tune the point-feet robot's gains under the default law, on Box2D's speed motor or pymunk's torque motor.

The thesis's point feet fall within a few steps and so do they under its law here;
under the default (regression) law the gains scaled from the final robot's run away near
2 m/s and fall at step 25 (docs/experiments.md, "The robot versions without a driven ankle").
This searches the joint and posture gains with CMA-ES (the `cma` package, in log space,
seed 1, population 8), from the scaled gains with some damping and filtering, each candidate
rounded to two significant figures and held to its parameter's range. Each candidate walks
250 steps from the version's start x0 = 0.25 and the final robot's 0.173, from 0.25 with
0.05 m/s of seeded noise on its initial speed, and from 0.25 with every K_p 20 % down and up;
the worst walk counts: steps short of 250, else the mean speed's miss of v_d. Generation 8
gives `params.BOX2D_SPEED_GAINS_POINT_FEET`. On pymunk (`--engine pymunk`: its point feet fall at
step 0 on the thesis's gains) the search starts from the leads of docs/experiments.md (the knee's
gains scaled by the shanks' inertia ratio, 0.23, the hip's likewise) and the walks are 60 steps
long (a pymunk walk is slower); generation 12 gives `params.TORQUE_GAINS_POINT_FEET`.

Usage: python scripts/tune_point_feet.py [--engine box2d|pymunk] [--generations N] [--jobs N]
(each generation's best so far goes to stdout as a JSON line)
Needs the box2d and tune extras (pip install -e '.[box2d,tune]').
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from tune_box2d_gains import TUNE_EXTRA, from_log

from biped.parallel import parallel_map
from biped.params import resolve
from biped.walk import walk

KEYS = ("kp_hip", "kd_hip", "kp_knee", "kd_knee", "a", "kp_posture", "kd_posture")
# Where each engine's search starts, and how many steps its walks take. Box2D: the scaled gains
# (`params.motor_gains`), with the hip's damping and the rate filter raised from 0.00062 and 1.0 so
# that the search's log-space steps reach them.
START = {
    "box2d": {
        "kp_hip": 10.4,
        "kd_hip": 0.02,
        "kp_knee": 11.0,
        "kd_knee": 0.055,
        "a": 0.5,
        "kp_posture": 0.03,
        "kd_posture": 0.2,
    },
    "pymunk": {
        "kp_hip": 23.0,
        "kd_hip": 0.2,
        "kp_knee": 46.0,
        "kd_knee": 0.92,
        "a": 0.1,
        "kp_posture": 1.5,
        "kd_posture": 0.1,
    },
}
STEPS = {"box2d": 250, "pymunk": 60}
# (x0, noise, seed, every K_p scaled by)
STARTS = ((0.25, 0.0, 0, 1.0), (0.173, 0.0, 0, 1.0), (0.25, 0.05, 1, 1.0), (0.25, 0.0, 0, 0.8), (0.25, 0.0, 0, 1.2))

Walk = tuple[str, dict[str, float], tuple[float, float, int, float]]


def run(task: Walk) -> tuple[int, float]:
    """(steps, mean speed) of point feet on an engine's own motor under the default law with these gains."""
    engine, gains, (x0, noise, seed, scale) = task
    scaled = {k: v * scale if k.startswith("kp_") else v for k, v in gains.items()}
    params = resolve({"variant": "point-feet", "engine": engine, **scaled, "x0": x0, "init_noise": noise})
    summary = walk(params, seed=seed, steps=STEPS[engine]).summary
    return summary["steps"], summary["mean_velocity_mps"] or 0.0


def cost(results: list[tuple[int, float]], v_d: float, n: int) -> float:
    """The worst walk's shortfall: steps short of n (from 1 up), else the mean speed's miss of v_d."""
    return max((1.0 - steps / n) * 10.0 + 1.0 if steps < n else abs(v - v_d) for steps, v in results)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--engine", choices=tuple(START), default="box2d", help="the engine (default box2d)")
    parser.add_argument("--generations", type=int, default=8, help="CMA-ES generations (default 8)")
    parser.add_argument("--jobs", type=int, default=2, help="local worker processes (default 2)")
    args = parser.parse_args(argv)
    try:
        import cma
    except ModuleNotFoundError:
        print(TUNE_EXTRA, file=sys.stderr)
        return 2
    engine, start = args.engine, START[args.engine]
    v_d = resolve({"variant": "point-feet", "engine": engine}).gait.v_d
    es = cma.CMAEvolutionStrategy([math.log(start[k]) for k in KEYS], 0.5, {"seed": 1, "popsize": 8, "verbose": -9})
    best: tuple[float, dict[str, float], list[tuple[int, float]]] = (math.inf, start, [])
    for _ in range(args.generations):
        points = es.ask()
        candidates = [from_log(KEYS, list(x)) for x in points]
        results = parallel_map(run, [(engine, c, s) for c in candidates for s in STARTS], jobs=args.jobs)
        walks = [results[i * len(STARTS) : (i + 1) * len(STARTS)] for i in range(len(candidates))]
        costs = [cost(w, v_d, STEPS[engine]) for w in walks]
        es.tell(points, costs)
        i = min(range(len(costs)), key=costs.__getitem__)
        if costs[i] < best[0]:
            best = (costs[i], candidates[i], walks[i])
        print(json.dumps({"generation": es.countiter, "cost": best[0], "gains": best[1], "walks": best[2]}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
