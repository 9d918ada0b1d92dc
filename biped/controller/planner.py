"""The step planner: where and when the swing foot lands, from the LIPM's prediction and the law's answer.

The step lasts T_step, or less where the hip would pass the stance leg's reach or the
placement p_max, or as a tread's fixed foothold asks (step timing adaptation, Khadiv et al.
2016); the target moves onto the ground's footholds (`Terrain.foothold`). Decisions:
docs/design.md, "The walking envelope".
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

from .. import placement
from ..laws import ANKLE, PRELOADED_ANKLE, Aim, AnkleStrategy, Law, law_for
from ..lipm import lipm_state, lipm_state_cop, time_constant
from ..params import Params
from ..pd import SPEED_MOTORS
from ..reach import half_step_max
from ..robot import sole_centre, sole_height, sole_reach
from ..terrain import Terrain
from .plan import Observation, StepPlan

_K_MIN_SPAN = 0.05  # m, a shorter step takes the constraint line's slope from the ground under the stance foot
_OVERHANG = 0.5  # share of the half foot that may hang over a tread's edge where the ground drops away
_LANDING_LAG = 0.125  # m, how far short of a fixed foothold the swing lands at most (measured: docs/design.md)
_STEP_TIME_RANGE = (0.7, 2.0)  # shortest and longest step on stairs, as shares of T_step
_PUSH_STEP_MIN = 0.75  # shortest step the capture bound may cut a step to, a share of T_step
_BISECTIONS = 20  # halvings of a step duration's bracket (`bisect`): on stairs, within the reach and the capture bound
_REACH_TIME_MIN = 0.5  # shortest step the stance leg's reach may ask for, as a share of T_step


def bisect(holds: Callable[[float], bool], lo: float, hi: float) -> tuple[float, float]:
    """(lo, hi) halved `_BISECTIONS` times about where `holds` stops being true: holds(lo), not holds(hi)."""
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if holds(mid) else (lo, mid)
    return lo, hi


class StepPlanner:
    """The planning half of the `Controller`: the plan of a step (`_plan`) and its LIPM reference (`reference`)."""

    params: Params
    terrain: Terrain
    ankles: bool  # the robot's ankles are driven by a servo
    model: placement.StepModel  # the regression law's fitted step map
    plan_: StepPlan
    phase: float  # s into the step
    _stairs: tuple[Params | None, bool]
    _last_reference: tuple[tuple, tuple[float, float]]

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
