"""The thesis's three-part walking controller as a plain object (no physics import).

Height: inverse kinematics keeps the hip at the LIPM height h_c. Forward speed:
the stance hip follows the LIPM reference x(t) of the current step, and the swing
foot follows the PTA trajectory to the foot placement p chosen by the strategy's
law (`biped.placement`). Balance: the upright posture PD's output is integrated
into the stance hip's desired angle (`posture_reset`). Joint PD on
low-pass-filtered velocity turns desired angles into motor commands (`servo`),
once per physics step.

Decisions where the thesis is silent or can be read two ways: docs/design.md,
"The walking controller".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from . import placement
from .kinematics import joint_angles, leg_ik
from .lipm import lipm_state, lipm_state_cop, time_constant
from .params import GaitParams, Params
from .pd import low_pass, pd_output, posture_rate
from .robot import LEGS, ankles_held, has_feet, sole_height
from .swing import pta_x, pta_z

_LAWS = {"thesis": placement.thesis, "deadbeat": placement.deadbeat, "capture_point": placement.capture_point}
_RLS_PRIOR = (1e-3, 1e-3, 1.0)  # initial covariance: LIPM slopes trusted, intercepts free
_RLS_CLIP = 0.1  # m/s, largest residual one step may feed the RLS (a push is not the map)
_RLS_TRACE_MAX = 10.0  # cap on the trace of the RLS covariance
_B_MIN_FRACTION = 0.25  # the regression law's dv_next/dp stays at least this share of the LIPM's
_DV_MAX = 0.4  # m/s, largest change of touchdown speed the regression law asks of one step
_U_MAX = 0.12  # m, largest CoP offset of the regression stance reference (the foot reaches 0.19 each way)
_COP_EFFICIENCY = 0.75  # share of the CoP offset's ideal LIPM speed change the robot delivers


def _landing_speed_factor(x0: float, h_c: float) -> float:
    """cos(alpha), tan(alpha) = x0 / h_c: the share of the measured hand-over speed the LIPM starts from.

    The new stance foot lands x0 from under the hip, its LIPM leg at alpha from
    vertical, and its impact takes out part of the hip's speed, the more the
    longer the step. Chosen by measurement (docs/design.md, docs/experiments.md).
    """
    return h_c / math.hypot(h_c, x0)


@dataclass(frozen=True, slots=True)
class Observation:
    """What the controller measures, in world coordinates (m, m/s, rad, rad/s)."""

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
    Tc: float
    hip_x: float  # measured world x of the hip at the step's start
    placed: tuple[float, float]  # (v_s, p) of the step that placed the stance foot; nan for the first
    u: float = 0.0  # CoP offset ahead of the stance ankle the LIPM reference assumes (regression only)


class Controller:
    """Maps observations and parameters to joint targets (each control tick) and motor commands.

    Readable state: `plan_` (the current StepPlan), `phase` (s into the step),
    `steps`, `q_des`, `kp`, `kd`, `rates` (the servo's filtered rates), `model` (the regression law's fitted StepModel).
    """

    def __init__(self, params: Params, obs: Observation) -> None:
        self.params = params
        self.ankles = has_feet(params) and not ankles_held(params)
        self.kp = self.kd = (0.0,) * 6  # joint PD gains of this tick (JOINTS order)
        self.q_des = [0.0] * 6
        self.rates = [0.0] * 7  # filtered joint rates (JOINTS order) and torso rate
        self.posture = 0.0  # accumulated stance-hip correction (rad)
        self.ik_reachable = True
        self.steps = 0
        self.phase = 0.0
        self.torso_angle = obs.torso_angle
        self.model = self._lipm_model(params.gait)
        self.plan_ = self._first_plan(obs)

    # -- planning, once a control tick -------------------------------------------------
    def update(self, obs: Observation, params: Params, dt: float) -> bool:
        """Recompute the joint targets for the next `dt` seconds; True when the legs were exchanged."""
        self.params = params
        g = params.gains
        ankle = (g.kp_ankle, g.kd_ankle) if self.ankles else (0.0, 0.0)
        self.kp = (g.kp_hip, g.kp_knee, ankle[0]) * 2
        self.kd = (g.kd_hip, g.kd_knee, ankle[1]) * 2
        exchanged = False
        if self._exchange_due(obs):
            self._learn(obs)
            self.plan_ = self._next_plan(obs)
            self.steps += 1
            self.phase = 0.0
            if self._posture_resets():
                self.posture = 0.0
            exchanged = True
        plan = self.plan_
        x_ref, _ = lipm_state_cop(plan.x0, plan.xdot0, self.phase, plan.Tc, plan.u)
        theta, theta_dot = -obs.torso_angle, -self.rates[6]
        self.posture += posture_rate(g.kp_posture, g.kd_posture, g.theta_d, theta, theta_dot) * dt
        self.torso_angle = obs.torso_angle
        self._set_targets(x_ref, self.phase)
        self.phase += dt
        return exchanged

    def _exchange_due(self, obs: Observation) -> bool:
        """True when the legs are to be exchanged now (`exchange`).

        clock: T_step after the step began. contact: "once the swing leg touches the
        ground, it becomes the stance leg" (thesis l. 406), counted on the foot's way
        down, after the PTA's peak at T_m; until then the step runs on past T_step.
        """
        plan = self.plan_
        if plan.gait.exchange == "clock":
            return self.phase >= plan.gait.T_step - 1e-9
        return self.phase > plan.gait.T_m and obs.contacts[1 - plan.stance]

    def _posture_resets(self) -> bool:
        """True when the posture integral restarts at this leg exchange (`posture_reset`).

        "exchange" restarts it at each leg exchange (thesis l. 711), "never" hands it
        to the new stance hip (l. 503-506), "auto" is never for `thesis` (docs/design.md).
        """
        mode = self.params.gains.posture_reset
        return mode == "exchange" or (mode == "auto" and self.plan_.gait.strategy != "thesis")

    def reference(self) -> tuple[float, float]:
        """LIPM reference (x, xdot) of the hip relative to the stance ankle, now."""
        plan = self.plan_
        return lipm_state_cop(plan.x0, plan.xdot0, self.phase, plan.Tc, plan.u)

    def lipm_path(self, n: int = 16) -> list[tuple[float, float]]:
        """The LIPM's predicted hip path over the current step, n + 1 world (x, z) points."""
        plan = self.plan_
        T, h_c = plan.gait.T_step, plan.gait.h_c
        xs = (lipm_state_cop(plan.x0, plan.xdot0, T * i / n, plan.Tc, plan.u)[0] for i in range(n + 1))
        return [(plan.stance_x + x, h_c) for x in xs]

    def swing_target(self, t: float) -> tuple[float, float]:
        """Planned swing-ankle (x, z) in world coordinates at phase time t."""
        plan = self.plan_
        x, _ = pta_x(t, plan.x_fs, plan.x_fe, plan.gait.T_step)
        z, _ = pta_z(t, plan.z_fs, plan.gait.z_fm, 0.0, plan.gait.T_m, plan.gait.T_step)
        return plan.stance_x + x, z + sole_height(self.params)

    def _set_targets(self, x_ref: float, t: float) -> None:
        plan, r = self.plan_, self.params.robot
        h = plan.gait.h_c - sole_height(self.params)
        stance = leg_ik(-x_ref, -h, r.thigh_l, r.shin_l)
        swing_x, swing_z = self.swing_target(t)
        swing = leg_ik(swing_x - plan.stance_x - x_ref, swing_z - plan.gait.h_c, r.thigh_l, r.shin_l)
        self.ik_reachable = stance.reachable and swing.reachable
        hip_s, knee_s, ankle_s = joint_angles(stance, 0.0)
        hip_w, knee_w, ankle_w = joint_angles(swing, self.torso_angle if self._swing_ik_measured() else 0.0)
        s = 3 * plan.stance
        w = 3 * (1 - plan.stance)
        self.q_des[s : s + 3] = [hip_s + self.posture, knee_s, ankle_s]
        self.q_des[w : w + 3] = [hip_w, knee_w, ankle_w]

    def _swing_ik_measured(self) -> bool:
        """True when the swing leg's IK uses the measured torso angle (`swing_ik`)."""
        mode = self.params.gait.swing_ik
        return mode == "measured" or (mode == "auto" and self.plan_.gait.strategy != "thesis")

    # -- leg exchange ------------------------------------------------------------------
    def _first_plan(self, obs: Observation) -> StepPlan:
        g = self.params.gait
        return self._plan(obs, 0, g.x0, g.xdot0, (math.nan, math.nan))

    def _next_plan(self, obs: Observation) -> StepPlan:
        """Hand over to the new stance leg (`handover`).

        measured: the hip's position relative to the new stance ankle and its speed,
        the initial conditions "updated after each step" (thesis l. 420); the law's
        v_s is then the LIPM's prediction from them (l. 468). ideal: x0' = -p,
        xdot0' = the LIPM's predicted end speed, "fully" relying on the ideal
        relation xdot_s^(n+1) = xdot_e^n (l. 466); the law's p is then the same
        every step, whatever the robot does.
        """
        old = self.plan_
        stance = 1 - old.stance
        if self.params.gait.handover == "measured":
            x0 = obs.hip[0] - obs.ankles[stance][0]
            return self._plan(obs, stance, x0, obs.hip_velocity[0], (old.v_s, old.p))
        _, v_end = lipm_state(old.x0, old.xdot0, old.gait.T_step, old.Tc)
        return self._plan(obs, stance, -old.p, v_end, (old.v_s, old.p))

    def _plan(self, obs: Observation, stance: int, x0: float, xdot0: float, placed: tuple[float, float]) -> StepPlan:
        gait = self.params.gait
        Tc = time_constant(gait.h_c, self.params.robot.g)
        stance_x = obs.ankles[stance][0]
        swing_x, swing_z = obs.ankles[1 - stance]
        plan = StepPlan(
            stance=stance,
            t_start=obs.t,
            stance_x=stance_x,
            x0=x0,
            xdot0=xdot0,
            x_fs=swing_x - stance_x,
            z_fs=max(swing_z - sole_height(self.params), 0.0),
            x_fe=0.0,
            p=0.0,
            v_s=0.0,
            gait=gait,
            Tc=Tc,
            hip_x=obs.hip[0],
            placed=placed,
        )
        return self._aim(plan)

    def _aim(self, plan: StepPlan) -> StepPlan:
        """The plan with its swing target: the law's p ahead of the predicted end of the step.

        The prediction is the LIPM's from the plan's hand-over. The regression law
        starts it from the hand-over speed times cos(alpha), tan(alpha) = x0 / h_c
        (`_landing_speed_factor`), moves the stance CoP by u to take the predicted
        error of the touchdown speed out within the step (`placement.cop_offset`,
        predicted with `placement.cop_end_state`), and spreads the rest of a large
        correction over steps (`_DV_MAX`).
        """
        gait, Tc, T = plan.gait, plan.Tc, plan.gait.T_step
        xdot0 = plan.xdot0
        if gait.strategy == "regression":
            xdot0 *= _landing_speed_factor(plan.x0, gait.h_c)
        x_end, v_end = lipm_state(plan.x0, xdot0, T, Tc)
        v_d = self.params.gait.v_d
        u = 0.0
        if gait.strategy == "raibert":
            p = placement.raibert((x_end - plan.x0) / T, v_d, T, gait.k_raibert)
        elif gait.strategy == "regression":
            b_max = -_B_MIN_FRACTION * math.sinh(T / Tc) / Tc
            v_star = placement.periodic_speed(self.model, v_d, b_max)
            u = placement.cop_offset(v_end, v_star, T, Tc, _U_MAX, _COP_EFFICIENCY)
            x_end, v_end = placement.cop_end_state(plan.x0, xdot0, T, Tc, u, _COP_EFFICIENCY)
            p = placement.regression(self.model, v_end, v_d, b_max, _DV_MAX)
        else:
            p = _LAWS[gait.strategy](v_end, v_d, T, Tc)
        if gait.strategy != "thesis":  # the thesis's law runs unclamped, as in the thesis
            p = min(max(p, -gait.p_max), gait.p_max)
        return replace(plan, x_fe=x_end + p, p=p, v_s=v_end, u=u)

    def _lipm_model(self, gait: GaitParams) -> placement.StepModel:
        return placement.lipm_step_model(gait.T_step, time_constant(gait.h_c, self.params.robot.g), _RLS_PRIOR)

    def _learn(self, obs: Observation) -> None:
        """Feed the step just ended to the regression law's RLS model (every strategy, from step 2).

        Regressor: (v_s, p) of the command that placed this step's stance foot;
        outputs: this step's own v_s (the law's next input) and its measured mean
        hip speed. A change of T_step or h_c restarts the model from the LIPM.
        """
        old, gait = self.plan_, self.params.gait
        if (gait.T_step, gait.h_c) != (old.gait.T_step, old.gait.h_c):
            self.model = self._lipm_model(gait)
        elif not math.isnan(old.placed[0]):
            v_mean = (obs.hip[0] - old.hip_x) / max(obs.t - old.t_start, 1e-9)
            v, p = old.placed
            self.model = placement.rls_update(
                self.model, v, p, old.v_s, v_mean, gait.rls_forgetting, _RLS_CLIP, _RLS_TRACE_MAX
            )

    @property
    def stance_leg(self) -> str:
        """Name of the stance leg."""
        return LEGS[self.plan_.stance]

    # -- joint servo, once a physics step ----------------------------------------------
    def servo(self, q: list[float], qdot: list[float], torso_rate: float) -> list[float]:
        """Motor commands u = K_p (q_d - q) - K_d qdot_f for the six joints (JOINTS order).

        Also filters the torso's rate for the posture PD. Joints the robot lacks or
        holds rigid (the ankles of the first two thesis versions) get u = 0.
        """
        a, rates = self.params.gains.a, self.rates
        rates[6] = low_pass(rates[6], torso_rate, a)
        u = []
        for i, (kp, kd, q_d, qi, w) in enumerate(zip(self.kp, self.kd, self.q_des, q, qdot)):
            rates[i] = low_pass(rates[i], w, a)
            u.append(pd_output(kp, kd, q_d, qi, rates[i]))
        return u
