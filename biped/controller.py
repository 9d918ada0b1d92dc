"""The thesis's three-part walking controller as a plain object (no physics import).

Height: inverse kinematics keeps the hip at the LIPM height h_c. Forward speed:
the stance hip follows the LIPM reference x(t) of the current step, and the swing
foot follows the PTA trajectory to the foot placement p. Balance: the upright
posture PD's output is integrated into the stance hip's desired angle and cleared
at each leg exchange. Joint PD on low-pass-filtered velocity turns desired angles
into motor commands (`servo`), once per physics step.

Decisions where the thesis is silent:
- Leg exchange is timed: a step lasts T_step, as the LIPM and PTA assume; the
  simulation records the swing foot's actual touchdown beside it.
- h_c, T_step and the foot-placement strategy are read at each leg exchange, so a
  step always runs on one consistent LIPM; gains, theta_d, a and v_d act at once.
- The thesis's inverse kinematics assumes an upright torso; so does ours (the
  posture PD corrects the torso through the stance hip, as in the thesis).
"""

from __future__ import annotations

from dataclasses import dataclass

from .kinematics import joint_angles, leg_ik
from .lipm import lipm_state, thesis_foot_placement, time_constant
from .params import GaitParams, Params
from .pd import low_pass, pd_output, posture_rate
from .robot import LEGS, has_feet, sole_height
from .swing import pta_x, pta_z


@dataclass(frozen=True, slots=True)
class Observation:
    """What the controller measures, in world coordinates (m, m/s, rad, rad/s)."""

    t: float
    hip: tuple[float, float]  # torso centre (x, z)
    hip_velocity: tuple[float, float]
    torso_angle: float  # counter-clockwise; the forward lean theta is -torso_angle
    ankles: tuple[tuple[float, float], tuple[float, float]]  # (x, z) of each leg's ankle, LEGS order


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
    gait: GaitParams  # h_c and T_step frozen for this step
    Tc: float


class Controller:
    """Maps observations and parameters to joint targets (each control tick) and motor commands."""

    def __init__(self, params: Params, obs: Observation) -> None:
        self.params = params
        self.ankles = has_feet(params) and params.variant != "feet-no-ankle-control"
        self._kp = self._kd = (0.0,) * 6
        self.q_des = [0.0] * 6
        self.rates = [0.0] * 7  # filtered joint rates (JOINTS order) and torso rate
        self.posture = 0.0  # accumulated stance-hip correction (rad)
        self.ik_reachable = True
        self.steps = 0
        self.phase = 0.0
        self.plan_ = self._first_plan(obs)

    # -- planning, once a control tick -------------------------------------------------
    def update(self, obs: Observation, params: Params, dt: float) -> bool:
        """Recompute the joint targets for the next `dt` seconds; True when the legs were exchanged."""
        self.params = params
        g = params.gains
        ankle = (g.kp_ankle, g.kd_ankle) if self.ankles else (0.0, 0.0)
        self._kp = (g.kp_hip, g.kp_knee, ankle[0]) * 2
        self._kd = (g.kd_hip, g.kd_knee, ankle[1]) * 2
        exchanged = False
        if self.phase >= self.plan_.gait.T_step - 1e-9:
            self.plan_ = self._next_plan(obs)
            self.steps += 1
            self.phase = 0.0
            self.posture = 0.0
            exchanged = True
        plan = self.plan_
        x_ref, _ = lipm_state(plan.x0, plan.xdot0, self.phase, plan.Tc)
        theta, theta_dot = -obs.torso_angle, -self.rates[6]
        self.posture += posture_rate(g.kp_posture, g.kd_posture, g.theta_d, theta, theta_dot) * dt
        self._set_targets(x_ref, self.phase)
        self.phase += dt
        return exchanged

    def reference(self) -> tuple[float, float]:
        """LIPM reference (x, xdot) of the hip relative to the stance ankle, now."""
        plan = self.plan_
        return lipm_state(plan.x0, plan.xdot0, self.phase, plan.Tc)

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
        hip_w, knee_w, ankle_w = joint_angles(swing, 0.0)
        s = 3 * plan.stance
        w = 3 * (1 - plan.stance)
        self.q_des[s : s + 3] = [hip_s + self.posture, knee_s, ankle_s]
        self.q_des[w : w + 3] = [hip_w, knee_w, ankle_w]

    # -- leg exchange ------------------------------------------------------------------
    def _first_plan(self, obs: Observation) -> StepPlan:
        g = self.params.gait
        return self._plan(obs, stance=0, x0=g.x0, xdot0=g.xdot0)

    def _next_plan(self, obs: Observation) -> StepPlan:
        """Thesis hand-over (ideal LIPM): x0' = -p, xdot0' = the LIPM's predicted end speed."""
        old = self.plan_
        _, v_end = lipm_state(old.x0, old.xdot0, old.gait.T_step, old.Tc)
        return self._plan(obs, stance=1 - old.stance, x0=-old.p, xdot0=v_end)

    def _plan(self, obs: Observation, stance: int, x0: float, xdot0: float) -> StepPlan:
        gait = self.params.gait
        Tc = time_constant(gait.h_c, self.params.robot.g)
        stance_x = obs.ankles[stance][0]
        swing_x, swing_z = obs.ankles[1 - stance]
        x_end, v_next = lipm_state(x0, xdot0, gait.T_step, Tc)
        p = thesis_foot_placement(v_next, gait.v_d, gait.T_step, Tc)
        return StepPlan(
            stance=stance,
            t_start=obs.t,
            stance_x=stance_x,
            x0=x0,
            xdot0=xdot0,
            x_fs=swing_x - stance_x,
            z_fs=max(swing_z - sole_height(self.params), 0.0),
            x_fe=x_end + p,
            p=p,
            gait=gait,
            Tc=Tc,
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
        for i, (kp, kd, q_d, qi, w) in enumerate(zip(self._kp, self._kd, self.q_des, q, qdot)):
            rates[i] = low_pass(rates[i], w, a)
            u.append(pd_output(kp, kd, q_d, qi, rates[i]))
        return u
