"""Returns on BipedLab-v0: LipmPolicy (the walking controller, PD targets) against random actions.

One episode per seed (0 .. N-1) on each engine, flat ground, the env's defaults (32 s episodes).
Prints JSON: per policy and engine the mean, min and max return, the mean episode length in
ticks and seconds, how many episodes fell and why, and LipmPolicy's mean walking steps; random
torques at a scale of 100 N m (5 episodes); then, for every
robot version, LipmPolicy walked to `--steps` walking steps on each engine (PD targets), and for
`--torque-seconds` under the torque action at the physics rate (pymunk, `substeps=1`), seed 0.
Usage: python scripts/gym_returns.py [--episodes 10] [--steps 200] [--torque-seconds 12]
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
from biped.params import VARIANTS


def run(engine: str, policy_name: str, episodes: int, **env_params: float) -> dict[str, object]:
    action = "pd" if policy_name in ("lipm", "random_pd") else "torque"
    env = gymnasium.make(biped.gym.ENV_ID, engine=engine, action=action, **env_params)
    policy = LipmPolicy(env) if policy_name == "lipm" else RandomPolicy(env, seed=0)
    returns, ticks, seconds, falls, steps, reasons = [], [], [], 0, [], set()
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
        reasons.add(info["fall"])
        if isinstance(policy, LipmPolicy):
            steps.append(policy.steps)
    out = {
        "mean_return": statistics.mean(returns),
        "min_return": min(returns),
        "max_return": max(returns),
        "mean_ticks": statistics.mean(ticks),
        "mean_seconds": statistics.mean(seconds),
        "falls": falls,
        "fall_reasons": sorted(reason for reason in reasons if reason),
        "episodes": episodes,
    }
    if steps:
        out["mean_walking_steps"] = statistics.mean(steps)
    return out


def versions(steps: int, torque_seconds: float) -> dict[str, dict[str, object]]:
    """LipmPolicy on every robot version: `steps` walking steps on each engine, and the torque action at 1 kHz."""
    out: dict[str, dict[str, object]] = {}
    for robot in VARIANTS:
        for engine, action, params, limit in (
            ("pymunk", "pd", {}, 1e9),
            ("box2d", "pd", {}, 1e9),
            ("pymunk", "torque", {"substeps": 1}, torque_seconds),
        ):
            options = {"robot": robot, "engine": engine, "action": action, "params": params, "time_limit": limit}
            env = gymnasium.make(biped.gym.ENV_ID, **options)
            policy = LipmPolicy(env)
            obs, _ = env.reset(seed=0)
            terminated = truncated = False
            while not (terminated or truncated) and policy.steps < steps:
                obs, _, terminated, truncated, info = env.step(policy(obs))
            out[f"{robot}_{engine}_{action}"] = {
                "walking_steps": policy.steps,
                "fell": info["fall"],
                "seconds": info["time"],
            }
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=10, help="episodes (seeds 0 .. N-1) per policy and engine")
    parser.add_argument("--steps", type=int, default=200, help="LipmPolicy's walking steps per robot version")
    parser.add_argument("--torque-seconds", type=float, default=12.0, help="simulated seconds under torques at 1 kHz")
    args = parser.parse_args()
    results: dict[str, object] = {
        f"{engine}_{name}": run(engine, name, args.episodes)
        for engine in ("pymunk", "box2d")
        for name in ("lipm", "random_torque", "random_pd")
    }
    results["pymunk_random_torque_at_100_N_m"] = run("pymunk", "random_torque", 5, torque_scale=100.0)
    results["lipm_versions"] = versions(args.steps, args.torque_seconds)
    print(json.dumps(results, indent=2, sort_keys=True))


if __name__ == "__main__":
    main()
