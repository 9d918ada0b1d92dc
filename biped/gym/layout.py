"""The environment's parameters, and the layout of its observations and actions.

Observation, one float32 vector (`observation_names` gives each entry's name and unit):
the driven joints' angles (rad) and rates (rad/s), the torso's forward pitch (rad) and
its rate (rad/s), each foot's ground contact (0 or 1), the whole-body CoM velocity
vx, vz (m/s) and the ground's height (m) at `ahead` points `ahead_spacing` apart in
front of the hip, relative to the ground under it. Action: one entry in [-1, 1] per
driven joint, a torque (times `torque_scale`) or a PD target (over `TARGET_RANGES`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..params import Params
from ..robot import JOINTS, ankles_controlled, has_feet

ACTIONS: tuple[str, ...] = ("torque", "pd")

TARGET_RANGES: dict[str, tuple[float, float]] = {"hip": (-1.5, 1.5), "knee": (-2.9, 0.0), "ankle": (-1.5, 1.5)}
"""The joint angles (rad) that the PD-target action spans from -1 to 1; the knee's is its joint limit."""
RATE_LIMIT = 100.0  # rad/s, the observation's bound on a joint or torso rate (clipped beyond)
SPEED_LIMIT = 50.0  # m/s, the observation's bound on the CoM's velocity: `engines.bodies.MAX_SPEED`, a blow-up beyond
HEIGHT_LIMIT = 10.0  # m, the observation's bound on a ground height ahead


def _f(default: Any, unit: str, doc: str) -> Any:
    return field(default=default, metadata={"unit": unit, "doc": doc})


@dataclass(frozen=True)
class EnvParams:
    """BipedLab-v0's own parameters: action, episode, observation and reward (BipedalWalker's shape)."""

    action: str = _f("torque", "-", "torque: joint torques; pd: PD targets servoed at the physics rate")
    torque_scale: float = _f(10.0, "N m", "the joint torque of action 1 (torque action)")
    time_limit: float = _f(32.0, "s", "simulated time after which an episode is truncated (BipedalWalker: 1600 ticks)")
    init_noise: float = _f(0.05, "m/s", "std. dev. of the seeded noise on xdot(0), drawn at every reset")
    ahead: int = _f(10, "-", "ground heights observed ahead of the hip (BipedalWalker: 10 lidar rays)")
    ahead_spacing: float = _f(0.2, "m", "distance between the ground heights observed")
    progress: float = _f(130.0 / 30.0, "1/m", "reward per metre of forward CoM travel (BipedalWalker's 130/SCALE)")
    posture: float = _f(5.0, "1/rad", "cost per radian of torso pitch, in the potential (BipedalWalker's 5)")
    torque_cost: float = _f(0.028, "1/(joint 20 ms)", "cost of a joint at full torque for 1/50 s (BipedalWalker's)")
    fall: float = _f(-100.0, "-", "the reward of the tick that falls (BipedalWalker's -100)")


def driven_joints(params: Params) -> list[int]:
    """Indices (JOINTS order) of the joints a servo drives: hips and knees, and the ankles of the final robot."""
    return [i for i, name in enumerate(JOINTS) if not name.endswith("ankle") or ankles_controlled(params)]


def observation_names(params: Params, env: EnvParams) -> list[tuple[str, str]]:
    """(name, unit) of every observation entry, in order."""
    joints = [JOINTS[i] for i in driven_joints(params)]
    contacts = "foot" if has_feet(params) else "point foot"
    return [
        *((f"{j} angle", "rad") for j in joints),
        *((f"{j} rate", "rad/s") for j in joints),
        ("torso pitch (forward lean)", "rad"),
        ("torso pitch rate", "rad/s"),
        (f"left {contacts} contact", "0/1"),
        (f"right {contacts} contact", "0/1"),
        ("CoM velocity x", "m/s"),
        ("CoM velocity z", "m/s"),
        *((f"ground height {env.ahead_spacing * (k + 1):g} m ahead", "m") for k in range(env.ahead)),
    ]


def observation_bounds(params: Params, env: EnvParams) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of the observation space: angles within +-pi, rates, speeds and heights within their limits."""
    n = len(driven_joints(params))
    high = np.array(
        [math.pi] * n + [RATE_LIMIT] * n + [math.pi, RATE_LIMIT, 1.0, 1.0, SPEED_LIMIT, SPEED_LIMIT]
        + [HEIGHT_LIMIT] * env.ahead,
        dtype=np.float32,
    )  # fmt: skip
    low = -high
    low[2 * n + 2 : 2 * n + 4] = 0.0
    return low, high


def target_ranges(params: Params) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) joint angle (rad) of each driven joint's PD target."""
    ranges = [TARGET_RANGES[JOINTS[i].split("_")[1]] for i in driven_joints(params)]
    return np.array([lo for lo, _ in ranges]), np.array([hi for _, hi in ranges])


def wrap(angle: float) -> float:
    """The angle within [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
