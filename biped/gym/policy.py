"""Policies for BipedLab-v0: the walking controller as an expert, and random actions as the floor."""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np

from ..controller import Controller
from .env import BipedLabEnv

TORQUE_TICK_MAX = 0.002  # s, the longest control tick over which the controller's PD torque, held, stays stable


class LipmPolicy:
    """The walking controller (the default law, `params.gait.strategy`) acting through the env's action space.

    An expert with the simulator's state, as experts for imitation learning are: it plans
    from the controller's `Observation` of the running simulation, as `SimulationCore.step`
    does, and returns its joint targets as the PD-target action. Under the torque action it
    returns the servo's torques, which needs a control tick of at most `TORQUE_TICK_MAX`
    (`params={"substeps": 1}` on pymunk): held over longer ticks the thesis's PD is unstable.
    Call it with each observation; `steps` counts its walking steps this episode.
    """

    def __init__(self, env: gymnasium.Env) -> None:
        unwrapped = env.unwrapped
        if not isinstance(unwrapped, BipedLabEnv):
            raise TypeError(f"LipmPolicy drives BipedLab-v0, not {type(unwrapped).__name__}")
        dt = unwrapped.params.sim.control_dt
        if unwrapped.config.action == "torque" and dt > TORQUE_TICK_MAX:
            raise ValueError(
                f"LipmPolicy under the torque action needs a control tick of at most {TORQUE_TICK_MAX * 1e3:g} ms, "
                f"not {dt * 1e3:g} ms: make the env with action='pd', or with params={{'substeps': 1}} on pymunk"
            )
        self.env = unwrapped
        self.controller: Controller | None = None
        self._episode = -1

    @property
    def steps(self) -> int:
        """Walking steps (leg exchanges) of the episode so far."""
        return 0 if self.controller is None else self.controller.steps

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        """The action for this tick (the observation itself is not needed: the expert reads the state)."""
        env = self.env
        sim = env.sim
        if sim is None:
            raise RuntimeError("reset the env before asking LipmPolicy for an action")
        obs = sim.observation()
        if self._episode != env.episode:
            self._episode = env.episode
            self.controller = Controller(sim.params, obs, sim.terrain)
            if env.config.action == "pd":
                assert env.commands is not None
                self.controller.rates = env.commands.rates  # the env's servo filters the torso rate the posture uses
        c = self.controller
        assert c is not None
        c.update(obs, sim.params, sim.params.sim.control_dt)
        if env.config.action == "pd":
            return env.action_for_targets(c.q_des)
        q, qdot, _, torso_rate = sim.joint_state()
        return env.action_for_torques(c.servo(q, qdot, torso_rate))


class RandomPolicy:
    """Uniform random actions from the env's action space, seeded."""

    def __init__(self, env: gymnasium.Env, seed: int = 0) -> None:
        self.space = env.action_space
        self.space.seed(seed)

    def __call__(self, observation: Any) -> np.ndarray:
        return self.space.sample()
