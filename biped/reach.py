"""What the robot can physically do: the hip height, step length and step time its legs allow.

A setting outside these limits is not a controller's failure: the leg cannot reach
(h_c, step length) or the motors cannot swing the leg in time (T_step). `limits`
names each one in a line a student can read. The bounds and why: docs/design.md,
"What the robot cannot do".
"""

from __future__ import annotations

import math
from functools import lru_cache

from .kinematics import leg_ik
from .params import Params
from .pd import SPEED_MOTORS
from .robot import sole_height
from .swing import pta_x, pta_z

KNEE_BEND_MIN = 0.3  # rad, the least knee bend a stance leg keeps, so that the IK and the knee can still act
SWING_SAMPLES = 60  # samples of the nominal swing whose joint rates are checked


def leg_length(l_thigh: float, l_shin: float, knee_bend: float) -> float:
    """Hip-to-ankle distance (m) with the knee bent by `knee_bend` (rad): the cosine rule on thigh and shin."""
    return math.sqrt(l_thigh**2 + l_shin**2 + 2.0 * l_thigh * l_shin * math.cos(knee_bend))


def hip_height_max(params: Params) -> float:
    """Highest h_c (m) at which the stance knee keeps KNEE_BEND_MIN with the ankle under the hip."""
    r = params.robot
    return sole_height(params) + leg_length(r.thigh_l, r.shin_l, KNEE_BEND_MIN)


def half_step_max(params: Params, h_c: float) -> float:
    """Farthest the ankle may be ahead of or behind the hip (m) at height h_c, the knee bent KNEE_BEND_MIN.

    r = sqrt(d_max^2 - (h_c - h_f)^2), the leg's reach at that height (0 above `hip_height_max`).
    """
    r = params.robot
    d_max = leg_length(r.thigh_l, r.shin_l, KNEE_BEND_MIN)
    return math.sqrt(max(d_max**2 - (h_c - sole_height(params)) ** 2, 0.0))


def swing_joint_rates(params: Params) -> tuple[float, float]:
    """Peak hip and knee rates (rad/s) of the nominal swing: the PTA from one step behind to one ahead.

    The periodic gait of mean speed v_d has step length s = v_d T_step: relative to
    the hip the swing ankle moves from -s/2 to +s/2 while it lifts z_fm and lands,
    with the stance foot and the hip on level ground (thesis, "Foot Trajectory").
    """
    r, g = params.robot, params.gait
    s, T, h_f = abs(g.v_d) * g.T_step, g.T_step, sole_height(params)
    hip_rate = knee_rate = 0.0
    last: tuple[float, float] | None = None
    dt = T / SWING_SAMPLES
    for i in range(SWING_SAMPLES + 1):
        t = i * dt
        x, _ = pta_x(t, -s / 2.0, s / 2.0, T)
        z, _ = pta_z(t, 0.0, g.z_fm, 0.0, g.T_m, T)
        leg = leg_ik(x, z + h_f - g.h_c, r.thigh_l, r.shin_l)
        angles = (leg.thigh, leg.shin - leg.thigh)
        if last is not None:
            hip_rate = max(hip_rate, abs(angles[0] - last[0]) / dt)
            knee_rate = max(knee_rate, abs(angles[1] - last[1]) / dt)
        last = angles
    return hip_rate, knee_rate


@lru_cache(maxsize=1024)
def limits(params: Params) -> tuple[str, ...]:
    """One line for each thing the gait asks of the robot that its legs or motors cannot do; () if none.

    The swing's joint rates are checked against omega on the motors that cap a joint's
    speed (BipedalWalker's, `pd.SPEED_MOTORS`); the torque motor has no such cap.
    Remembered by parameters: the app asks it for every status update.
    """
    g, r = params.gait, params.robot
    top = hip_height_max(params)
    if g.h_c > top:
        return (f"h_c {g.h_c:.2f} m is above what the leg reaches with a bent knee ({top:.2f} m)",)
    out = []
    half, reach = abs(g.v_d) * g.T_step / 2.0, half_step_max(params, g.h_c)
    if half > reach:
        v_max = 2.0 * reach / g.T_step
        out.append(
            f"v_d {abs(g.v_d):.2f} m/s needs steps of {2 * half:.2f} m; at h_c {g.h_c:.2f} m the leg reaches"
            f" {2 * reach:.2f} m in T_step {g.T_step:.2f} s (at most {v_max:.2f} m/s)"
        )
    if params.sim.motor not in SPEED_MOTORS:  # the torque motor turns a joint as fast as its torque can
        return tuple(out)
    rates = zip(("hip", "knee"), swing_joint_rates(params), (r.omega_hip, r.omega_knee))
    name, rate, limit = max(rates, key=lambda joint: joint[1] / joint[2])
    if rate > limit:
        out.append(
            f"T_step {g.T_step:.2f} s is too short for the swing: the {name} would turn at {rate:.1f} rad/s,"
            f" its motor at most {limit:g}"
        )
    return tuple(out)
