"""BipedLab-v0 against Gymnasium's BipedalWalker-v3, side by side in one run: simulated seconds per wall second.

The tick rates differ (ours 100 Hz on pymunk, 50 Hz on Box2D; BipedalWalker's 50 Hz), so
speed is simulated seconds per wall second of env.step and env.reset calls (actions are
drawn beforehand, so no policy's cost is counted). Workloads:
- walk: BipedLab-v0 under LipmPolicy's PD-target actions, recorded once and replayed (the
  same episode, bit for bit, every round: the robot walks the whole time);
- random: uniform random actions, every env reset when its episode ends.
BipedalWalker-v3 runs random actions, its usual benchmark (it has no walking policy).
The envs take turns, `--rounds` times; each figure is the median of its rounds. `reset_ms` is
the median wall time of an env.reset.
Prints JSON; `walk_over_bipedal_walker` is the tracked ratio (target >= 1.5).
Usage: python benchmarks/gym_speed.py [--seconds 32] [--rounds 5]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
import biped.gym
from biped import servo_kernel

TARGET = 1.5


def record_walk(engine: str, seconds: float) -> list[np.ndarray]:
    """LipmPolicy's actions over one episode of `seconds` (seed 0)."""
    env = gymnasium.make(biped.gym.ENV_ID, engine=engine, action="pd", time_limit=seconds)
    policy = biped.gym.LipmPolicy(env)
    obs, _ = env.reset(seed=0)
    actions, done = [], False
    while not done:
        actions.append(policy(obs))
        obs, _, terminated, truncated, _ = env.step(actions[-1])
        done = terminated or truncated
    if terminated:
        raise RuntimeError(f"LipmPolicy fell on {engine}: the walk workload needs a whole episode")
    return actions


def timed(env: gymnasium.Env, actions: np.ndarray | list[np.ndarray], tick: float) -> dict[str, float]:
    """Run the actions through `env` from seed 0, resetting at each episode's end; speed of the calls."""
    episodes, seed = 1, 0
    started = time.perf_counter()
    env.reset(seed=seed)
    last = len(actions) - 1
    for i, action in enumerate(actions):
        _, _, terminated, truncated, _ = env.step(action)
        if (terminated or truncated) and i < last:
            seed += 1
            episodes += 1
            env.reset(seed=seed)
    wall = time.perf_counter() - started
    simulated = len(actions) * tick
    return {"sim_s_per_wall_s": simulated / wall, "steps_per_s": len(actions) / wall, "episodes": episodes}


def reset_ms(env: gymnasium.Env, resets: int = 50) -> float:
    """Wall milliseconds of one env.reset, the median of `resets`."""
    times = []
    for seed in range(resets):
        started = time.perf_counter()
        env.reset(seed=seed)
        times.append(time.perf_counter() - started)
    return 1e3 * statistics.median(times)


def median(rounds: list[dict[str, float]]) -> dict[str, float]:
    return {key: statistics.median(r[key] for r in rounds) for key in rounds[0]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=32.0, help="simulated seconds per env and round")
    parser.add_argument("--rounds", type=int, default=5, help="rounds; each figure is their median")
    args = parser.parse_args()
    servo_kernel.compile_now()
    rng = np.random.default_rng(0)
    walker = gymnasium.make("BipedalWalker-v3")
    walker_tick = 1.0 / walker.metadata["render_fps"]
    envs: dict[str, tuple[gymnasium.Env, Any, float]] = {
        "bipedal_walker_random": (walker, None, walker_tick),
    }
    for engine in ("pymunk", "box2d"):
        walk = record_walk(engine, args.seconds)
        for name, action in (("walk", "pd"), ("random_torque", "torque"), ("random_pd", "pd")):
            env = gymnasium.make(biped.gym.ENV_ID, engine=engine, action=action, time_limit=args.seconds)
            tick = env.unwrapped.params.sim.control_dt
            envs[f"biped_lab_{engine}_{name}"] = (env, walk if name == "walk" else None, tick)
    results: dict[str, list[dict[str, float]]] = {name: [] for name in envs}
    for _ in range(args.rounds):
        for name, (env, actions, tick) in envs.items():
            if actions is None:
                n = round(args.seconds / tick)
                actions = rng.uniform(-1.0, 1.0, (n, *env.action_space.shape)).astype(np.float32)
            results[name].append(timed(env, actions, tick))
    figures = {name: {**median(rounds), "reset_ms": reset_ms(envs[name][0])} for name, rounds in results.items()}
    bw = figures["bipedal_walker_random"]["sim_s_per_wall_s"]
    out = {
        "seconds_per_round": args.seconds,
        "rounds": args.rounds,
        **figures,
        "walk_over_bipedal_walker": figures["biped_lab_pymunk_walk"]["sim_s_per_wall_s"] / bw,
        "random_torque_over_bipedal_walker": figures["biped_lab_pymunk_random_torque"]["sim_s_per_wall_s"] / bw,
        "box2d_walk_over_bipedal_walker": figures["biped_lab_box2d_walk"]["sim_s_per_wall_s"] / bw,
        "target": TARGET,
    }
    print(json.dumps(out, indent=2, sort_keys=True))


if __name__ == "__main__":
    main()
