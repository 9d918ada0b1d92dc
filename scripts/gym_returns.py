"""Returns on BipedLab-v0: LipmPolicy (the walking controller, PD targets) against random actions.

One episode per seed (0 .. N-1) on each engine, flat ground, the env's defaults (32 s episodes).
Prints JSON: per policy and engine the mean, min and max return, the mean episode length in
ticks and seconds, how many episodes fell, and LipmPolicy's mean walking steps.
Usage: python scripts/gym_returns.py [--episodes 10]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

import gymnasium

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
import biped.gym
from biped.gym import LipmPolicy, RandomPolicy


def run(engine: str, policy_name: str, episodes: int) -> dict[str, float]:
    action = "pd" if policy_name in ("lipm", "random_pd") else "torque"
    env = gymnasium.make(biped.gym.ENV_ID, engine=engine, action=action)
    policy = LipmPolicy(env) if policy_name == "lipm" else RandomPolicy(env, seed=0)
    returns, ticks, seconds, falls, steps = [], [], [], 0, []
    for seed in range(episodes):
        obs, _ = env.reset(seed=seed)
        total, n, done = 0.0, 0, False
        while not done:
            obs, reward, terminated, truncated, info = env.step(policy(obs))
            total, n, done = total + reward, n + 1, terminated or truncated
        returns.append(total)
        ticks.append(n)
        seconds.append(info["time"])
        falls += terminated
        if isinstance(policy, LipmPolicy):
            steps.append(policy.steps)
    out = {
        "mean_return": statistics.mean(returns),
        "min_return": min(returns),
        "max_return": max(returns),
        "mean_ticks": statistics.mean(ticks),
        "mean_seconds": statistics.mean(seconds),
        "falls": falls,
        "episodes": episodes,
    }
    if steps:
        out["mean_walking_steps"] = statistics.mean(steps)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=10, help="episodes (seeds 0 .. N-1) per policy and engine")
    args = parser.parse_args()
    results = {
        f"{engine}_{name}": run(engine, name, args.episodes)
        for engine in ("pymunk", "box2d")
        for name in ("lipm", "random_torque", "random_pd")
    }
    print(json.dumps(results, indent=2, sort_keys=True))


if __name__ == "__main__":
    main()
