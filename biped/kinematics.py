"""Planar leg kinematics: the thesis's inverse kinematics and its forward check.

Conventions (used throughout `biped`): x forward, z up. A segment's angle phi is
its counter-clockwise rotation from hanging straight down (the pymunk body angle),
so a thigh swung forward has phi > 0. A joint angle is child angle minus parent
angle: hip = phi_thigh - phi_torso, knee = phi_shin - phi_thigh (<= 0, the knee
cap forbids > 0), ankle = phi_foot - phi_shin. The torso's forward lean theta is
-phi_torso.

Thesis, section "Inverse Kinematics": the virtual leg from hip to ankle forms a
triangle with thigh and shin, solved by the cosine rule. The thesis assumes
thigh and shin of equal length L; the general two-link form below reduces to its
equations for equal lengths (base angle (pi - theta) / 2, hip angle
(pi - theta)/2 - arctan(x / (h_c - h_f))). Knees bend forward.

The ankle keeps the foot level and the swing ankle's height is measured from
the ground throughout: decisions in docs/design.md.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from .clamp import clamp


class LegAngles(NamedTuple):
    """Absolute segment angles (rad) of one leg and whether the target was reachable."""

    thigh: float
    shin: float
    reachable: bool


def leg_ik(dx: float, dz: float, l_thigh: float, l_shin: float) -> LegAngles:
    """Thigh and shin angles that put the ankle at (dx, dz) from the hip, knee forward.

    Cosine rule on the virtual leg d = |(dx, dz)| (thesis eqs. L_v1, theta_1, gamma_1).
    A target out of reach is clamped to the nearest reachable distance along the
    same direction and reported with reachable=False.
    """
    d = math.hypot(dx, dz)
    d_max, d_min = l_thigh + l_shin, abs(l_thigh - l_shin) + 1e-9
    reachable = d_min <= d <= d_max
    d = clamp(d, d_min, d_max)
    virtual = math.atan2(dx, -dz)
    thigh2, shin2, d2 = l_thigh**2, l_shin**2, d * d
    cos_hip = (thigh2 + d2 - shin2) / (2.0 * l_thigh * d)
    cos_knee = (thigh2 + shin2 - d2) / (2.0 * l_thigh * l_shin)
    hip_offset = math.acos(clamp(cos_hip, -1.0, 1.0))
    interior = math.acos(clamp(cos_knee, -1.0, 1.0))
    thigh = virtual + hip_offset
    return LegAngles(thigh, thigh - (math.pi - interior), reachable)


def extension_rate(l_thigh: float, l_shin: float, knee_bend: float) -> float:
    """|dd/dq| (m/rad): how fast the hip-to-ankle distance d changes with the knee's bend q.

    From the cosine rule d^2 = l1^2 + l2^2 + 2 l1 l2 cos q: |dd/dq| = l1 l2 sin q / d, the
    leg's Jacobian along its own axis; it vanishes as the knee straightens (q -> 0).
    """
    d = math.sqrt(l_thigh**2 + l_shin**2 + 2.0 * l_thigh * l_shin * math.cos(knee_bend))
    return l_thigh * l_shin * math.sin(knee_bend) / d


def segment_end(x: float, z: float, phi: float, length: float) -> tuple[float, float]:
    """The point `length` along a segment that hangs from (x, z) at angle phi (the convention above)."""
    return x + length * math.sin(phi), z - length * math.cos(phi)


def joint_angles(leg: LegAngles, torso_angle: float) -> tuple[float, float, float]:
    """(hip, knee, ankle) joint angles for absolute leg angles, a torso angle and a level foot."""
    return leg.thigh - torso_angle, leg.shin - leg.thigh, -leg.shin
