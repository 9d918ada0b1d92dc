"""BipedLab-v0: the thesis's robot on the real simulation, one control tick a Gymnasium step.

Reward, BipedalWalker's shape: the change of the potential progress x_com - posture |pitch|,
less torque_cost per joint at full torque and 1/50 s, and `fall` (-100) on the tick that
falls (`SimulationCore`'s fall: a part other than a foot on the ground, the torso too low
or tilted beyond 1 rad, a blow-up), which terminates the episode; `time_limit` truncates
it. Where it differs from BipedalWalker's: docs/design.md, "The Gymnasium environment".
"""

from __future__ import annotations

import math
import time
from operator import itemgetter
from typing import Any, ClassVar

import gymnasium
import numpy as np
from gymnasium import spaces

from ..commands import JointCommands
from ..engines import make_simulation
from ..engines.core import SimulationCore
from ..params import ParamError, Params, resolve
from ..terrain import parse_terrain
from .layout import ACTIONS, EnvParams, driven_joints, observation_bounds, target_ranges, wrap

ENV_ID = "BipedLab-v0"
BIPEDAL_WALKER_TICK = 1.0 / 50.0  # s, the tick BipedalWalker's torque cost is counted per
TAU = 2.0 * math.pi


class BipedLabEnv(gymnasium.Env):
    """The biped under a policy's joint torques or PD targets, on pymunk or Box2D.

    `robot` is a robot version (`params.VARIANTS`), `terrain` a SPEC as `python -m biped walk
    --terrain` takes it, `engine` pymunk or box2d, `params` further overrides by flat name;
    `action` and the rest of `EnvParams` by keyword. `sim` is the running simulation.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array", "human"], "render_fps": 100}

    def __init__(
        self,
        robot: str = "feet-ankle-control",
        terrain: str = "flat",
        engine: str = "pymunk",
        params: dict[str, Any] | None = None,
        render_mode: str | None = None,
        **env_params: Any,
    ) -> None:
        self.config = EnvParams(**env_params)
        if self.config.action not in ACTIONS:
            raise ParamError(f"action={self.config.action!r}; choose one of: {', '.join(ACTIONS)}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ParamError(f"render_mode={render_mode!r}; choose one of: {', '.join(self.metadata['render_modes'])}")
        overrides: dict[str, Any] = {"variant": robot, "engine": engine, **parse_terrain(terrain)}
        if self.config.action == "torque":
            overrides["motor"] = "torque"  # the torques go to the joints as they are, on every engine
        overrides.update(params or {})
        overrides.setdefault("init_noise", self.config.init_noise)
        self.params: Params = resolve(overrides)
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.params.sim.control_dt)}
        self.joints = driven_joints(self.params)
        self._pick = itemgetter(*self.joints)  # the driven joints' entries of a JOINTS-order sequence
        self._lo, self._hi = target_ranges(self.params)
        self._targets = list(zip(self.joints, self._lo.tolist(), (self._hi - self._lo).tolist()))
        n = len(self.joints)
        self.action_space = spaces.Box(-1.0, 1.0, (n,), np.float32)
        low, high = observation_bounds(self.params, self.config)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self._low, self._high = low, high
        self._ahead = [self.config.ahead_spacing * (k + 1) for k in range(self.config.ahead)]
        self._cost = self.config.torque_cost * self.params.sim.control_dt / BIPEDAL_WALKER_TICK
        self._scale = self.config.torque_scale  # the torque cost's full torque, under either action
        self.sim: SimulationCore | None = None
        self.commands: JointCommands | None = None
        self.episode = 0  # resets so far: a policy that keeps state per episode watches it
        self._potential = 0.0
        self._view: Any = None
        self._flat: list[float] | None = None  # the ground heights ahead, all 0 on flat ground
        self._started = 0.0

    # -- Gymnasium's API ----------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        """A new episode from the robot version's start; `seed` draws its initial speed (`init_noise`)."""
        super().reset(seed=seed)
        noise_seed = int(self.np_random.integers(2**31 - 1))
        if self.sim is None:
            self.sim = make_simulation(self.params, noise_seed, max_ticks=1, max_steps=1)
        else:
            self.sim.reset(self.params, noise_seed)
        self.commands = JointCommands(self.params)
        self.episode += 1
        self._flat = [0.0] * self.config.ahead if self.sim.terrain.flat else None
        com = self.sim.com_state()
        self._potential = self._potential_of(com[0], -self.sim.body_states()[0][0])
        self._started = time.perf_counter()
        if self.render_mode == "human":
            self._show()
        return self._observe(com), self._info(com)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        """One control tick under `action`; reward, termination on a fall, truncation at `time_limit`."""
        sim, commands = self.sim, self.commands
        if sim is None or commands is None:
            raise RuntimeError("call reset() before step()")
        a = action.tolist() if isinstance(action, np.ndarray) else [float(v) for v in action]
        if len(a) != len(self.joints):
            raise ValueError(f"the action has {len(a)} entries; this robot's has {len(self.joints)}")
        values = [0.0] * 6
        if self.config.action == "torque":
            scale = self.config.torque_scale
            for i, v in zip(self.joints, a):
                values[i] = (1.0 if v > 1.0 else -1.0 if v < -1.0 else v) * scale
            commands.hold_torques(values)
        else:
            for (i, lo, span), v in zip(self._targets, a):
                values[i] = lo + ((1.0 if v > 1.0 else -1.0 if v < -1.0 else v) + 1.0) * 0.5 * span
            commands.set_targets(values)
        sim.step_commanded(commands, record=False)
        state = sim.body_states()
        com = sim.com_state()
        potential = self._potential_of(com[0], -state[0][0])
        reward = potential - self._potential
        self._potential = potential
        scale = self._scale
        reward -= self._cost * sum([min(abs(t), scale) for t in self._pick(sim.joint_torques())]) / scale
        terminated = sim.fall is not None
        if terminated:
            reward = self.config.fall
        truncated = not terminated and sim.time >= self.config.time_limit - 1e-9
        if self.render_mode == "human":
            self._show()
        return self._observe(com), float(reward), terminated, truncated, self._info(com)

    def render(self) -> np.ndarray | None:
        """rgb_array: an (H, W, 3) uint8 side view of the robot (`render.draw_frame`); human: None."""
        if self.render_mode != "rgb_array" or self.sim is None:
            return None
        from .render import draw_frame

        return draw_frame(self.sim)

    def close(self) -> None:
        if self._view is not None:
            self._view.close()
            self._view = None

    # -- helpers for policies --------------------------------------------------------------
    def action_for_targets(self, q_des: list[float]) -> np.ndarray:
        """The PD-target action (clipped to [-1, 1]) that asks for these joint angles (rad, JOINTS order)."""
        q = np.array([q_des[i] for i in self.joints])
        return np.clip(2.0 * (q - self._lo) / (self._hi - self._lo) - 1.0, -1.0, 1.0).astype(np.float32)

    def action_for_torques(self, torques: list[float]) -> np.ndarray:
        """The torque action (clipped to [-1, 1]) that asks for these joint torques (N m, JOINTS order)."""
        tau = np.array([torques[i] for i in self.joints])
        return np.clip(tau / self.config.torque_scale, -1.0, 1.0).astype(np.float32)

    # -- inside ---------------------------------------------------------------------------
    def _potential_of(self, x_com: float, pitch: float) -> float:
        """BipedalWalker's shaping potential: progress x_com - posture |pitch|."""
        return self.config.progress * x_com - self.config.posture * abs(pitch)

    def _observe(self, com: tuple[float, float, float, float]) -> np.ndarray:
        sim = self.sim
        assert sim is not None
        pick = self._pick
        torso = sim.body_states()[0]
        q, qdot, _, torso_rate = sim.joint_state()
        if self._flat is not None:
            ahead = self._flat
        else:
            ground, hip = sim.terrain.height, torso[1]
            under = ground(hip)
            ahead = [ground(hip + d) - under for d in self._ahead]
        left, right = sim.foot_contacts()
        obs = [(angle + math.pi) % TAU - math.pi for angle in pick(q)]  # `layout.wrap`
        obs += pick(qdot)
        obs += [wrap(-torso[0]), -torso_rate, float(left), float(right), com[2], com[3], *ahead]
        values = np.array(obs, dtype=np.float32)
        if sim.fall is not None and sim.fall.blow_up:  # the bodies' rates may have diverged
            values = np.nan_to_num(values, posinf=0.0, neginf=0.0)
        return np.minimum(np.maximum(values, self._low, out=values), self._high, out=values)

    def _info(self, com: tuple[float, float, float, float]) -> dict[str, Any]:
        sim = self.sim
        assert sim is not None
        fall = sim.fall
        return {"time": sim.time, "distance": com[0] - sim.start_x, "fall": fall.reason if fall is not None else None}

    def _show(self) -> None:
        """Draw the episode on the viser page (started on first use) and keep it at real time."""
        if self._view is None:
            from app.episode_view import EpisodeView  # lazily: biped imports no web code (docs/design.md)

            self._view = EpisodeView()
        sim = self.sim
        assert sim is not None
        self._view.draw(sim)
        ahead = self._started + sim.time - time.perf_counter()
        if ahead > 0.0:
            time.sleep(ahead)
