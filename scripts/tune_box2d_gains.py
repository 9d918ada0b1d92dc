"""Tune the joint and posture gains of the thesis's controller for Box2D's speed motor at 50 Hz.

The thesis tuned its gains "in the environment" (l. 996); its own gains, tuned for its robot,
throw the table's robot over within a step on Box2D at 50 Hz (docs/experiments.md). This
searches the gains again with CMA-ES (the `cma` package, in log space, seeded) on a robot
version (the final robot by default) under the thesis's law from both of the thesis's initial
positions, for the law's own aim: 250 steps and the touchdown speed at v_d. Candidates are
rounded to two significant figures before they walk, so the printed best gains (JSON, with
what they walk) are the ones `params.BOX2D_SPEED_GAINS` holds (`BOX2D_SPEED_GAINS_HELD_FEET` for
`--robot feet-no-ankle-control`).

Usage: python scripts/tune_box2d_gains.py [--generations N] [--seed S] [--jobs N] [--robot VERSION]
(each generation's best so far goes to stderr as a JSON line)
Needs the box2d and tune extras (pip install -e '.[box2d,tune]').
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

from biped.parallel import parallel_map
from biped.params import PARAM_SPECS, VARIANTS, params_for_variant, resolve
from biped.robot import ankles_controlled
from biped.walk import walk

STEPS = 250
TUNE_EXTRA = "tuning needs the tune extra: pip install -e '.[tune]'"
# Each candidate walks from the thesis's two initial positions (l. 1111-1112), as it is and with
# seeded noise of 0.05 m/s on its initial speed, and from the first with every K_p 20 % lower
# and 20 % higher, all together and each on its own (a gain margin, as a student's slider gives):
# the worst walk counts. (x0, noise, seed, the K_p scaled: "kp" for every one, the scale)
KP_NAMES = ("kp_hip", "kp_knee", "kp_ankle", "kp_posture")
STARTS = (
    (0.173, 0.0, 0, "kp", 1.0),
    (0.25, 0.0, 0, "kp", 1.0),
    (0.173, 0.05, 1, "kp", 1.0),
    (0.25, 0.05, 2, "kp", 1.0),
    *((0.173, 0.0, 0, name, scale) for name in ("kp", *KP_NAMES) for scale in (0.8, 1.2)),
)
# Where the search starts: every joint's speed loop at 0.2 / dt (stable below 2 / dt), light damping.
START = {
    "kp_hip": 10.0,
    "kd_hip": 0.02,
    "kp_knee": 10.0,
    "kd_knee": 0.02,
    "kp_ankle": 10.0,
    "kd_ankle": 0.02,
    "a": 0.3,
    "kp_posture": 1.5,
    "kd_posture": 0.1,
}


def gain_names(variant: str) -> tuple[str, ...]:
    """The gains the search varies: the ankle's only where the version controls its ankles."""
    controlled = ankles_controlled(params_for_variant(variant))
    return tuple(k for k in START if controlled or "ankle" not in k)


Start = tuple[float, float, int, str, float]


def starts(variant: str) -> tuple[Start, ...]:
    """The walks of each candidate: those whose scaled gain the search varies for this version."""
    keys = gain_names(variant)
    return tuple(start for start in STARTS if start[3] == "kp" or start[3] in keys)


def run(task: tuple[str, dict[str, float], Start]) -> tuple[int, float, float]:
    """(steps, mean speed, touchdown speed) of a robot version on Box2D's speed motor with these gains."""
    variant, gains, (x0, noise, seed, scaled, scale) = task
    gains = {k: v * scale if k == scaled or (scaled == "kp" and k.startswith("kp_")) else v for k, v in gains.items()}
    named = {"variant": variant, "engine": "box2d", "motor": "box2d-speed", "strategy": "thesis"}
    params = resolve({**named, **gains, "x0": x0, "init_noise": noise})
    s = walk(params, seed=seed, steps=STEPS).summary
    return s["steps"], s["mean_velocity_mps"] or 0.0, s["mean_touchdown_velocity_mps"] or 0.0


def cost(results: list[tuple[int, float, float]], v_d: float, target_mean: float | None = None) -> float:
    """The worst walk's shortfall: steps short of 250, else the touchdown speed's miss of v_d (or the mean
    speed's miss of `target_mean`)."""
    return max(
        (1.0 - steps / STEPS) * 10.0 + 1.0
        if steps < STEPS
        else abs(td - v_d if target_mean is None else v - target_mean)
        for steps, v, td in results
    )


def from_log(keys: tuple[str, ...], x: list[float]) -> dict[str, float]:
    """Gains from the search's log-space point, to two significant figures, each within its parameter's range."""
    return {k: min(max(two_figures(math.exp(v)), PARAM_SPECS[k].lo), PARAM_SPECS[k].hi) for k, v in zip(keys, x)}


def two_figures(value: float) -> float:
    """`value` rounded to two significant figures."""
    return float(f"{value:.2g}")


def evaluate(
    variant: str, candidates: list[dict[str, float]], jobs: int | None
) -> list[list[tuple[int, float, float]]]:
    walks = starts(variant)
    tasks = [(variant, gains, start) for gains in candidates for start in walks]
    results = parallel_map(run, tasks, jobs=jobs)
    n = len(walks)
    return [results[i * n : (i + 1) * n] for i in range(len(candidates))]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--generations", type=int, default=40, help="CMA-ES generations (default 40)")
    parser.add_argument("--seed", type=int, default=1, help="the search's seed (default 1)")
    parser.add_argument(
        "--target-mean", type=float, default=None, help="aim at this mean speed (m/s) instead of v_d at touchdown"
    )
    parser.add_argument("--robot", choices=VARIANTS, default="feet-ankle-control", help="the robot version to tune for")
    parser.add_argument("--jobs", type=int, default=None, help="local worker processes (default: every core)")
    args = parser.parse_args(argv)
    try:
        import cma
    except ModuleNotFoundError:
        print(TUNE_EXTRA, file=sys.stderr)
        return 2
    v_d = params_for_variant(args.robot).gait.v_d
    keys = gain_names(args.robot)
    es = cma.CMAEvolutionStrategy(
        [math.log(START[k]) for k in keys], 0.7, {"seed": args.seed, "popsize": 8, "verbose": -9}
    )
    best: tuple[float, dict[str, float]] = (math.inf, {k: START[k] for k in keys})
    for _ in range(args.generations):
        points = es.ask()
        candidates = [from_log(keys, list(x)) for x in points]
        costs = [cost(r, v_d, args.target_mean) for r in evaluate(args.robot, candidates, args.jobs)]
        es.tell(points, costs)
        i = min(range(len(costs)), key=costs.__getitem__)
        if costs[i] < best[0]:
            best = (costs[i], candidates[i])
        print(json.dumps({"generation": es.countiter, "cost": best[0], "gains": best[1]}), file=sys.stderr, flush=True)
    results = evaluate(args.robot, [best[1]], args.jobs)[0]
    out: dict[str, Any] = {
        "gains": best[1],
        "cost": cost(results, v_d, args.target_mean),
        "target_mean": args.target_mean,
        "walks": [
            {
                "x0": x0,
                "init_noise": noise,
                "seed": seed,
                "scaled": scaled,
                "scale": scale,
                "steps": s,
                "mean_velocity_mps": v,
                "mean_touchdown_velocity_mps": td,
            }
            for (x0, noise, seed, scaled, scale), (s, v, td) in zip(starts(args.robot), results)
        ],
        "robot": args.robot,
        "generations": args.generations,
        "seed": args.seed,
    }
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
