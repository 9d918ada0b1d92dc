"""What every physics engine's simulation shares: the control tick, telemetry, falls and the overlay.

Gymnasium's shape: `reset(params, seed)` rebuilds the world, `step()` advances one control
tick of `substeps` fixed physics steps. An engine subclasses `SimulationCore` and supplies
the world (`bodies.RobotBodies`), and may run a tick's physics steps its own way
(`_physics_tick`). The controller is the same object on every engine.

The joints are reached only through a servo source (`_servo`): the walking controller under
`step`, or a policy's `JointCommands` under `step_commanded` (Gymnasium's `biped.gym`), each
with `servo()` and the gains, targets and filtered rates the compiled servo reads.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..commands import JointCommands
from ..controller import Controller, Observation, StepPlan
from ..kinematics import segment_end
from ..lipm import capture_point
from ..params import Params, live_params
from ..robot import LEGS, sole_centre
from ..telemetry import StepRecord, Telemetry, Tick
from ..terrain import Terrain, terrain_profile
from .bodies import BodyState, RobotBodies, finite

MAX_PITCH = 1.0  # rad, torso lean counted as a fall
TOUCHDOWN_AFTER = 0.25  # share of T_step before a swing foot's contact counts as its touchdown (not its lift-off)
LINE_MARGIN = 0.3  # m, how far the drawn constraint line reaches beyond the swing foot's start and target
IDLE = [0.0] * 6  # motor commands once the robot has fallen
BLOW_UP = "physics blow-up (non-finite or runaway state)"


@dataclass(frozen=True)
class Fall:
    """How a walk ended: simulated time, steps completed and the reason."""

    time: float
    steps: int
    reason: str

    @property
    def blow_up(self) -> bool:
        """True when the physics diverged; the world is then frozen until reset."""
        return self.reason == BLOW_UP


@dataclass(frozen=True)
class Overlay:
    """The LIPM picture of the current instant, in world (x, z) metres."""

    stance: str
    stance_foot: tuple[float, float]
    pivot: tuple[float, float]  # the LIPM's centre of pressure: the stance ankle plus the ankle strategy's offset u
    hip: tuple[float, float]  # the torso's centre, the LIPM point the controller steers
    target_foot: tuple[float, float]  # the centre of the target footstep's sole
    swing_path: list[tuple[float, float]]
    capture_point: float
    constraint_line: tuple[tuple[float, float], tuple[float, float]]  # the hip's line z = k x + z_c over the step


class SimulationCore(RobotBodies):
    """One biped on the ground of its parameters (`biped.terrain`) under the walking controller,
    on the engine a subclass builds."""

    def __init__(
        self, params: Params | None = None, seed: int = 0, max_ticks: int | None = None, max_steps: int | None = None
    ) -> None:
        """`max_ticks` and `max_steps` bound the telemetry buffers (None keeps everything)."""
        self.params = self.requested = params or Params()
        self.seed = seed
        self.max_ticks, self.max_steps = max_ticks, max_steps
        self.reset()

    # -- public API --------------------------------------------------------------------
    def reset(self, params: Params | None = None, seed: int | None = None) -> None:
        """Rebuild the world at time 0; the same parameters and seed give the same run.

        Without `params`, the last parameters given to `set_params` (or the constructor) are used.
        """
        self.params = self.requested = params or self.requested
        if seed is not None:
            self.seed = seed
        self.terrain: Terrain = terrain_profile(self.params.ground)
        r = self.params.robot
        self._speeds = (r.omega_hip, r.omega_knee, r.omega_ankle) * 2  # each joint's speed limit, JOINTS order
        self._build()
        self._index_bodies()
        self._state = self._read_bodies()  # body states at the end of the last tick
        self.ticks = 0
        self.time = 0.0
        self.fall: Fall | None = None
        self.telemetry = Telemetry(self.max_ticks, self.max_steps)
        self._impulse = 0.0
        self._tau = [0.0] * 6
        obs = self._observe()
        self.controller = Controller(self.params, obs, self.terrain)
        self._servo: Controller | JointCommands = self.controller  # what the joint servo takes its commands from
        self._last_tick = self._tick()
        self._path_plan: object = None  # the plan `_path` (the overlay's swing path) was drawn for
        self._path: list[tuple[float, float]] = []
        self.start_x = self.com_state()[0]
        self._step_start = (0.0, self.start_x)
        self._touchdown: float | None = None

    def _initial_speed(self) -> float:
        """xdot(0) with the seeded noise `init_noise` (m/s): every body starts at it."""
        p = self.params
        return p.gait.xdot0 + p.sim.init_noise * float(np.random.default_rng(self.seed).standard_normal())

    @property
    def step_count(self) -> int:
        """Walking steps completed."""
        return self.controller.steps

    def set_params(self, params: Params) -> None:
        """Change parameters live: gains and v_d at the next tick, h_c and T_step at the next step.

        Parameters that apply at reset (robot, time steps, x0, ...) wait for the next `reset()`.
        """
        self.requested = params
        self.params = live_params(self.params, params)

    def push(self, impulse: float) -> None:
        """Queue a horizontal impulse (N s, + forward) on the torso for the next tick."""
        self._impulse += impulse

    def step(self) -> Tick:
        """Advance one control tick and return its telemetry record.

        After a physics blow-up the world stays frozen at its last finite state.
        """
        if self.fall is not None and self.fall.blow_up:
            return self._last_tick
        p = self.params
        obs = self._observe()
        before = self.controller.plan_
        if self.fall is None and self.controller.update(obs, p, p.sim.control_dt):
            self._record_step(before, obs)
        state, is_finite = self._advance(p, self._physics_tick)
        self._check_touchdown()
        self._end_tick(state, is_finite, record=True)
        return self._last_tick

    def step_commanded(self, commands: JointCommands, record: bool = True) -> Tick | None:
        """Advance one control tick with the joints under a policy's `commands` instead of the walking controller.

        The controller does not plan meanwhile: its plan, and so the telemetry's reference and the
        overlay, stand still. Pushes, falls and blow-ups as under `step`. Without `record` no
        telemetry record is made (None is returned; `last_tick` stays): the caller reads the state.
        """
        if self.fall is not None and self.fall.blow_up:
            return self._last_tick
        self._servo = commands
        try:
            state, is_finite = self._advance(self.params, lambda p: self._commanded_tick(p, commands))
        finally:
            self._servo = self.controller
        self._end_tick(state, is_finite, record)
        return self._last_tick if record or not is_finite else None

    def _advance(
        self, p: Params, physics: Callable[[Params], tuple[list[BodyState], bool]]
    ) -> tuple[list[BodyState], bool]:
        """The queued push, a tick's physics steps (`physics`: states and whether finite) and the clock a tick on."""
        if self._impulse:
            self._apply_push(self._impulse)
            self._impulse = 0.0
        result = physics(p)
        self.ticks += 1
        self.time = self.ticks * p.sim.control_dt
        return result

    def _end_tick(self, state: list[BodyState], is_finite: bool, record: bool) -> None:
        """The tick's states kept, its telemetry record made (`record`) and a fall checked; a blow-up when not
        finite (the world then stays at its last finite state)."""
        if not is_finite:
            self.fall = Fall(time=self.time, steps=self.step_count, reason=BLOW_UP)
            return
        self._state = state
        if record:
            self._last_tick = self._tick()
            self.telemetry.ticks.append(self._last_tick)
        if self.fall is None:
            self._check_fall()

    @property
    def last_tick(self) -> Tick:
        """The telemetry record of the last finite tick (of time 0 after a reset)."""
        return self._last_tick

    def observation(self) -> Observation:
        """What the walking controller measures now (world coordinates), as of the last finite tick."""
        return self._observe()

    def overlay(self) -> Overlay:
        """Stance foot, LIPM pivot, hip, target footstep, planned swing path and capture point, for drawing.

        Drawn from the last finite state; the swing path is computed once per plan.
        """
        c = self.controller
        plan = c.plan_
        if self._path_plan is not plan:
            T = plan.gait.T_step
            self._path, self._path_plan = [c.swing_target(T * i / 16) for i in range(17)], plan
        _, x, z, vx, _ = self._state[0]
        ends = (plan.x_fs - LINE_MARGIN, plan.x_fe + LINE_MARGIN)
        ahead = sole_centre(self.params)  # the target sole's centre from its ankle, along the ground under it
        return Overlay(
            stance=c.stance_leg,
            stance_foot=(plan.stance_x, plan.ground_s),
            pivot=(plan.stance_x + plan.u, plan.ground_s),
            hip=(x, z),
            target_foot=(plan.stance_x + plan.x_fe + ahead, plan.ground_e + ahead * math.tan(plan.tilt_e)),
            swing_path=self._path,
            capture_point=capture_point(x, vx, plan.Tc),
            constraint_line=(
                (plan.stance_x + ends[0], c.line_height(ends[0])),
                (plan.stance_x + ends[1], c.line_height(ends[1])),
            ),
        )

    def climb(self) -> float:
        """Height climbed (m): the ground under the CoM now less the ground under it at the start."""
        return self.terrain.climb(self.start_x, self.com_state()[0])

    def _physics_tick(self, p: Params) -> tuple[list[BodyState], bool]:
        """A tick's physics steps, each under the joint servo: the bodies' states and whether they are finite."""
        for _ in range(p.sim.substeps):
            self._servo_step(p)
        state = self._read_bodies()
        return state, finite(state)

    def _commanded_tick(self, p: Params, commands: JointCommands) -> tuple[list[BodyState], bool]:
        """A tick's physics steps under a policy's `commands` (`_servo` is them): by default `_physics_tick`."""
        return self._physics_tick(p)

    def _servo_commands(self, angles: list[float], rates: list[float]) -> list[float]:
        """The joint servo's motor commands u (JOINTS order) from every body's angle and rate, the ground's last.

        All zero once the robot has fallen.
        """
        if self.fall is not None:
            return IDLE
        return self._servo.servo(self._across_joints(angles), self._across_joints(rates), rates[0])

    def _observe(self) -> Observation:
        state = self._state
        half = self.params.robot.shin_l / 2
        ankles = []
        for index in self._shins:
            angle, x, z = state[index][:3]
            ankles.append(segment_end(x, z, angle, half))
        angle, x, z, vx, vz = state[0]
        return Observation(
            t=self.time,
            hip=(x, z),
            hip_velocity=(vx, vz),
            torso_angle=angle,
            ankles=(ankles[0], ankles[1]),
            contacts=(self._contacts[0] > 0, self._contacts[1] > 0),
        )

    def _tick(self) -> Tick:
        c = self.controller
        state = self._state
        x, z, vx, _ = self.com_state()
        _, v_ref = c.reference()
        angles = [s[0] for s in state]
        angles.append(0.0)
        torso = state[0]
        return Tick(
            t=self.time,
            x_com=x,
            z_com=z,
            vx_com=vx,
            x_hip=torso[1],
            vx_hip=torso[3],
            v_d=self.params.gait.v_d,
            v_ref=v_ref,
            torso_pitch=-torso[0],
            stance=c.stance_leg,
            step=c.steps,
            ik_clamped=not c.ik_reachable,
            q_des=tuple(c.q_des),
            q=self._across_joints(angles),
            tau=tuple(self._motor_torques()),
        )

    def _check_touchdown(self) -> None:
        c = self.controller
        swing = 1 - c.plan_.stance
        if self._touchdown is None and self._contacts[swing] > 0 and c.phase > TOUCHDOWN_AFTER * c.plan_.gait.T_step:
            self._touchdown = self.time

    def _record_step(self, before: StepPlan, obs: Observation) -> None:
        c = self.controller
        new = c.plan_
        t0, x0 = self._step_start
        x_com = self.com_state()[0]
        self.telemetry.steps.append(
            StepRecord(
                index=c.steps,
                stance=LEGS[before.stance],
                t_start=t0,
                t_end=obs.t,
                t_touchdown=self._touchdown if self._touchdown is not None else obs.t,
                x_touchdown=new.stance_x,
                x_target=before.stance_x + before.x_fe,
                p_cmd=before.p,
                p_act=new.stance_x - obs.hip[0],
                v_touchdown=obs.hip_velocity[0],
                v_mean=(x_com - x0) / max(obs.t - t0, 1e-9),
                v_d=self.params.gait.v_d,
            )
        )
        self._step_start = (obs.t, x_com)
        self._touchdown = None

    def _check_fall(self) -> None:
        angle, x, z, _, _ = self._state[0]
        reason, low = "", 0.5 * self.params.gait.h_c
        if self._part_contact:
            reason = "a part other than a foot touched the ground"
        elif z - self.terrain.top < low and z - self.terrain.height(x) < low:  # the top bounds the ground under x
            reason = "torso too low"
        elif abs(angle) > MAX_PITCH:
            reason = "torso tilted too far"
        if reason:
            self.fall = Fall(time=self.time, steps=self.step_count, reason=reason)
