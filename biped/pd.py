"""Joint PD control on a low-pass-filtered velocity, the posture PD and the motor models.

Thesis, sections "PD Controllers", "Upright Posture PD Control" and "Low-Pass Filter".
"""

from __future__ import annotations

import math
from collections.abc import Callable

from .params import GainParams


def joint_gains(gains: GainParams, ankles: bool) -> tuple[list[float], list[float]]:
    """(K_p, K_d) of the six joints in JOINTS order, both legs alike; 0 at the ankles unless a servo drives them."""
    kp_ankle, kd_ankle = (gains.kp_ankle, gains.kd_ankle) if ankles else (0.0, 0.0)
    return [gains.kp_hip, gains.kp_knee, kp_ankle] * 2, [gains.kd_hip, gains.kd_knee, kd_ankle] * 2


def low_pass(previous: float, measured: float, a: float) -> float:
    """One step of the thesis's filter a / (s + a) in discrete form: y += a (u - y).

    Applied once per physics step (the discretisation is a decision: docs/design.md).
    """
    return previous + a * (measured - previous)


def pd_output(kp: float, kd: float, q_d: float, q: float, qdot_filtered: float) -> float:
    """u = K_p (q_d - q) - K_d qdot_f (thesis eqs. pd_equation and filter_equation)."""
    return kp * (q_d - q) - kd * qdot_filtered


def preload(torque: float, kp: float) -> float:
    """Delta q = tau / K_p: the reference offset whose steady PD output is the torque tau the joint carries.

    A PD alone carries a load only by deflecting from its reference by tau / K_p; the
    offset is the load's feed-forward, PD control with gravity compensation (Takegaki and
    Arimoto 1981, "A new feedback method for dynamic control of manipulators"). 0 when K_p is 0.
    """
    return torque / kp if kp > 0.0 else 0.0


def torque_motor(u: float, tau_max: float) -> float:
    """Direct joint torque: tau = clip(u, -tau_max, tau_max) (N m)."""
    if u > tau_max:
        return tau_max
    return -tau_max if u < -tau_max else u


def box2d_motor(u: float, omega_max: float, tau_max: float) -> tuple[float, float]:
    """Gymnasium BipedalWalker's motor: (target speed, torque cap) from the action u.

    The sign of u picks full joint speed omega_max as the motor's target speed; |u|
    clipped to 1 scales the torque cap tau_max. The thesis ran its PD output through it.
    """
    return math.copysign(omega_max, u), min(abs(u), 1.0) * tau_max


def box2d_speed_motor(u: float, omega_max: float, tau_max: float) -> tuple[float, float]:
    """Gymnasium BipedalWalker's `control_speed` motor: (target speed, torque cap) from u.

    u, clipped to +-omega_max, is the motor's target speed (rad/s); the torque cap is
    tau_max. The engine's motor then works out the torque that reaches it.
    """
    return max(-omega_max, min(omega_max, u)), tau_max


SPEED_MOTORS: dict[str, Callable[[float, float, float], tuple[float, float]]] = {
    "box2d": box2d_motor,
    "box2d-speed": box2d_speed_motor,
}
"""The motor models that drive an engine's joint motor (target speed, torque cap), by `sim.motor` name."""


def posture_rate(kp: float, kd: float, theta_d: float, theta: float, theta_dot: float) -> float:
    """omega_d = K_p (theta_d - theta) - K_d thetadot (thesis eq. torso_equation), rad/s.

    Integrated into the stance hip's desired angle: q_hip = q_hip_IK + sum(omega_d dt)
    (thesis eq. angular_desired). theta is the torso's forward lean.
    """
    return kp * (theta_d - theta) - kd * theta_dot
