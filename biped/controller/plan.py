"""What the walking controller measures (`Observation`) and the plan of its current step (`StepPlan`)."""

from __future__ import annotations

from dataclasses import dataclass

from ..laws import Law
from ..params import GaitParams


@dataclass(slots=True)
class Observation:
    """What the controller measures, in world coordinates (m, m/s, rad, rad/s). Not frozen: one is built every
    tick (docs/design.md, "The control tick's cost")."""

    t: float
    hip: tuple[float, float]  # torso centre (x, z)
    hip_velocity: tuple[float, float]
    torso_angle: float  # counter-clockwise; the forward lean theta is -torso_angle
    ankles: tuple[tuple[float, float], tuple[float, float]]  # (x, z) of each leg's ankle, LEGS order
    contacts: tuple[bool, bool] = (False, False)  # each leg's foot touches the ground, LEGS order


@dataclass(frozen=True, slots=True)
class StepPlan:
    """The LIPM and swing plan of the current step, in world x (m) and relative time (s)."""

    stance: int  # index into LEGS
    t_start: float
    stance_x: float  # world x of the stance ankle
    x0: float  # LIPM initial state, hip relative to the stance ankle
    xdot0: float
    x_fs: float  # swing ankle start, relative to the stance ankle
    z_fs: float  # swing sole lift at the start
    x_fe: float  # swing ankle target, relative to the stance ankle
    p: float  # commanded placement of the swing ankle ahead of the hip at the step's end
    v_s: float  # predicted hip speed at the step's end (`Controller._aim`), the law's input for p
    gait: GaitParams  # h_c, T_step and strategy frozen for this step
    law: Law  # the foot-placement law of `gait.strategy`, resolved once a step
    Tc: float
    hip_x: float  # measured world x of the hip at the step's start
    placed: tuple[float, float]  # (v_s, p) of the step that placed the stance foot; nan for the first
    u: float = 0.0  # CoP offset ahead of the stance ankle the LIPM reference assumes (regression only)
    ground_s: float = 0.0  # ground height under the stance ankle (m)
    ground_e: float = 0.0  # ground height under the swing target (m)
    k: float = 0.0  # slope of the constraint line z = ground_s + h_c + k (x - stance_x) the hip follows
    z_peak: float = 0.0  # world height of the swing sole's PTA peak (m): z_fm above the highest ground it passes
    tilt_s: float = 0.0  # ground angle under the stance foot (rad, counter-clockwise): the foot lies flat on it
    tilt_e: float = 0.0  # ground angle under the swing target (rad)
    z_off: float = 0.0  # hip height measured at the step's start above the constraint line there (m)
