"""BipedLab-v0: Gymnasium's own checks, determinism, the LIPM expert against random actions, frames."""

from __future__ import annotations

import json
import subprocess
import sys
import urllib.request
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from helpers import ROOT, needs_box2d

import biped.gym
from biped.gym import LipmPolicy, RandomPolicy
from biped.gym.layout import observation_names
from biped.params import VARIANTS

ENGINES = ["pymunk", pytest.param("box2d", marks=needs_box2d)]


def episode(env: gymnasium.Env, policy, seed: int, limit: int = 100_000) -> tuple[float, int, bool, dict]:
    """(return, ticks, terminated, last info) of one episode."""
    obs, info = env.reset(seed=seed)
    total, ticks = 0.0, 0
    while ticks < limit:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        total += reward
        ticks += 1
        if terminated or truncated:
            return total, ticks, terminated, info
    return total, ticks, False, info


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("robot", VARIANTS)
def test_gymnasiums_env_checker_passes(robot: str, engine: str) -> None:
    for action in ("torque", "pd"):
        env = gymnasium.make(biped.gym.ENV_ID, robot=robot, engine=engine, action=action, render_mode="rgb_array")
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # any complaint of the checker fails the test
            warnings.filterwarnings("ignore", message="builtin type [Ss]wig", category=DeprecationWarning)
            check_env(env.unwrapped)
        env.close()


@pytest.mark.parametrize("engine", ENGINES)
def test_the_same_seed_gives_the_same_episode_bit_for_bit(engine: str) -> None:
    def run(seed: int) -> list[bytes]:
        env = gymnasium.make(biped.gym.ENV_ID, engine=engine)
        policy = RandomPolicy(env, seed=5)
        out = []
        for episode_seed in (seed, seed + 1):
            obs, _ = env.reset(seed=episode_seed)
            out.append(obs.tobytes())
            for _ in range(200):
                obs, reward, terminated, truncated, _ = env.step(policy(obs))
                out.append(obs.tobytes() + np.float64(reward).tobytes())
                if terminated or truncated:
                    break
        return out

    first = run(3)
    assert run(3) == first
    assert run(4)[0] != first[0]  # the seed draws the start's speed


def test_the_lipm_policy_walks_200_steps_on_flat_ground_and_random_actions_fall() -> None:
    env = gymnasium.make(biped.gym.ENV_ID, action="pd", time_limit=200.0)
    policy = LipmPolicy(env)
    obs, _ = env.reset(seed=0)
    lipm_return, terminated = 0.0, False
    while policy.steps < 200 and not terminated:
        obs, reward, terminated, _, info = env.step(policy(obs))
        lipm_return += reward
    assert not terminated and policy.steps == 200 and info["distance"] > 40.0
    for action in ("torque", "pd"):
        random_env = gymnasium.make(biped.gym.ENV_ID, action=action)
        random_return, _, fell, info = episode(random_env, RandomPolicy(random_env, seed=0), seed=0)
        assert fell and info["fall"] is not None
        assert random_return < -90.0 < lipm_return


@needs_box2d
def test_the_lipm_policy_walks_on_box2d() -> None:
    env = gymnasium.make(biped.gym.ENV_ID, engine="box2d", action="pd", time_limit=20.0)
    total, ticks, fell, info = episode(env, LipmPolicy(env), seed=1)
    assert not fell and ticks == 1000 and total > 0.0 and info["distance"] > 8.0


def test_the_lipm_policy_under_torques_needs_a_short_tick() -> None:
    with pytest.raises(ValueError, match="action='pd'"):
        LipmPolicy(gymnasium.make(biped.gym.ENV_ID))
    env = gymnasium.make(biped.gym.ENV_ID, params={"substeps": 1}, time_limit=3.0)
    policy = LipmPolicy(env)
    _, ticks, fell, _ = episode(env, policy, seed=0)
    assert not fell and ticks == 3000 and policy.steps >= 6


def test_observations_and_actions_follow_the_robot_version() -> None:
    for robot, joints in (("point-feet", 4), ("feet-no-ankle-control", 4), ("feet-ankle-control", 6)):
        env = gymnasium.make(biped.gym.ENV_ID, robot=robot).unwrapped
        names = observation_names(env.params, env.config)
        assert env.action_space.shape == (joints,)
        assert env.observation_space.shape == (len(names),) == (2 * joints + 16,)
    stairs = gymnasium.make(biped.gym.ENV_ID, terrain="stairs:0.04:0.45", ahead=20, ahead_spacing=0.1)
    obs, _ = stairs.reset(seed=0)
    heights = obs[-20:]
    assert heights.max() == pytest.approx(0.04, abs=1e-6)  # the first riser, 2 m of run-up ahead of the start


def test_rgb_array_frames_draw_the_robot() -> None:
    env = gymnasium.make(biped.gym.ENV_ID, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (400, 600, 3) and frame.dtype == np.uint8
    orange = (np.abs(frame.astype(int) - (235, 125, 40)).max(axis=2) < 10).sum()
    grey = (np.abs(frame.astype(int) - (110, 110, 124)).max(axis=2) < 10).sum()
    assert orange > 500 and grey > 1000  # the near leg and the torso


def test_human_mode_serves_the_episode_page() -> None:
    env = gymnasium.make(biped.gym.ENV_ID, render_mode="human")
    try:
        env.reset(seed=0)
        env.step(env.action_space.sample())
        view = env.unwrapped._view
        with urllib.request.urlopen(view.url, timeout=10) as page:
            assert page.status == 200
    finally:
        env.close()


def test_rgb_frames_load_no_web_code_and_a_missing_extra_says_how_to_install_it() -> None:
    code = (
        "import sys, gymnasium, biped.gym\n"
        "env = gymnasium.make('BipedLab-v0', render_mode='rgb_array'); env.reset(seed=0); env.render()\n"
        "print('viser' in sys.modules, 'app' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.split() == ["False", "False"], out.stderr
    code = "import sys; sys.modules['gymnasium'] = None; import biped.gym"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode != 0
    assert out.stderr.strip().splitlines()[-1].endswith("biped.gym needs the gym extra: pip install 'biped-lab[gym]'")


@pytest.mark.slow
@needs_box2d
def test_the_speed_benchmark_prints_both_envs_side_by_side() -> None:
    script = ROOT / "benchmarks" / "gym_speed.py"
    args = [sys.executable, str(script), "--seconds", "0.3", "--rounds", "1"]
    out = subprocess.run(args, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    figures = json.loads(out.stdout)
    assert figures["walk_over_bipedal_walker"] > 0.0 and figures["target"] == 1.5
    assert figures["bipedal_walker_random"]["sim_s_per_wall_s"] > 0.0
    assert figures["biped_lab_pymunk_walk"]["episodes"] == 1
