"""The foot-placement laws as objects, one per `strategy`: what each predicts, where it steps, what v_d means.

The equations are `biped.placement`'s; a law object carries what the controller
asks of a law once a step: the speed its LIPM prediction starts from, the
touchdown speed it aims at, the placement p, whether p is clamped to p_max,
whether it moves the stance CoP (the ankle strategy), and what `swing_ik` and
`posture_reset` mean for it when they are "auto". Decisions: docs/design.md,
"The walking controller".
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from . import placement
from .clamp import clamp
from .placement import StepModel


@dataclass(frozen=True)
class AnkleStrategy:
    """The stance reference's CoP offset u within the foot (`placement.cop_offset`, `placement.cop_end_state`)."""

    u_max: float = 0.12  # m, largest offset either way: `edge` inside the final robot's sole (0.19 each way)
    edge: float = 0.07  # m, how far inside the sole's ends the offset stays
    efficiency: float = 0.75  # share of the offset's ideal LIPM speed change the robot delivers

    def torque(self, u: float, weight: float) -> float:
        """The stance ankle's torque (N m, the joint's sign) that puts the CoP u ahead of the ankle.

        The ground carries the robot's weight W (N) at the CoP, so the ankle holds the foot
        against W u: tau = -W u (the ZMP's definition, Vukobratovic and Borovac 2004; measured
        against it in docs/design.md).
        """
        return -weight * u

    def shift(
        self, x0: float, xdot0: float, v_end: float, v_target: float, T: float, Tc: float, sole: tuple[float, float]
    ) -> tuple[float, float, float]:
        """(u, x_end, v_end): the offset that takes v_end - v_target out within a step of T, and the new end state.

        `sole` is how far the sole reaches behind and ahead of the ankle (m): the offset stays
        `edge` inside it, and at the ankle where the sole does not reach that far (point feet).
        """
        back, front = sole
        u = placement.cop_offset(v_end, v_target, T, Tc, self.u_max, self.efficiency)
        u = clamp(u, min(0.0, self.edge - back), max(0.0, front - self.edge))
        return (u, *placement.cop_end_state(x0, xdot0, T, Tc, u, self.efficiency))


ANKLE = AnkleStrategy()
PRELOADED_ANKLE = AnkleStrategy(efficiency=1.0)
"""The ankle strategy with the stance ankle preloaded by its torque (`Law.preloads_ankle`): the PD no longer
deflects under the CoP's load, and the offset delivers the LIPM's whole speed change (docs/design.md)."""


@dataclass(frozen=True)
class Aim:
    """What a law sees of a step: its hand-over, its durations and the speed wanted."""

    x0: float  # m, hip from the stance ankle at the step's start
    x_end: float  # m, predicted at the step's end
    v_end: float  # m/s, predicted touchdown speed
    v_d: float  # m/s, the speed wanted, in the law's meaning
    T: float  # s, T_step
    T_now: float  # s, this step's duration (T_step but on stairs)
    Tc: float  # s, LIPM time constant


@dataclass(frozen=True, kw_only=True)
class Law:
    """A foot-placement law; by default v_d is the mean speed of a step, p is clamped, "auto" means measured."""

    name: str
    v_d_is_touchdown: bool = False  # v_d is the touchdown (peak) speed, not the mean speed
    clamped: bool = True  # |p| held to p_max, a step the legs can make
    uses_ankle: bool = False  # the stance reference moves its CoP (`ANKLE`) on every ground
    preloads_ankle: bool = False  # the stance ankle's reference carries the CoP's torque (`PRELOADED_ANKLE`)
    swing_ik: str = "measured"  # what swing_ik = "auto" means under this law
    eases_height: bool = True  # the hip's height reference starts a step where the hip is (`eased_offset`)
    cop_needs_ankle: bool = True  # the CoP offset stays at an ankle no servo drives (`Controller.cop_range`)
    reach_timed: bool = True  # steps end, and |p| stays, within the stance leg's reach (`Controller._reach_time`)
    axial_knee: bool = True  # the stance knee's K_p holds the leg's axial stiffness (`controller.axial_gain_scale`)
    posture_reset: str = "exchange"  # what posture_reset = "auto" means under this law
    clears_risers: bool = True  # a stair foothold keeps its heel `_LANDING_LAG` off a riser behind (`Terrain.foothold`)
    capture_timed: bool = False  # a step is cut short, and planned again after a push, to keep p within p_max

    def start_speed(self, x0: float, xdot0: float, h_c: float) -> float:
        """The hand-over speed the LIPM prediction starts from."""
        return xdot0

    def touchdown_speed(self, v_d: float, T: float, Tc: float, model: StepModel) -> float:
        """The touchdown speed the law aims at (m/s)."""
        return v_d if self.v_d_is_touchdown else placement.touchdown_speed_for_mean(v_d, T, Tc)

    def place(self, aim: Aim, k_raibert: float, model: StepModel) -> float:
        """The placement p ahead of the predicted end of the step (m), unclamped."""
        raise NotImplementedError


@dataclass(frozen=True, kw_only=True)
class Closed(Law):
    """A law in closed form on the predicted touchdown speed: p = formula(v_s, v_d, T, Tc) (`biped.placement`)."""

    formula: Callable[[float, float, float, float], float]

    def place(self, aim: Aim, k_raibert: float, model: StepModel) -> float:
        """p from the formula."""
        return self.formula(aim.v_end, aim.v_d, aim.T, aim.Tc)


@dataclass(frozen=True, kw_only=True)
class Raibert(Law):
    """Raibert's heuristic on the step's predicted mean speed (`placement.raibert`)."""

    def place(self, aim: Aim, k_raibert: float, model: StepModel) -> float:
        """p = v T/2 + k (v - v_d), v the mean speed over the step."""
        return placement.raibert((aim.x_end - aim.x0) / aim.T_now, aim.v_d, aim.T, k_raibert)


@dataclass(frozen=True, kw_only=True)
class Regression(Law):
    """The online-regression law on the RLS step map (`placement.regression`), with the ankle strategy.

    Its prediction starts from the hand-over speed times cos(alpha) (`landing_speed_factor`)
    and it changes the touchdown speed by at most `dv_max` a step.
    """

    dv_max: float = 0.4  # m/s, largest change of touchdown speed one step is asked for
    b_min_fraction: float = 0.25  # the fitted dv_next/dp stays at least this share of the LIPM's

    def start_speed(self, x0: float, xdot0: float, h_c: float) -> float:
        """The hand-over speed times cos(alpha) (`landing_speed_factor`)."""
        return xdot0 * landing_speed_factor(x0, h_c)

    def b_max(self, T: float, Tc: float) -> float:
        """The bound on the fitted slope dv_next/dp (< 0)."""
        return -self.b_min_fraction * math.sinh(T / Tc) / Tc

    def touchdown_speed(self, v_d: float, T: float, Tc: float, model: StepModel) -> float:
        """The fitted model's periodic touchdown speed for the mean speed v_d (`placement.periodic_speed`)."""
        return placement.periodic_speed(model, v_d, self.b_max(T, Tc))

    def place(self, aim: Aim, k_raibert: float, model: StepModel) -> float:
        """p from the fitted step map, the touchdown speed moved by at most dv_max."""
        return placement.regression(model, aim.v_end, aim.v_d, self.b_max(aim.T, aim.Tc), self.dv_max)


def landing_speed_factor(x0: float, h_c: float) -> float:
    """cos(alpha), tan(alpha) = x0 / h_c: the share of the measured hand-over speed the LIPM starts from.

    The new stance foot lands x0 from under the hip, its LIPM leg at alpha from
    vertical, and its impact takes out part of the hip's speed, the more the
    longer the step. Chosen by measurement (docs/design.md, docs/experiments.md).
    """
    return h_c / math.hypot(h_c, x0)


LAWS: dict[str, Law] = {
    law.name: law
    for law in (
        Regression(name="regression", uses_ankle=True, preloads_ankle=True, capture_timed=True),
        Closed(
            name="thesis",
            formula=placement.thesis,
            v_d_is_touchdown=True,
            clamped=False,
            swing_ik="upright",
            posture_reset="never",
            eases_height=False,
            cop_needs_ankle=False,
            reach_timed=False,
            axial_knee=False,
            clears_risers=False,
        ),
        Closed(name="deadbeat", formula=placement.deadbeat),
        Raibert(name="raibert"),
        Closed(name="capture_point", formula=placement.capture_point),
    )
}


def law_for(strategy: str) -> Law:
    """The law object of a `strategy` parameter value."""
    return LAWS[strategy]
