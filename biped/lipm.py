"""The Linear Inverted Pendulum Model (LIPM) in closed form.

Thesis, chapter "Methodology and Modelling", section "LIP Model for a Bipedal
Robot" (after Kajita and Tani): a point mass at constant height h_c over a
massless leg, x measured from the stance foot, obeys xddot = (g / h_c) x.
"""

from __future__ import annotations

import math


def time_constant(h_c: float, g: float) -> float:
    """Tc = sqrt(h_c / g) (s), the LIPM time constant (thesis eq. for T_c)."""
    return math.sqrt(h_c / g)


def lipm_state(x0: float, xdot0: float, t: float, Tc: float) -> tuple[float, float]:
    """(x(t), xdot(t)) of the LIPM from (x(0), xdot(0)) (thesis eqs. x_t and x_t_speed).

    x(t) = x(0) cosh(t/Tc) + Tc xdot(0) sinh(t/Tc);
    xdot(t) = x(0)/Tc sinh(t/Tc) + xdot(0) cosh(t/Tc).
    """
    c, s = math.cosh(t / Tc), math.sinh(t / Tc)
    return x0 * c + Tc * xdot0 * s, x0 / Tc * s + xdot0 * c


def lipm_state_cop(x0: float, xdot0: float, t: float, Tc: float, u: float) -> tuple[float, float]:
    """(x(t), xdot(t)) of the LIPM with its centre of pressure u ahead of the ankle (Kajita et al. 2003).

    xddot = (x - u) / Tc^2, the ZMP form of the LIPM: `lipm_state` about x = u.
    """
    x, v = lipm_state(x0 - u, xdot0, t, Tc)
    return x + u, v


def thesis_foot_placement(v_s: float, v_e: float, T_step: float, Tc: float) -> float:
    """Foot placement p ahead of the CoM (m) (thesis, section "Foot Placement").

    p = Tc v_s coth(T/Tc) - Tc v_e csch(T/Tc), with v_s the CoM speed at the start
    of the next step and v_e the speed wanted at its end. It is the LIPM's one-step
    deadbeat law: from x(0) = -p, xdot(0) = v_s the pendulum reaches v_e after T_step.
    """
    tau = T_step / Tc
    return Tc * (v_s / math.tanh(tau) - v_e / math.sinh(tau))


def orbital_energy(x: float, xdot: float, h_c: float, g: float) -> float:
    """Orbital energy E = xdot^2 / 2 - g x^2 / (2 h_c) (J/kg), constant in an ideal stance.

    Kajita's orbital energy (thesis, section "3D Linear Inverted Pendulum") for one axis.
    """
    return 0.5 * xdot * xdot - 0.5 * g * x * x / h_c


def capture_point(x: float, xdot: float, Tc: float) -> float:
    """Instantaneous capture point xi = x + Tc xdot (m from the stance foot).

    Pratt et al. 2006 / Englsberger et al. 2011 (divergent component of motion): a
    foot placed there brings the LIPM to rest over it.
    """
    return x + Tc * xdot
