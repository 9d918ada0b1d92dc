"""The walking controller's state machine: a control tick's update, the leg exchange and what it learns.

Each tick `update` checks for a leg exchange (or a push that needs the step planned again),
steps the posture integral and sets the joint targets (`joints.JointTargets`); at an
exchange the step just ended feeds the regression law's RLS model and the new stance leg's
step is planned (`planner.StepPlanner`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

from .. import placement
from ..lipm import time_constant
from ..params import GaitParams, Params
from ..pd import joint_gains, posture_rate
from ..robot import LEGS, ankles_controlled
from ..terrain import Terrain, terrain_profile
from .joints import JointTargets
from .plan import Observation, StepPlan

_RLS_PRIOR = (1e-3, 1e-3, 1.0)  # initial covariance: LIPM slopes trusted, intercepts free
_RLS_CLIP = 0.1  # m/s, largest residual one step may feed the RLS (a push is not the map)
_RLS_PERSIST = 3  # steps in a row of outliers of one sign after which the RLS learns them: a bias, not a push
_RLS_TRACE_MAX = 10.0  # cap on the trace of the RLS covariance
_PUSH_DV = 0.4  # m/s, a jump of the hip's speed error within a tick that counts as a push: the regression law's dv_max


def persistent_outliers(count: int, error: Sequence[float], bound: float) -> int:
    """Steps in a row whose residual passed `bound`, all of one sign (negative: below), with this step's."""
    worst = float(max(error, key=abs))
    if abs(worst) <= bound:
        return 0
    sign = 1 if worst > 0 else -1
    return count + sign if count * sign >= 0 else sign


class Controller(JointTargets):
    """Maps observations and parameters to joint targets (each control tick) and motor commands.

    Readable state: `plan_` (the current StepPlan), `phase` (s into the step),
    `steps`, `q_des`, `kp`, `kd`, `rates` (the servo's filtered rates), `model` (the regression law's fitted StepModel).
    """

    def __init__(self, params: Params, obs: Observation, terrain: Terrain | None = None) -> None:
        """`terrain` defaults to the ground of `params` (`biped.terrain`)."""
        self.params = params
        self.terrain = terrain or terrain_profile(params.ground)
        self.ankles = ankles_controlled(params)
        self.kp, self.kd = [0.0] * 6, [0.0] * 6  # joint PD gains of this tick (JOINTS order)
        self.q_des = [0.0] * 6
        self.rates = [0.0] * 7  # filtered joint rates (JOINTS order) and torso rate
        self.posture = 0.0  # accumulated stance-hip correction (rad)
        self.ik_reachable = True
        self.steps = 0
        self.phase = 0.0
        self.torso_angle = obs.torso_angle
        self.model = self._lipm_model(params.gait)
        self.outliers = 0  # steps in a row whose RLS residual was an outlier of one sign (negative: below)
        self.bend_tuned = self._tuned_bend()
        self._weight = (None, 0.0)  # (params, W) of `_stance_weight`
        self._stairs = (None, False)  # (params, answer) of `_fixed_footholds`
        self._last_stance = ((), None)  # (key, answer) of `_stance_ik`
        self._last_reference = ((), (0.0, 0.0))  # (key, answer) of `_reference_at`
        self.plan_ = self._first_plan(obs)
        self.replanned = False  # the current step was planned again after a push (`_push_caught`)
        self.speed_error = 0.0  # the hip's measured speed less its reference's, at the last tick (m/s)
        self.steady = False  # the last step's RLS residual was within the outlier bound (`_learn`)

    def update(self, obs: Observation, params: Params, dt: float) -> bool:
        """Recompute the joint targets for the next `dt` seconds; True when the legs were exchanged."""
        self.params = params
        g = params.gains
        self.kp, self.kd = joint_gains(g, self.ankles)
        exchanged = False
        if self._exchange_due(obs):
            self._learn(obs)
            self.plan_ = self._next_plan(obs)
            self.steps += 1
            self.phase = 0.0
            if self._posture_resets():
                self.posture = 0.0
            exchanged = True
            self.replanned = False
        elif self._push_caught(obs):
            self.plan_ = self._replan(obs)
            self.phase = 0.0
            self.replanned = True
        plan = self.plan_
        x_ref, v_ref = self.reference()
        self.speed_error = obs.hip_velocity[0] - v_ref
        theta, theta_dot = -obs.torso_angle, -self.rates[6]
        self.posture += posture_rate(g.kp_posture, g.kd_posture, params.posture.theta_d, theta, theta_dot) * dt
        self.torso_angle = obs.torso_angle
        self._set_targets(x_ref, self.phase, dt)
        if plan.law.axial_knee:
            self._hold_axial_stiffness()
        self.phase += dt
        return exchanged

    def _push_caught(self, obs: Observation) -> bool:
        """True when a push in the swing's rise leaves the current plan unable to catch the robot.

        A push is an impulse: the hip's speed error to its reference jumps by more
        than `_PUSH_DV` within one control tick while the stance foot is on the
        ground (a slow drift, as a start from rest has, is the law's to correct). It
        counts on a steady step (the last step's RLS residual within the outlier
        bound, its nominal duration, not planned again yet), before the swing's peak T_m,
        when from the measured state the law's unclamped placement for the rest of the
        step passes p_max: the capture bound the step's timing answers
        (`_capture_time`). Later in the step the next leg exchange answers it.
        """
        plan = self.plan_
        steady = self.steady and not self.replanned and plan.gait.T_step == self.params.gait.T_step
        if not (steady and plan.law.capture_timed and self.phase < plan.gait.T_m) or self._fixed_footholds():
            return False
        jump = obs.hip_velocity[0] - self.reference()[1] - self.speed_error
        if not obs.contacts[plan.stance] or abs(jump) <= _PUSH_DV:
            return False
        now = replace(plan, x0=obs.hip[0] - plan.stance_x, xdot0=obs.hip_velocity[0])
        return abs(self._law(now, plan.gait.T_step - self.phase, clamp=False)[2]) > self._p_limit(plan)

    def _replan(self, obs: Observation) -> StepPlan:
        """The current step planned again from the measured state, as a new step on the same stance leg.

        The swing starts over from where the foot is and the stance reference from where
        the hip is (no jump); the step's start time and hip position stay the old plan's,
        so its mean speed is the whole step's (`_learn`).
        """
        old = self.plan_
        new = self._plan(obs, old.stance, obs.hip[0] - old.stance_x, obs.hip_velocity[0], old.placed)
        return replace(new, t_start=old.t_start, hip_x=old.hip_x)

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
        mode = self.params.posture.posture_reset
        return (self.plan_.law.posture_reset if mode == "auto" else mode) == "exchange"

    def _first_plan(self, obs: Observation) -> StepPlan:
        g = self.params.gait
        return self._plan(obs, 0, g.x0, g.xdot0, (math.nan, math.nan))

    def _next_plan(self, obs: Observation) -> StepPlan:
        """Hand over to the new stance leg (`handover`).

        measured: the hip's position relative to the new stance ankle and its speed,
        the initial conditions "updated after each step" (thesis l. 420); the law's
        v_s is then the LIPM's prediction from them (l. 468). ideal: x0' = -p,
        xdot0' = v_s, the end speed the law planned the step for, "fully" relying
        on the ideal relation xdot_s^(n+1) = xdot_e^n (l. 466); the law's p is then
        the same every step, whatever the robot does.
        """
        old = self.plan_
        stance = 1 - old.stance
        if self.params.gait.handover == "measured":
            x0 = obs.hip[0] - obs.ankles[stance][0]
            return self._plan(obs, stance, x0, obs.hip_velocity[0], (old.v_s, old.p))
        return self._plan(obs, stance, -old.p, old.v_s, (old.v_s, old.p))

    def _lipm_model(self, gait: GaitParams) -> placement.StepModel:
        """The ideal LIPM's step map for this gait; (T_step, h_c) is remembered as the model's basis."""
        self._model_basis = (gait.T_step, gait.h_c)
        return placement.lipm_step_model(gait.T_step, time_constant(gait.h_c, self.params.robot.g), _RLS_PRIOR)

    def _learn(self, obs: Observation) -> None:
        """Feed the step just ended to the regression law's RLS model (every strategy, from step 2).

        Regressor: (v_s, p) of the command that placed this step's stance foot;
        outputs: this step's own v_s (the law's next input) and its measured mean
        hip speed. A change of T_step or h_c restarts the model from the LIPM. An
        outlier (a residual beyond twice `_RLS_CLIP`) is skipped, as a push is, unless
        `_RLS_PERSIST` steps in a row had one of the same sign: a bias the map must learn.
        """
        old, gait = self.plan_, self.params.gait
        self.steady = False
        if (gait.T_step, gait.h_c) != self._model_basis:
            self.model = self._lipm_model(gait)
        elif not math.isnan(old.placed[0]):
            v_mean = (obs.hip[0] - old.hip_x) / max(obs.t - old.t_start, 1e-9)
            v, p = old.placed
            residual = placement.rls_residual(self.model, v, p, old.v_s, v_mean)
            self.outliers = persistent_outliers(self.outliers, residual, 2.0 * _RLS_CLIP)
            self.steady = float(abs(residual).max()) <= 2.0 * _RLS_CLIP
            keep = abs(self.outliers) >= _RLS_PERSIST
            self.model = placement.rls_update(
                self.model, v, p, old.v_s, v_mean, gait.rls_forgetting, _RLS_CLIP, _RLS_TRACE_MAX, keep
            )

    @property
    def stance_leg(self) -> str:
        """Name of the stance leg."""
        return LEGS[self.plan_.stance]
