"""The joints' side of the walking controller: targets once a control tick, the joint servo once a physics step.

The stance leg holds the hip on the constraint line by inverse kinematics, the swing leg
follows the PTA to the planned target, the posture integral rides on the stance hip; the
joint PD on low-pass-filtered velocity turns the targets into motor commands (`servo`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..kinematics import LegAngles, extension_rate, joint_angles, leg_ik
from ..laws import PRELOADED_ANKLE
from ..lipm import lipm_state_cop
from ..params import GaitParams, Params
from ..pd import low_pass, pd_output, preload
from ..robot import sole_height, total_mass
from ..swing import cubic_blend, pta_x, pta_z
from .planner import StepPlanner

_EDGE_MARGIN = 0.05  # m, how far beyond the sole's ends the swing foot keeps above a stair's edge
_RATE_FEEDFORWARD_SHARE = 0.7  # share of the stance ankle's damping brake cancelled (measured: docs/design.md)
_HEIGHT_EASE = 1.0  # share of the step over which the hip's height reference returns from the measured to the line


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


class JointTargets(StepPlanner):
    """The joints' half of the `Controller`: `q_des` and the gains of this tick, and the servo's filtered rates."""

    kp: list[float]
    kd: list[float]
    q_des: list[float]
    rates: list[float]
    posture: float
    torso_angle: float
    ik_reachable: bool
    bend_tuned: float
    _weight: tuple[Params | None, float]
    _last_stance: tuple[tuple, LegAngles | None]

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

    def lipm_path(self, n: int = 16) -> list[tuple[float, float]]:
        """The LIPM's predicted hip path over the current step, n + 1 world (x, z) points (`height_offset` included)."""
        plan = self.plan_
        T = plan.gait.T_step
        ts = [T * i / n for i in range(n + 1)]
        xs = (lipm_state_cop(plan.x0, plan.xdot0, t, plan.Tc, plan.u)[0] for t in ts)
        return [(plan.stance_x + x, self.line_height(x) + self.height_offset(t)) for x, t in zip(xs, ts)]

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
