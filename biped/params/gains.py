"""The gains tuned where the thesis's do not walk: for Box2D's speed motor and for point feet.

Each set is tuned by a script named with it, as the thesis tuned its own gains in its
environment (l. 996); `motor_gains` picks the set for a robot version, motor and law.
"""

from __future__ import annotations

from .schema import PARAM_SPECS
from .versions import thesis_gains

# The gains of the thesis's controller for Box2D's speed motor at 50 Hz, on the final robot
# (the earlier versions get them scaled by their own thesis gains, `motor_gains`): tuned in
# Box2D by `python scripts/tune_box2d_gains.py` (40 generations, seed 1).
# With this motor K_p is in (rad/s)/rad and K_d is a pure number (u is a target speed).
BOX2D_SPEED_GAINS: dict[str, float] = {
    "kp_hip": 5.0,
    "kd_hip": 0.00062,
    "kp_knee": 11.0,
    "kd_knee": 0.055,
    "kp_ankle": 4.1,
    "kd_ankle": 0.0037,
    "a": 1.0,
    "kp_posture": 0.03,
    "kd_posture": 0.2,
}

# The same for the version without ankle control (its feet held, the ankle at the heel), where the
# final robot's gains, scaled, do not walk: tuned by `python scripts/tune_box2d_gains.py --robot
# feet-no-ankle-control` (40 generations, seed 1), as the thesis fine-tuned its hip for it (l. 1012).
BOX2D_SPEED_GAINS_HELD_FEET: dict[str, float] = {
    "kp_hip": 25.0,
    "kd_hip": 0.29,
    "kp_knee": 32.0,
    "kd_knee": 0.1,
    "a": 0.11,
    "kp_posture": 0.00067,
    "kd_posture": 0.064,
}

# The same for point feet under every law but the thesis's: searched with CMA-ES (`python
# scripts/tune_point_feet.py`: in log space, seed 1, two significant figures) under the default law
# from the scaled gains, the worst of five walks counting (x0 0.25 and 0.173, 0.05 m/s of noise,
# every K_p 20 % down and up), for 250 steps at the mean speed v_d (docs/experiments.md, "The robot
# versions without a driven ankle").
# The search raised the knee's K_p most (from 11).
# The thesis's law keeps the scaled gains: with them its point feet fall within a few steps, as in
# the thesis, and with these at once.
BOX2D_SPEED_GAINS_POINT_FEET: dict[str, float] = {
    "kp_hip": 15.0,
    "kd_hip": 0.033,
    "kp_knee": 49.0,
    "kd_knee": 0.078,
    "a": 0.39,
    "kp_posture": 0.04,
    "kd_posture": 0.29,
}

# The same for point feet on pymunk's torque motor, where the thesis's gains throw them over at step 0
# (the swing knee's K_p 200 rings the light shin and kicks the point off the ground, docs/experiments.md):
# `python scripts/tune_point_feet.py --engine pymunk --generations 12`, five walks of 60 steps.
TORQUE_GAINS_POINT_FEET: dict[str, float] = {
    "kp_hip": 21.0,
    "kd_hip": 1.4,
    "kp_knee": 88.0,
    "kd_knee": 2.4,
    "a": 0.098,
    "kp_posture": 0.8,
    "kd_posture": 0.11,
}

_JOINT_GAINS = ("hip", "knee", "ankle")
MOTOR_GAIN_UNITS: dict[str, dict[str, str]] = {
    "box2d-speed": {**{f"kp_{j}": "(rad/s)/rad" for j in _JOINT_GAINS}, **{f"kd_{j}": "-" for j in _JOINT_GAINS}},
    "box2d": {**{f"kp_{j}": "1/rad" for j in _JOINT_GAINS}, **{f"kd_{j}": "s/rad" for j in _JOINT_GAINS}},
}
"""The joint gains' units on BipedalWalker's motors: the speed motor's PD output is a target speed (rad/s),
the torque-cap motor's an action whose size, clipped to 1, scales the torque cap (a pure number)."""

# The gains that go with a joint motor where they are not the thesis's (`resolution.profile_defaults`).
MOTOR_GAINS: dict[str, dict[str, float]] = {"box2d-speed": BOX2D_SPEED_GAINS}
VERSION_MOTOR_GAINS: dict[tuple[str, str], dict[str, float]] = {
    ("feet-no-ankle-control", "box2d-speed"): BOX2D_SPEED_GAINS_HELD_FEET
}
"""A robot version's own gains for a motor (by version and motor), where the scaled ones do not walk it."""
LAW_VERSION_MOTOR_GAINS: dict[tuple[str, str], dict[str, float]] = {
    ("point-feet", "box2d-speed"): BOX2D_SPEED_GAINS_POINT_FEET,
    ("point-feet", "torque"): TORQUE_GAINS_POINT_FEET,
}
"""The same under every law but the thesis's (`motor_gains`), which keeps the thesis's version as it was."""


def motor_gains(variant: str, motor: str, strategy: str = PARAM_SPECS["strategy"].default) -> dict[str, float]:
    """The gains tuned for `motor` for one robot version: its own (`VERSION_MOTOR_GAINS`, and under a law
    other than `thesis` `LAW_VERSION_MOTOR_GAINS`), else the final robot's.

    The final robot's (`MOTOR_GAINS`) are each scaled by the version's thesis gain over the
    final robot's, as the thesis retuned its hip K_p per version (100.5 with point feet,
    45.5 without ankle control, 48.5 on the final robot), to three significant figures; a
    gain the version does not use (0 in the thesis) stays 0.
    """
    if strategy != "thesis" and (variant, motor) in LAW_VERSION_MOTOR_GAINS:
        return dict(LAW_VERSION_MOTOR_GAINS[variant, motor])
    if (variant, motor) in VERSION_MOTOR_GAINS:
        return dict(VERSION_MOTOR_GAINS[variant, motor])
    own, final = thesis_gains(variant), thesis_gains("feet-ankle-control")
    tuned = MOTOR_GAINS.get(motor, {})
    return {name: float(f"{value * own[name] / final[name]:.3g}") for name, value in tuned.items()}
