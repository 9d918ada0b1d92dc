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
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

from . import placement
from .kinematics import LegAngles, extension_rate, joint_angles, leg_ik
from .laws import ANKLE, PRELOADED_ANKLE, Aim, AnkleStrategy, Law, law_for
from .lipm import lipm_state, lipm_state_cop, time_constant
from .params import GaitParams, Params
from .pd import SPEED_MOTORS, joint_gains, low_pass, pd_output, posture_rate, preload
from .reach import half_step_max
from .robot import LEGS, ankles_controlled, sole_centre, sole_height, sole_reach, total_mass
from .swing import cubic_blend, pta_x, pta_z
from .terrain import Terrain, terrain_profile

_RLS_PRIOR = (1e-3, 1e-3, 1.0)  # initial covariance: LIPM slopes trusted, intercepts free
_RLS_CLIP = 0.1  # m/s, largest residual one step may feed the RLS (a push is not the map)
_RLS_PERSIST = 3  # steps in a row of outliers of one sign after which the RLS learns them: a bias, not a push
_RLS_TRACE_MAX = 10.0  # cap on the trace of the RLS covariance
_K_MIN_SPAN = 0.05  # m, a shorter step takes the constraint line's slope from the ground under the stance foot
_OVERHANG = 0.5  # share of the half foot that may hang over a tread's edge where the ground drops away
_EDGE_MARGIN = 0.05  # m, how far beyond the sole's ends the swing foot keeps above a stair's edge
_LANDING_LAG = 0.125  # m, how far short of a fixed foothold the swing lands at most (measured: docs/design.md)
_STEP_TIME_RANGE = (0.7, 2.0)  # shortest and longest step on stairs, as shares of T_step
_RATE_FEEDFORWARD_SHARE = 0.7  # share of the stance ankle's damping brake cancelled (measured: docs/design.md)
_PUSH_STEP_MIN = 0.75  # shortest step the capture bound may cut a step to, a share of T_step
_PUSH_DV = 0.4  # m/s, a jump of the hip's speed error within a tick that counts as a push: the regression law's dv_max
_BISECTIONS = 20  # halvings of a step duration's bracket (`bisect`): on stairs, within the reach and the capture bound
_HEIGHT_EASE = 1.0  # share of the step over which the hip's height reference returns from the measured to the line
_REACH_TIME_MIN = 0.5  # shortest step the stance leg's reach may ask for, as a share of T_step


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


def eased_offset(z_off: float, t: float, T_ease: float) -> float:
    """z_off (1 - b(t / T_ease)), b the PTA's cubic blend (`swing.cubic_blend`): the hip's height error at the
    leg exchange, taken out smoothly instead of at once (docs/design.md, "The hip's height at the leg exchange")."""
    return z_off * (1.0 - cubic_blend(t / T_ease)[0])


def axial_gain_scale(bend: float, bend_tuned: float, l_thigh: float, l_shin: float) -> float:
    """min(1, (J(bend) / J(bend_tuned))^2), J = `kinematics.extension_rate`: the knee gain's share that keeps
    the leg's axial stiffness at most what it was where the gains were tuned.

    A joint stiffness k_q gives the leg the axial stiffness k_q / J^2 (the Cartesian stiffness
    K_q = J' K_x J, Salisbury 1980, "Active stiffness control of a manipulator in Cartesian
    coordinates"), which grows without bound as the knee straightens, so that at a high hip a
    touchdown error throws the light robot off the ground (docs/design.md, "The stance knee's
    gains near a straight leg"). Scaling the knee's K_p and K_d by this share holds K_x
    (impedance control, Hogan 1985); a bend at or above the tuned one keeps the thesis's gains.
    """
    if bend >= bend_tuned:
        return 1.0
    return (extension_rate(l_thigh, l_shin, bend) / extension_rate(l_thigh, l_shin, bend_tuned)) ** 2


def bisect(holds: Callable[[float], bool], lo: float, hi: float) -> tuple[float, float]:
    """(lo, hi) halved `_BISECTIONS` times about where `holds` stops being true: holds(lo), not holds(hi)."""
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if holds(mid) else (lo, mid)
    return lo, hi


def persistent_outliers(count: int, error: Sequence[float], bound: float) -> int:
    """Steps in a row whose residual passed `bound`, all of one sign (negative: below), with this step's."""
    worst = float(max(error, key=abs))
    if abs(worst) <= bound:
        return 0
    sign = 1 if worst > 0 else -1
    return count + sign if count * sign >= 0 else sign


class Controller:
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
        self._weight: tuple[Params | None, float] = (None, 0.0)  # (params, W) of `_stance_weight`
        self._stairs: tuple[Params | None, bool] = (None, False)  # (params, answer) of `_fixed_footholds`
        self._last_stance: tuple[tuple, LegAngles | None] = ((), None)  # (key, answer) of `_stance_ik`
        self._last_reference: tuple[tuple, tuple[float, float]] = ((), (0.0, 0.0))  # (key, answer) of `_reference_at`
        self.plan_ = self._first_plan(obs)
        self.replanned = False  # the current step was planned again after a push (`_push_caught`)
        self.speed_error = 0.0  # the hip's measured speed less its reference's, at the last tick (m/s)
        self.steady = False  # the last step's RLS residual was within the outlier bound (`_learn`)

    # -- planning, once a control tick -------------------------------------------------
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

    def reference(self) -> tuple[float, float]:
        """LIPM reference (x, xdot) of the hip relative to the stance ankle, now."""
        return self._reference_at(self.phase)

    def _reference_at(self, t: float) -> tuple[float, float]:
        """The plan's LIPM reference (x, xdot) at phase time t (`lipm.lipm_state_cop`). The last answer is kept:
        the rate feed-forward's look one tick ahead is the telemetry's reference and the next tick's."""
        plan = self.plan_
        key = (plan, t)
        if self._last_reference[0] != key:
            self._last_reference = (key, lipm_state_cop(plan.x0, plan.xdot0, t, plan.Tc, plan.u))
        return self._last_reference[1]

    def lipm_path(self, n: int = 16) -> list[tuple[float, float]]:
        """The LIPM's predicted hip path over the current step, n + 1 world (x, z) points (`height_offset` included)."""
        plan = self.plan_
        T = plan.gait.T_step
        ts = [T * i / n for i in range(n + 1)]
        xs = (lipm_state_cop(plan.x0, plan.xdot0, t, plan.Tc, plan.u)[0] for t in ts)
        return [(plan.stance_x + x, self.line_height(x) + self.height_offset(t)) for x, t in zip(xs, ts)]

    def height_offset(self, t: float) -> float:
        """How far (m) the hip's height reference lies above the constraint line at phase time t (`eased_offset`).

        0 under a law that does not ease (the thesis's: its hip is at h_c from the leg exchange on).
        """
        plan = self.plan_
        return eased_offset(plan.z_off, t, _HEIGHT_EASE * plan.gait.T_step) if plan.law.eases_height else 0.0

    def line_height(self, x: float) -> float:
        """Height (m) of the constraint line z = k x + z_c at x from the stance ankle (thesis, "Extension
        of LIPM for uneven terrain", after Kajita 1991): h_c above the stance ground there, slope k."""
        plan = self.plan_
        return plan.ground_s + plan.gait.h_c + plan.k * x

    def swing_target(self, t: float) -> tuple[float, float]:
        """Planned swing-ankle (x, z) in world coordinates at phase time t."""
        plan = self.plan_
        x, _ = pta_x(t, plan.x_fs, plan.x_fe, plan.gait.T_step)
        z, _ = pta_z(t, plan.z_fs, plan.z_peak, plan.ground_e, plan.gait.T_m, plan.gait.T_step)
        if self.terrain.risers:  # the sole stays above every stair edge under it, and a margin around it
            sole_x, reach = self._sole_x(plan.stance_x + x), self._half_sole() + _EDGE_MARGIN
            z = max(z, self.terrain.highest(sole_x - reach, sole_x + reach))
        return plan.stance_x + x, z + self._ankle_height(plan.tilt_e)

    def _ankle_height(self, tilt: float) -> float:
        """Height (m) of the ankle above the ground under it, the foot lying flat on ground at angle `tilt`."""
        return sole_height(self.params) / math.cos(tilt)

    def _set_targets(self, x_ref: float, t: float, dt: float) -> None:
        """Joint targets: the stance leg holds the hip on the constraint line, the swing leg follows the PTA.

        The IK takes both ground heights: the hip's reference is the line's height
        above the stance ankle, and the swing target is in world height. Both feet
        lie flat on their ground (ankle angle plus the ground's angle).
        """
        plan, r = self.plan_, self.params.robot
        dz = self.height_offset(t)
        stance = self._stance_ik(x_ref, t)
        swing_x, swing_z = self.swing_target(t)
        hip_z = self.line_height(x_ref) + dz
        swing = leg_ik(swing_x - plan.stance_x - x_ref, swing_z - hip_z, r.thigh_l, r.shin_l)
        self.ik_reachable = stance.reachable and swing.reachable
        hip_s, knee_s, ankle_s = joint_angles(stance, 0.0)
        hip_w, knee_w, ankle_w = joint_angles(swing, self.torso_angle if self._swing_ik_measured() else 0.0)
        s = 3 * plan.stance
        w = 3 * (1 - plan.stance)
        ankle_s += self._ankle_rate_feedforward(-stance.shin, t, dt)
        self.q_des[s : s + 3] = [hip_s + self.posture, knee_s, ankle_s + plan.tilt_s + self._ankle_preload()]
        self.q_des[w : w + 3] = [hip_w, knee_w, ankle_w + plan.tilt_e]

    def _tuned_bend(self) -> float:
        """The stance knee's bend (rad) at which the thesis tuned its gains: its h_c (GaitParams' default) with the
        ankle under the hip."""
        r = self.params.robot
        leg = leg_ik(0.0, sole_height(self.params) - GaitParams().h_c, r.thigh_l, r.shin_l)
        return leg.thigh - leg.shin

    def _hold_axial_stiffness(self) -> None:
        """The stance knee's K_p and K_d times `axial_gain_scale` at its target bend."""
        r, s = self.params.robot, 3 * self.plan_.stance + 1
        scale = axial_gain_scale(max(-self.q_des[s], 0.0), self.bend_tuned, r.thigh_l, r.shin_l)
        self.kp[s] *= scale
        self.kd[s] *= scale

    def _preloads_ankle(self, law: Law) -> bool:
        """True when the stance ankle's reference carries the CoP's torque under `law` (`Law.preloads_ankle`).

        Only where the PD's output is the joint's torque, not on BipedalWalker's motors
        (`pd.SPEED_MOTORS`), which drive a joint at a target speed up to a torque cap and so
        carry a load without a lasting deflection; and on a robot whose ankles are controlled.
        """
        return law.preloads_ankle and self.ankles and self.params.sim.motor not in SPEED_MOTORS

    def _ankle(self, law: Law) -> AnkleStrategy:
        """The ankle strategy a CoP offset follows under `law`: preloaded (`PRELOADED_ANKLE`) or compliant (`ANKLE`)."""
        return PRELOADED_ANKLE if self._preloads_ankle(law) else ANKLE

    def _ankle_preload(self) -> float:
        """The stance ankle's reference offset (rad) that carries the CoP offset u's torque (`pd.preload`).

        The CoP u ahead of the ankle needs the ankle torque -W u (`AnkleStrategy.torque`), W the
        weight above the stance foot; the PD alone gave it by letting the hip lag its reference,
        and a CoP offset delivered only part of its speed change (docs/design.md).
        """
        if not self._preloads_ankle(self.plan_.law):
            return 0.0
        joint = 3 * self.plan_.stance + 2  # the stance ankle
        return preload(PRELOADED_ANKLE.torque(self.plan_.u, self._stance_weight()), self.kp[joint])

    def _stance_weight(self) -> float:
        """W (N): the weight above the stance foot, the robot's less one foot's, worked out once per parameter set."""
        if self._weight[0] is not self.params:
            r = self.params.robot
            self._weight = (self.params, (total_mass(self.params) - r.foot_m) * r.g)
        return self._weight[1]

    def _ankle_rate_feedforward(self, ankle: float, t: float, dt: float) -> float:
        """The stance ankle's reference offset (rad) a K_d qdot_d / K_p, a = `_RATE_FEEDFORWARD_SHARE`.

        The servo damps the joint's own rate (u = K_p (q_d - q) - K_d qdot), so a stance ankle
        turning with its reference at qdot_d lags it by K_d qdot_d / K_p (0.06 s of it at the
        ankle), a brake the law's LIPM prediction does not know. The offset turns the damping
        into K_d (a qdot_d - qdot), the PD tracking law with the reference's rate (Craig 2005,
        ch. 10) for a = 1; a < 1 cancels most of the brake but keeps (1 - a) K_d qdot_d of it,
        the within-step speed feedback that catches pushes and bumps (a = 1 lost them).
        qdot_d from the reference one tick on. 0 where the ankle is not preloaded
        (`_preloads_ankle`) and on a tread's fixed foothold, where the damping's brake is the
        within-step speed feedback the fixed step length lacks.
        """
        plan = self.plan_
        if not self._preloads_ankle(plan.law) or self._fixed_footholds() or dt <= 0.0:
            return 0.0
        x_next, _ = self._reference_at(t + dt)
        rate = (-self._stance_ik(x_next, t + dt).shin - ankle) / dt
        joint = 3 * plan.stance + 2
        return _RATE_FEEDFORWARD_SHARE * preload(self.kd[joint] * rate, self.kp[joint])

    def _stance_ik(self, x: float, t: float) -> LegAngles:
        """The stance leg's IK with the hip x ahead of the stance ankle at phase time t, on the constraint line
        (`height_offset` included). The last answer is kept: the rate feed-forward's look one tick ahead is the
        next tick's own stance leg."""
        key = (self.plan_, self.params, x, t)
        if self._last_stance[0] != key:
            plan, r = self.plan_, self.params.robot
            h = plan.gait.h_c + plan.k * x - self._ankle_height(plan.tilt_s) + self.height_offset(t)
            self._last_stance = (key, leg_ik(-x, -h, r.thigh_l, r.shin_l))
        return self._last_stance[1]

    def _swing_ik_measured(self) -> bool:
        """True when the swing leg's IK uses the measured torso angle (`swing_ik`)."""
        mode = self.params.gait.swing_ik
        return (self.plan_.law.swing_ik if mode == "auto" else mode) == "measured"

    # -- leg exchange ------------------------------------------------------------------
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

    def _plan(self, obs: Observation, stance: int, x0: float, xdot0: float, placed: tuple[float, float]) -> StepPlan:
        gait = self.params.gait
        Tc = time_constant(gait.h_c, self.params.robot.g)
        stance_x = obs.ankles[stance][0]
        swing_x, swing_z = obs.ankles[1 - stance]
        ground = self.terrain
        ground_s, slope_s = ground.support(stance_x, *sole_reach(self.params))
        plan = StepPlan(
            stance=stance,
            t_start=obs.t,
            stance_x=stance_x,
            x0=x0,
            xdot0=xdot0,
            x_fs=swing_x - stance_x,
            z_fs=max(swing_z - sole_height(self.params), ground.height(swing_x)),
            x_fe=0.0,
            p=0.0,
            v_s=0.0,
            gait=gait,
            law=law_for(gait.strategy),
            Tc=Tc,
            hip_x=obs.hip[0],
            placed=placed,
            ground_s=ground_s,
            tilt_s=math.atan(slope_s),
        )
        plan = self._aim(plan)
        return replace(plan, z_off=obs.hip[1] - (ground_s + gait.h_c + plan.k * x0))

    def _aim(self, plan: StepPlan) -> StepPlan:
        """The plan with its swing target: the law's p ahead of the predicted end of the step.

        The prediction is the LIPM's from the law's start speed (`Law.start_speed`);
        a law with the ankle strategy (and every law on stairs) moves the stance CoP
        by u to take the predicted error of the touchdown speed out within the step
        (`laws.ANKLE`, preloaded under the regression law: `_ankle_preload`); the law's
        placement answers the rest (`biped.laws`). The step lasts T_step, or less where
        the hip would pass the stance leg's reach (`_reach_time`) or the placement p_max
        (`_capture_time`), or as the tread's fixed foothold asks (`_time_step`).
        """
        fixed = self._fixed_footholds()
        T = plan.gait.T_step if fixed else min(self._reach_time(plan), self._capture_time(plan))
        x_end, v_end, p, u = self._law(plan, T)
        gait = plan.gait if T == plan.gait.T_step else replace(plan.gait, T_step=T)
        aimed, foothold = self._on_ground(replace(plan, x_fe=x_end + p, p=p, v_s=v_end, u=u, gait=gait))
        return self._time_step(aimed, foothold) if fixed else aimed

    def _reach_time(self, plan: StepPlan) -> float:
        """The step's duration (s): T_step, or shorter where the predicted hip would pass the stance leg's reach.

        Step timing adaptation (Khadiv et al. 2016) bounded by the leg's kinematics: the
        predicted hip x_end(T) stays within the reach r = `reach.half_step_max` of the stance
        ankle at h_c, so that the stance knee keeps its bend to the step's end and the
        trailing leg can lift at the next. T solves |x_end(T)| = r by bisection, held at
        least `_REACH_TIME_MIN` T_step; always T_step under a law that does not (`Law.reach_timed`).
        A start from rest at x0 reaches the gait's touchdown speed v* only at
        |x| = sqrt(x0^2 + Tc^2 v*^2) (orbital energy), beyond r at a high hip.
        """
        r, T0 = half_step_max(self.params, plan.gait.h_c), plan.gait.T_step

        def beyond(T: float) -> bool:
            return abs(self._law(plan, T)[0]) > r

        if not plan.law.reach_timed or not beyond(T0):
            return T0
        lo = _REACH_TIME_MIN * T0
        return lo if beyond(lo) else bisect(lambda T: not beyond(T), lo, T0)[0]

    def _capture_time(self, plan: StepPlan) -> float:
        """The step's duration: T_step, or shorter where the law's placement for T_step would pass p_max.

        Step timing adaptation (Khadiv et al. 2016, 2020): after a push the DCM runs
        ahead of where the leg can reach by the end of a nominal step, and a clamped
        placement leaves the next step faster than this one, since the hip passes
        further beyond the stance ankle than the swing foot can land ahead of it.
        Landing earlier keeps the DCM within reach: the step lasts the longest T in
        [`_PUSH_STEP_MIN` T_step, T_step] whose unclamped placement |p(T)| is within
        p_max (found by bisection), the shortest where none is. Shorter floors swing
        the foot faster than its servo follows: it overshoots the target.
        """
        T0, p_max = plan.gait.T_step, self._p_limit(plan)
        if not plan.law.capture_timed:
            return T0

        def fits(T: float) -> bool:
            return abs(self._law(plan, T, clamp=False)[2]) <= p_max

        lo = _PUSH_STEP_MIN * T0
        if fits(T0):
            return T0
        return bisect(fits, lo, T0)[0] if fits(lo) else lo

    def _law(self, plan: StepPlan, T_now: float, clamp: bool = True) -> tuple[float, float, float, float]:
        """(x_end, v_end, p, u): the predicted end of a step lasting `T_now` and the law's answer to it.

        p is held to `_p_limit` under a clamped law unless `clamp` is False.
        """
        law, gait, Tc, T = plan.law, plan.gait, plan.Tc, plan.gait.T_step
        xdot0 = law.start_speed(plan.x0, plan.xdot0, gait.h_c)
        x_end, v_end = lipm_state(plan.x0, xdot0, T_now, Tc)
        v_d = self._speed_for_ground(plan)
        u = 0.0
        if law.uses_ankle or self._fixed_footholds():
            v_star = law.touchdown_speed(v_d, T, Tc, self.model)
            ankle = self._ankle(law)
            u, x_end, v_end = ankle.shift(plan.x0, xdot0, v_end, v_star, T_now, Tc, self.cop_range(law))
        p = law.place(Aim(plan.x0, x_end, v_end, v_d, T, T_now, Tc), gait.k_raibert, self.model)
        if law.clamped and clamp:
            p_lim = self._p_limit(plan)
            p = min(max(p, -p_lim), p_lim)
        return x_end, v_end, p, u

    def _p_limit(self, plan: StepPlan) -> float:
        """The largest |p| (m) a clamped law may command: p_max, and within the stance leg's reach
        (`reach.half_step_max`) under a law that times its steps by it (`Law.reach_timed`)."""
        p_max = plan.gait.p_max
        return min(p_max, half_step_max(self.params, plan.gait.h_c)) if plan.law.reach_timed else p_max

    def cop_range(self, law: Law) -> tuple[float, float]:
        """How far behind and ahead of the stance ankle the CoP offset u may go (m): the sole's reach, or none.

        The ankle strategy is a torque the ankle's servo puts on the ground (Stephens 2007,
        "Humanoid push recovery"); where no servo drives the ankle (point feet, and the held
        feet of the version without ankle control) the plan keeps its CoP at the ankle, under
        every law that says so (`Law.cop_needs_ankle`; the thesis's keeps the sole's reach).
        """
        return sole_reach(self.params) if self.ankles or not law.cop_needs_ankle else (0.0, 0.0)

    def _fixed_footholds(self) -> bool:
        """True on stairs with treads shorter than two feet: the next foothold is a tread's, not the law's.

        Every law then also moves the stance CoP (the regression law's ankle
        strategy, `placement.cop_offset`, towards the touchdown speed the law aims
        at): with the foothold fixed, the step's timing alone cannot hold the speed
        (docs/experiments.md, "What the terrain demanded beyond the thesis").
        """
        if self._stairs[0] is not self.params:
            self._stairs = (self.params, self.terrain.stairs_for(self._half_sole()))
        return self._stairs[1]

    def _time_step(self, plan: StepPlan, foothold: float) -> StepPlan:
        """The plan with the step's duration chosen so that the fixed foothold is where the law would step.

        Step timing adaptation (Khadiv et al. 2016, "Step timing adjustment: a step
        toward generating robust gaits"): with the foothold fixed by the tread, the
        law's other input is when to step. The duration T in `_STEP_TIME_RANGE`
        times T_step solves foothold - x_end(T) = p(v_end(T)) by bisection (the
        nearer end when no root lies within).
        """
        T0 = plan.gait.T_step
        reach = foothold - plan.stance_x

        def gap(T: float) -> float:
            x_end, _, p, _ = self._law(plan, T)
            return reach - x_end - p

        lo, hi = (f * T0 for f in _STEP_TIME_RANGE)
        g_lo, g_hi = gap(lo), gap(hi)
        if g_lo > 0.0 > g_hi:
            lo, hi = bisect(lambda T: gap(T) > 0.0, lo, hi)
            T = 0.5 * (lo + hi)
        else:
            T = lo if abs(g_lo) < abs(g_hi) else hi
        x_end, v_end, _, u = self._law(plan, T)
        return replace(plan, gait=replace(plan.gait, T_step=T), p=reach - x_end, v_s=v_end, u=u)

    def _sole_x(self, ankle_x: float) -> float:
        """x (m) of the sole's centre for an ankle at `ankle_x`."""
        return ankle_x + sole_centre(self.params)

    def _half_sole(self) -> float:
        """Half the sole's length (m); 0 for point feet."""
        return sum(sole_reach(self.params)) / 2.0

    def _speed_for_ground(self, plan: StepPlan) -> float:
        """The laws' v_d: as set, but on stairs the speed whose step length is one tread (tread / T_step).

        One foot a tread: a placement law left to its own step length (0.24 m at
        v_d = 0.6) would land on the same tread one step and the next tread the
        following, each foothold shift a speed kick of -sinh(tau)/Tc per metre. The
        periodic LIPM gait's step length is v T (`biped.placement`), so v = tread / T
        fits it; under `thesis`, whose v_d is a touchdown speed, the same mean speed
        as its touchdown speed (`placement.touchdown_speed_for_mean`). A step length
        fitted to the stair run, as human stair gait does (McFadyen and Winter 1988).
        """
        v_d, T = self.params.gait.v_d, plan.gait.T_step
        if not self._fixed_footholds() or v_d == 0.0:
            return v_d
        v = math.copysign(self.terrain.tread / T, v_d)
        return placement.touchdown_speed_for_mean(v, T, plan.Tc) if plan.law.v_d_is_touchdown else v

    def _on_ground(self, plan: StepPlan) -> tuple[StepPlan, float]:
        """The plan fitted to the ground: the target on a foothold, its ground, the constraint line, the PTA peak.

        The target moves to the nearest place where the whole foot rests on one
        tread (`Terrain.foothold`; the law's p moves with it), the heel `_LANDING_LAG`
        clear of a riser behind that rises where the tread holds the whole sole, under a law
        that says so (`Law.clears_risers`): landing that far short, it rests on the tread. The constraint
        line's slope k joins the stance ground to the target's ground, so on a
        uniform slope or stair the hip ends a step where the next one starts. The
        swing sole peaks z_fm above the highest ground between its start and its
        target, which clears a stair's edge.
        """
        ground = self.terrain
        half = self._half_sole()
        clearance = _LANDING_LAG if plan.law.clears_risers else 0.0
        shift = ground.foothold(
            self._sole_x(plan.stance_x + plan.x_fe), half, _OVERHANG * half, self._sole_x(plan.stance_x), clearance
        )
        target = plan.stance_x + (plan.x_fe + shift)
        ground_e, slope_e = ground.support(target, *sole_reach(self.params))
        x_fe = plan.x_fe + shift
        slope = (ground_e - plan.ground_s) / x_fe if abs(x_fe) > _K_MIN_SPAN else ground.slope(plan.stance_x)
        fitted = replace(
            plan,
            x_fe=x_fe,
            p=plan.p + shift,
            ground_e=ground_e,
            k=slope,
            z_peak=ground.highest(self._sole_x(plan.stance_x + plan.x_fs), self._sole_x(target)) + plan.gait.z_fm,
            tilt_e=math.atan(slope_e),
        )
        return fitted, target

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

    # -- joint servo, once a physics step ----------------------------------------------
    def servo(self, q: Sequence[float], qdot: Sequence[float], torso_rate: float) -> list[float]:
        """Motor commands u = K_p (q_d - q) - K_d qdot_f for the six joints (JOINTS order).

        Also filters the torso's rate for the posture PD. Joints the robot lacks or
        holds rigid (the ankles of the first two thesis versions) get u = 0.
        """
        a, rates = self.params.filter.a, self.rates
        rates[6] = low_pass(rates[6], torso_rate, a)
        u = []
        for i, (kp, kd, q_d, qi, w) in enumerate(zip(self.kp, self.kd, self.q_des, q, qdot)):
            rates[i] = low_pass(rates[i], w, a)
            u.append(pd_output(kp, kd, q_d, qi, rates[i]))
        return u
