"""Swing-foot trajectory: the Polynomial Trajectory Algorithm (PTA).

Thesis, section "Foot Trajectory" (after Cuevas et al. 2010): cubic Hermite
segments with zero end velocities, one for x over the whole step and two for z
(lift to z_fm at T_m, then down to z_fe at T_step).
"""

from __future__ import annotations

from .clamp import clamp


def cubic_blend(s: float) -> tuple[float, float]:
    """(3 s^2 - 2 s^3, 6 s - 6 s^2): the cubic Hermite blend from 0 to 1 and its s-derivative.

    s is clamped to [0, 1], so the trajectory holds its end points outside the segment.
    """
    s = clamp(s, 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s), 6.0 * s * (1.0 - s)


def pta_x(t: float, x_fs: float, x_fe: float, T_step: float) -> tuple[float, float]:
    """(x_f(t), xdot_f(t)): x_f = x_fs + 3 (x_fe - x_fs) (t/T)^2 - 2 (x_fe - x_fs) (t/T)^3 (thesis PTA x)."""
    b, db = cubic_blend(t / T_step)
    return x_fs + (x_fe - x_fs) * b, (x_fe - x_fs) * db / T_step


def pta_z(t: float, z_fs: float, z_fm: float, z_fe: float, T_m: float, T_step: float) -> tuple[float, float]:
    """(z_f(t), zdot_f(t)): the thesis's two-segment PTA z, peak z_fm at T_m, z_fe at T_step."""
    if t <= T_m:
        b, db = cubic_blend(t / T_m)
        return z_fs + (z_fm - z_fs) * b, (z_fm - z_fs) * db / T_m
    span = T_step - T_m
    b, db = cubic_blend((t - T_m) / span)
    return z_fm + (z_fe - z_fm) * b, (z_fe - z_fm) * db / span
