"""Foot-placement laws: where the swing foot lands, as p ahead of the CoM at touchdown (m).

One pure function per law. Every law sees the LIPM (h_c, g -> Tc) with step time
T and tau = T / Tc. What v_d means differs:
- `thesis`: v_d is the CoM speed wanted at the next touchdown (the peak of a
  step); an ideal LIPM gait with touchdown speed 0.6 m/s averages about 0.54.
- every other law: v_d is the desired MEAN forward speed over a step.

The periodic LIPM gait with mean speed v has step length s = v T, starts each
step at x = -s/2 and touches down at x = +s/2 with speed
v_touch = (s/2) / (Tc tanh(tau/2)) (`touchdown_speed_for_mean`); its placement
is p* = s/2. The laws below differ in how they steer back to it.

`cop_offset` and `cop_end_state` are the ankle strategy: a centre-of-pressure
offset within the foot that takes out part of an error within the current step,
before the next placement (the regression law's on every ground, every law's on
stairs whose footholds are fixed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .clamp import clamp
from .lipm import lipm_state, lipm_state_cop, thesis_foot_placement


def touchdown_speed_for_mean(v_mean: float, T: float, Tc: float) -> float:
    """Touchdown speed (m/s) of the periodic LIPM gait whose mean speed is `v_mean`.

    v_touch = v_mean T / (2 Tc tanh(T / (2 Tc))), from x(T) = -x(0) = v_mean T / 2.
    """
    return v_mean * T / (2.0 * Tc * math.tanh(T / (2.0 * Tc)))


def thesis(v_s: float, v_d: float, T: float, Tc: float) -> float:
    """The thesis's law: p = Tc v_s coth(tau) - Tc v_d csch(tau) (section "Foot Placement").

    v_s is the LIPM-predicted speed at the coming touchdown and v_d the speed
    wanted at the touchdown after (touchdown speed, not mean speed). One-step
    deadbeat in the ideal LIPM.
    """
    return thesis_foot_placement(v_s, v_d, T, Tc)


def deadbeat(v_s: float, v_d: float, T: float, Tc: float) -> float:
    """LIPM deadbeat law for a mean speed v_d, on the measured (predicted) touchdown speed v_s.

    p = Tc v_s coth(tau) - Tc v* csch(tau) with v* = `touchdown_speed_for_mean`(v_d):
    the thesis's equation aimed at the touchdown speed of the periodic gait with
    mean speed v_d. In the ideal LIPM the next touchdown speed is v*, and from the
    step after the gait is periodic with mean v_d (Kajita et al. 2001 style
    LIPM step-to-step control).
    """
    return thesis_foot_placement(v_s, touchdown_speed_for_mean(v_d, T, Tc), T, Tc)


def raibert(v: float, v_d: float, T: float, k: float) -> float:
    """Raibert's heuristic p = v T/2 + k (v - v_d) (Raibert 1986, "Legged Robots That Balance").

    v is the mean forward speed of the current step (Raibert used the average
    speed over stance), T/2 the half stance time, k (s) the feedback gain. In the
    ideal LIPM the fixed point is v = v_d exactly; k = 0 is only marginally stable
    (a speed offset persists), 0 < k < 0.30 s is stable for the thesis's T and Tc,
    and about 0.03 s converges fastest there (both eigenvalues near 0.67).
    """
    return v * T / 2.0 + k * (v - v_d)


def capture_point(v_s: float, v_d: float, T: float, Tc: float) -> float:
    """Capture point with the DCM offset: p = Tc v_s - b, b = v_d T / (exp(tau) - 1).

    The foot goes to the predicted capture point xi = x + Tc xdot at touchdown,
    minus the offset b that makes the divergent component of motion advance one
    step length L = v_d T per step (Englsberger et al. 2011; Pratt et al. 2006).
    In the ideal LIPM the DCM settles in one step and the CoM follows,
    converging geometrically (factor exp(-tau) per step).
    """
    return Tc * v_s - v_d * T / math.expm1(T / Tc)


@dataclass(frozen=True)
class StepModel:
    """Linear step-to-step model fitted by recursive least squares.

    Regressor phi = (v, p, 1): speed and foot placement at a touchdown. Outputs:
    the speed at the next touchdown and the mean speed of the step between,
    [v_next, v_mean] = theta @ phi. `P` is the RLS covariance. The controller
    feeds it in the law's own terms: v is the LIPM-predicted touchdown speed the
    law acted on and p its command, so landing errors and servo lag end up in
    the fitted intercepts c and f.
    """

    theta: np.ndarray  # 2 x 3
    P: np.ndarray  # 3 x 3


def lipm_step_model(T: float, Tc: float, prior: tuple[float, float, float]) -> StepModel:
    """The ideal LIPM's step map as the starting model; `prior` is the initial covariance diagonal.

    From x(0) = -p, xdot(0) = v: v_next = cosh(tau) v - sinh(tau)/Tc p, and the
    mean speed (x(T) - x(0)) / T = Tc sinh(tau)/T v + (1 - cosh(tau))/T p.
    """
    c, s = math.cosh(T / Tc), math.sinh(T / Tc)
    theta = np.array([[c, -s / Tc, 0.0], [Tc * s / T, (1.0 - c) / T, 0.0]])
    return StepModel(theta=theta, P=np.diag(prior))


def rls_update(
    model: StepModel,
    v: float,
    p: float,
    v_next: float,
    v_mean: float,
    forgetting: float,
    clip: float,
    trace_max: float,
    keep_outlier: bool = False,
) -> StepModel:
    """One recursive-least-squares step with exponential forgetting (Ljung 1987).

    K = P phi / (lambda + phi' P phi); theta += e K' with the residual
    e = y - theta phi clipped to +-`clip`; P = (P - K phi' P) / lambda, scaled down
    if its trace exceeds `trace_max` (bounds covariance wind-up while the gait
    repeats and excites nothing new). A step whose residual exceeds 2 `clip` is
    skipped unless `keep_outlier`: a push and the steps that take it out are
    disturbances, not the map, and learning from them shifts the gait the law aims
    at for many steps after; the caller keeps an outlier that persists (a bias).
    """
    phi = np.array([v, p, 1.0])
    error = rls_residual(model, v, p, v_next, v_mean)
    if np.abs(error).max() > 2.0 * clip and not keep_outlier:
        return model
    Pphi = model.P @ phi
    gain = Pphi / (forgetting + phi @ Pphi)
    theta = model.theta + np.outer(np.clip(error, -clip, clip), gain)
    P = (model.P - np.outer(gain, Pphi)) / forgetting
    trace = float(np.trace(P))
    if trace > trace_max:
        P *= trace_max / trace
    return StepModel(theta=theta, P=P)


def rls_residual(model: StepModel, v: float, p: float, v_next: float, v_mean: float) -> np.ndarray:
    """e = y - theta phi, y = (v_next, v_mean), phi = (v, p, 1): what the model got wrong of one step."""
    return np.array([v_next, v_mean]) - model.theta @ np.array([v, p, 1.0])


def periodic_speed(model: StepModel, v_d: float, b_max: float) -> float:
    """Touchdown speed v* of the fitted model's periodic gait with mean speed v_d.

    With v_next = a v + b p + c and v_mean = d v + e p + f (b held at or below
    `b_max`), (v*, p*) solves v* = a v* + b p* + c and v_d = d v* + e p* + f.
    """
    (a, b, c), (d, e, f) = model.theta.tolist()
    b = min(b, b_max)
    return (c * e + b * (v_d - f)) / ((1.0 - a) * e + b * d)


def cop_offset(v_end: float, v_target: float, T: float, Tc: float, u_max: float, efficiency: float) -> float:
    """Ankle strategy: the CoP offset u (m, + forward of the ankle) that takes v_end - v_target out within the step.

    With the centre of pressure held u ahead of the stance ankle, the LIPM runs
    xddot = (x - u) / Tc^2 (Kajita et al. 2003, the ZMP form of the LIPM), so the
    end-of-step speed falls by u sinh(tau) / Tc; of that the robot delivers the
    share `efficiency` (`cop_end_state`). u = (v_end - v_target) Tc / (efficiency sinh(tau)),
    held within +-`u_max`, a share of the foot's half length (Stephens 2007,
    "Humanoid push recovery": ankle strategy before the stepping strategy).
    """
    u = (v_end - v_target) * Tc / (efficiency * math.sinh(T / Tc))
    return clamp(u, -u_max, u_max)


def cop_end_state(x0: float, xdot0: float, T: float, Tc: float, u: float, efficiency: float) -> tuple[float, float]:
    """Predicted end-of-step (x, xdot) under a stance reference with CoP offset u.

    The LIPM without the offset, moved by `efficiency` times the change the
    offset makes in the ideal LIPM: the stance servo follows the offset
    reference only in part.
    """
    x_free, v_free = lipm_state(x0, xdot0, T, Tc)
    x_cop, v_cop = lipm_state_cop(x0, xdot0, T, Tc, u)
    return x_free + efficiency * (x_cop - x_free), v_free + efficiency * (v_cop - v_free)


def regression(model: StepModel, v_s: float, v_d: float, b_max: float, dv_max: float = math.inf) -> float:
    """Online-regression law (You et al. 2015, the thesis's future work) on the fitted step map.

    With v_next = a v + b p + c, the law places p = (v_next - a v_s - c) / b with
    the next touchdown speed v_next = v* of the periodic gait (`periodic_speed`),
    held within v_s +- `dv_max` (m/s): a large error, such as a push leaves, is
    corrected over several steps, whose placements stay nearer the gait's, where
    the fitted (linear) map is closer to the robot's. While |v* - v_s| <= dv_max,
    and always with the default dv_max = inf, the LIPM's starting model makes
    this exactly `deadbeat`. b is held at or below `b_max` (< 0) so that a poor
    fit cannot flip or null the law's sign.
    """
    (a, b, c), _ = model.theta.tolist()
    b = min(b, b_max)
    v_star = periodic_speed(model, v_d, b_max)
    v_next = clamp(v_star, v_s - dv_max, v_s + dv_max)
    return (v_next - a * v_s - c) / b
