"""The thesis's planar biped as data: segments, joints and the initial pose.

No physics here: `engines.pymunk` and `engines.box2d` turn this into an engine's bodies. Thesis, section
"Robot Structure and Parameters": a square torso with the hips at its centre,
thighs and shins of equal length joined by knees, and (in the later versions)
feet joined to the shins by ankles, six revolute joints in all. The point-feet
version has four joints and ends each shin in a small round tip.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .kinematics import LegAngles, leg_ik, segment_end
from .params import Params

LEGS: tuple[str, str] = ("left", "right")
JOINTS: tuple[str, ...] = ("left_hip", "left_knee", "left_ankle", "right_hip", "right_knee", "right_ankle")


@dataclass(frozen=True)
class Segment:
    """One rigid body: name, box size (along body x, along body z) in m and mass in kg."""

    name: str
    size: tuple[float, float]
    mass: float


def has_feet(params: Params) -> bool:
    """True for the versions with feet and ankles."""
    return params.variant != "point-feet"


def ankles_held(params: Params) -> bool:
    """True for the version whose feet are held at the fixed ankle angle xi (no ankle control)."""
    return params.variant == "feet-no-ankle-control"


def ankles_controlled(params: Params) -> bool:
    """True for the version whose ankles the joint servo drives (feet, not held)."""
    return has_feet(params) and not ankles_held(params)


def sole_height(params: Params) -> float:
    """h_f (m): height of the ankle (or of the shin's end) above a level sole."""
    return params.robot.foot_h if has_feet(params) else point_foot_radius(params)


def sole_reach(params: Params) -> tuple[float, float]:
    """How far the sole reaches behind and ahead of the ankle (m), along the foot; (0, 0) for point feet."""
    if not has_feet(params):
        return 0.0, 0.0
    r = params.robot
    return r.ankle_at * r.foot_l, (1.0 - r.ankle_at) * r.foot_l


def sole_centre(params: Params) -> float:
    """How far the sole's centre lies ahead of the ankle (m), along the foot."""
    back, front = sole_reach(params)
    return (front - back) / 2.0


def point_foot_radius(params: Params) -> float:
    """Radius (m) of the round tip that ends each shin of the point-feet robot."""
    return params.robot.shin_w / 2.0


def segments(params: Params) -> list[Segment]:
    """The robot's bodies, torso first, then thigh, shin (and foot) of each leg."""
    r = params.robot
    parts = [Segment("torso", (r.torso_l, r.torso_h), r.torso_m)]
    for leg in LEGS:
        parts.append(Segment(f"{leg}/thigh", (r.thigh_w, r.thigh_l), r.thigh_m))
        parts.append(Segment(f"{leg}/shin", (r.shin_w, r.shin_l), r.shin_m))
        if has_feet(params):
            parts.append(Segment(f"{leg}/foot", (r.foot_l, r.foot_h), r.foot_m))
    return parts


def body_sizes(params: Params) -> dict[str, tuple[float, float]]:
    """Box size (along body x, along body z) of every body by name (m)."""
    return {s.name: s.size for s in segments(params)}


def total_mass(params: Params) -> float:
    """Mass of the whole robot (kg)."""
    return sum(s.mass for s in segments(params))


@dataclass(frozen=True)
class Pose:
    """World pose of every segment: centre (x, z) and angle (rad, counter-clockwise)."""

    bodies: dict[str, tuple[float, float, float]]


def initial_pose(params: Params) -> Pose:
    """Standing start: both ankles at x = 0 (level soles, held feet at their angle), hip at (x0, h_c), torso upright.

    The thesis starts from (x(0), xdot(0)) = (x0, 0) with the CoM ahead of the
    support point so that gravity starts the walk; both legs take the stance
    leg's inverse-kinematics solution, so the feet stand side by side.
    """
    r = params.robot
    hip_x, hip_z = params.gait.x0, params.gait.h_c
    legs = leg_ik(-hip_x, -(hip_z - sole_height(params)), r.thigh_l, r.shin_l)
    bodies = {"torso": (hip_x, hip_z, 0.0)}
    for leg in LEGS:
        bodies.update(_leg_pose(params, leg, hip_x, hip_z, legs))
    return Pose(bodies)


def _leg_pose(
    params: Params, leg: str, hip_x: float, hip_z: float, angles: LegAngles
) -> dict[str, tuple[float, float, float]]:
    r = params.robot
    kx, kz = segment_end(hip_x, hip_z, angles.thigh, r.thigh_l)
    ax, az = segment_end(kx, kz, angles.shin, r.shin_l)
    pose = {
        f"{leg}/thigh": ((hip_x + kx) / 2, (hip_z + kz) / 2, angles.thigh),
        f"{leg}/shin": ((kx + ax) / 2, (kz + az) / 2, angles.shin),
    }
    if has_feet(params):
        foot = angles.shin + r.xi_fixed if ankles_held(params) else 0.0
        x, z = segment_end(ax, az, foot, r.foot_h / 2)
        ahead = sole_centre(params)
        pose[f"{leg}/foot"] = (x + ahead * math.cos(foot), z + ahead * math.sin(foot), foot)
    return pose
