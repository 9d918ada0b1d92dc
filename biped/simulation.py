"""The biped in pymunk: the only module of `biped` that imports the physics engine.

Gymnasium's shape: `reset(params, seed)` rebuilds the world, `step()` advances one
control tick of `substeps` fixed physics steps. Each physics step runs the
controller's joint servo (PD on filtered velocity) and applies its output through
the chosen motor model. The robot moves only by gravity, ground contact and its
joint motors.

Decisions on the engine:
- pymunk multiplies the two shapes' friction coefficients (Box2D takes their
  geometric mean), so the ground carries the thesis's friction mu and the robot's
  parts 1.0: the foot-ground contact has mu.
- collision_slop is 1 mm (pymunk's default of 0.1 length units is a tenth of a metre).
- The knee caps are rotary limits: knee = phi_shin - phi_thigh <= 0.
"""

from __future__ import annotations

import array
import math
from dataclasses import dataclass

import numpy as np
import pymunk
from pymunk import batch

from .controller import Controller, Observation, StepPlan
from .params import Params, live_params
from .pd import box2d_motor, torque_motor
from .robot import LEGS, body_sizes, has_feet, initial_pose, point_foot_radius, segments
from .telemetry import StepRecord, Telemetry, Tick
from .terrain import Terrain, terrain_profile

_GROUND, _FOOT, _PART = 1, 2, 3
_KNEE_MIN = -2.9  # rad, the most a knee can fold
_MAX_PITCH = 1.0  # rad, torso lean counted as a fall
_MAX_SPEED = 50.0  # m/s, faster than this is a physics blow-up
_LINE_MARGIN = 0.3  # m, how far the drawn constraint line reaches beyond the swing foot's start and target
_IDLE = [0.0] * 6  # motor commands once the robot has fallen
_RATES = batch.BodyFields.ANGLE | batch.BodyFields.ANGULAR_VELOCITY
_TORQUE = batch.BodyFields.TORQUE
_POSE = batch.BodyFields.ANGLE | batch.BodyFields.POSITION | batch.BodyFields.VELOCITY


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
    com: tuple[float, float]
    target_foot: tuple[float, float]
    swing_path: list[tuple[float, float]]
    capture_point: float
    constraint_line: tuple[tuple[float, float], tuple[float, float]]  # the hip's line z = k x + z_c over the step


class Simulation:
    """One biped on the ground of its parameters (`biped.terrain`) under the walking controller."""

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
        self._build()
        self._state = self._read_bodies()  # body states at the end of the last tick
        self.ticks = 0
        self.time = 0.0
        self.fall: Fall | None = None
        self.telemetry = Telemetry(self.max_ticks, self.max_steps)
        self._impulse = 0.0
        self._tau = [0.0] * 6
        obs = self._observe()
        self.controller = Controller(self.params, obs, self.terrain)
        self._last_tick = self._tick()
        self._path_plan: object = None  # the plan `_path` (the overlay's swing path) was drawn for
        self._path: list[tuple[float, float]] = []
        self.start_x = self._com(self._state)[0]
        self._step_start = (0.0, self.start_x)
        self._touchdown: float | None = None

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
        if self._impulse:
            self._torso.apply_impulse_at_world_point((self._impulse, 0.0), self._torso.position)
            self._impulse = 0.0
        for _ in range(p.sim.substeps):
            self._servo_step(p)
        self.ticks += 1
        self.time = self.ticks * p.sim.control_dt
        self._check_touchdown()
        state = self._read_bodies()
        if not _finite(state):
            self.fall = Fall(time=self.time, steps=self.step_count, reason=BLOW_UP)
            return self._last_tick
        self._state = state
        tick = self._last_tick = self._tick()
        self.telemetry.ticks.append(tick)
        if self.fall is None:
            self._check_fall()
        return tick

    def idle_physics(self, n: int) -> None:
        """Advance `n` physics steps with the motors off and no controller (for benchmarks)."""
        for _ in range(n):
            self._space.step(self.params.sim.dt)

    def poses(self) -> dict[str, tuple[float, float, float]]:
        """World pose (x, z, angle) of every body by name, as of the last finite tick."""
        return {name: (x, z, angle) for name, (angle, x, z, _, _) in zip(self._bodies, self._state)}

    def body_sizes(self) -> dict[str, tuple[float, float]]:
        """Box size (along body x, along body z) of every body by name (m)."""
        return body_sizes(self.params)

    def overlay(self) -> Overlay:
        """Stance foot, LIPM pivot, CoM, target footstep, planned swing path and capture point, for drawing.

        Drawn from the last finite state; the swing path is computed once per plan.
        """
        c = self.controller
        plan = c.plan_
        if self._path_plan is not plan:
            T = plan.gait.T_step
            self._path, self._path_plan = [c.swing_target(T * i / 16) for i in range(17)], plan
        _, x, z, vx, _ = self._state[0]
        ends = (plan.x_fs - _LINE_MARGIN, plan.x_fe + _LINE_MARGIN)
        return Overlay(
            stance=c.stance_leg,
            stance_foot=(plan.stance_x, plan.ground_s),
            pivot=(plan.stance_x + plan.u, plan.ground_s),
            com=(x, z),
            target_foot=(plan.stance_x + plan.x_fe, plan.ground_e),
            swing_path=self._path,
            capture_point=x + plan.Tc * vx,
            constraint_line=(
                (plan.stance_x + ends[0], c.line_height(ends[0])),
                (plan.stance_x + ends[1], c.line_height(ends[1])),
            ),
        )

    def climb(self) -> float:
        """Height climbed (m): the ground under the CoM now less the ground under it at the start."""
        return self.terrain.climb(self.start_x, self._com(self._state)[0])

    # -- building ----------------------------------------------------------------------
    def _build(self) -> None:
        p, r = self.params, self.params.robot
        space = pymunk.Space()
        space.gravity = (0.0, -r.g)
        space.iterations = p.sim.iterations
        space.collision_slop = 0.001
        self.terrain: Terrain = terrain_profile(p.ground)
        space.add(*_ground_shapes(space.static_body, self.terrain, r.mu))
        pose = initial_pose(p)
        rng = np.random.default_rng(self.seed)
        vx = p.gait.xdot0 + p.sim.init_noise * float(rng.standard_normal())
        robot_filter = pymunk.ShapeFilter(group=1)
        self._bodies: dict[str, pymunk.Body] = {}
        self._feet: dict[pymunk.Body, int] = {}
        for seg in segments(p):
            body = pymunk.Body(seg.mass, pymunk.moment_for_box(seg.mass, seg.size))
            x, z, angle = pose.bodies[seg.name]
            body.position, body.angle, body.velocity = (x, z), angle, (vx, 0.0)
            shapes = [pymunk.Poly.create_box(body, seg.size)]
            is_foot = seg.name.endswith("foot")
            if seg.name.endswith("shin") and not has_feet(p):
                shapes.append(pymunk.Circle(body, point_foot_radius(p), (0.0, -seg.size[1] / 2)))
            for i, shape in enumerate(shapes):
                shape.friction = 1.0
                shape.filter = robot_filter
                shape.collision_type = _FOOT if is_foot or i == 1 else _PART
            space.add(body, *shapes)
            self._bodies[seg.name] = body
            if is_foot or len(shapes) == 2:
                self._feet[body] = LEGS.index(seg.name.split("/")[0])
        self._torso = self._bodies["torso"]
        self._motors: list[pymunk.SimpleMotor | None] = []
        for leg in LEGS:
            self._add_leg_joints(space, leg)
        self._contacts = [0, 0]
        self._part_contact = False
        space.on_collision(_FOOT, _GROUND, begin=self._foot_begin, separate=self._foot_separate)
        space.on_collision(_PART, _GROUND, begin=self._part_begin)
        self._space = space
        self._body_list = list(self._bodies.values())
        self._chain = self._joint_chain()
        self._buffer = batch.Buffer()
        self._torques = array.array("d", bytes(8 * (len(self._body_list) + 1)))
        self._torque_buffer = batch.Buffer()
        self._torque_buffer.set_float_buf(self._torques)
        speeds = (r.omega_hip, r.omega_knee, r.omega_ankle)
        self._speeds = speeds + speeds
        self._mass_list = [b.mass for b in self._body_list]
        self._mass = sum(self._mass_list)
        names = list(self._bodies)
        self._shins = [names.index(f"{leg}/shin") for leg in LEGS]

    def _add_leg_joints(self, space: pymunk.Space, leg: str) -> None:
        p, r = self.params, self.params.robot
        torso, thigh, shin = self._torso, self._bodies[f"{leg}/thigh"], self._bodies[f"{leg}/shin"]
        knee = thigh.local_to_world((0.0, -r.thigh_l / 2))
        ankle = shin.local_to_world((0.0, -r.shin_l / 2))
        joints: list[pymunk.Constraint] = [
            pymunk.PivotJoint(torso, thigh, torso.position),
            pymunk.PivotJoint(thigh, shin, knee),
            pymunk.RotaryLimitJoint(thigh, shin, _KNEE_MIN, 0.0),
        ]
        pairs = [(torso, thigh), (thigh, shin)]
        if has_feet(p):
            foot = self._bodies[f"{leg}/foot"]
            joints.append(pymunk.PivotJoint(shin, foot, ankle))
            if p.variant == "feet-no-ankle-control":
                joints.append(pymunk.RotaryLimitJoint(shin, foot, r.xi_fixed, r.xi_fixed))
            else:
                pairs.append((shin, foot))
        for a, b in pairs:
            motor = pymunk.SimpleMotor(a, b, 0.0) if p.sim.motor == "box2d" else None
            if motor is not None:
                motor.max_force = 0.0
                joints.append(motor)
            self._motors.append(motor)
        if len(pairs) == 2:
            self._motors.append(None)
        space.add(*joints)

    def _joint_chain(self) -> list[tuple[int, int]]:
        """(parent, child) body indices of the six joints in JOINTS order; (-1, -1) for no joint.

        Index -1 is the static body, last in pymunk's batch order.
        """
        names = list(self._bodies)
        chain = []
        for leg in LEGS:
            t, s, f = (names.index(f"{leg}/{n}") if f"{leg}/{n}" in names else -1 for n in ("thigh", "shin", "foot"))
            chain += [(0, t), (t, s), (s, f) if f >= 0 else (-1, -1)]
        return chain

    # -- contact callbacks -------------------------------------------------------------
    def _foot_begin(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
        self._contacts[self._feet[arbiter.shapes[0].body]] += 1

    def _foot_separate(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
        leg = self._feet.get(arbiter.shapes[0].body)  # None while the space is torn down
        if leg is not None:
            self._contacts[leg] -= 1

    def _part_begin(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
        self._part_contact = True

    # -- stepping ----------------------------------------------------------------------
    def _servo_step(self, p: Params) -> None:
        """One physics step with the joint servo: read the bodies, command the motors, step.

        pymunk's batch calls read and write every body at once, the static body last
        (its angle and rate are 0, and it takes a zero torque).
        """
        buf = self._buffer
        buf.clear()
        batch.get_space_bodies(self._space, _RATES, buf)
        state = memoryview(buf.float_buf()).cast("d").tolist()
        angles, rates = state[0::2], state[1::2]
        chain = self._chain
        q = [angles[child] - angles[parent] for parent, child in chain]
        qdot = [rates[child] - rates[parent] for parent, child in chain]
        u = self.controller.servo(q, qdot, rates[0]) if self.fall is None else _IDLE
        r = p.robot
        if p.sim.motor == "box2d":
            for motor, speed, ui in zip(self._motors, self._speeds, u):
                if motor is not None:
                    rate, cap = box2d_motor(ui, speed, r.tau_max)
                    motor.rate, motor.max_force = -rate, cap
        else:
            tau = self._tau = [torque_motor(ui, r.tau_max) for ui in u]
            torques = [0.0] * len(angles)
            for (parent, child), t in zip(chain, tau):
                torques[child] += t
                torques[parent] -= t
            torques[-1] = 0.0
            self._torques[:] = array.array("d", torques)
            batch.set_space_bodies(self._space, _TORQUE, self._torque_buffer)
        self._space.step(p.sim.dt)

    def _motor_torques(self) -> list[float]:
        """Box2D motor model: the torque each motor applied in the last physics step (N m)."""
        dt = self.params.sim.dt
        return [m.impulse / dt if m is not None else 0.0 for m in self._motors]

    def _read_bodies(self) -> list[tuple[float, ...]]:
        """(angle, x, z, vx, vz) of every body in build order, in one batch read."""
        buf = self._buffer
        buf.clear()
        batch.get_space_bodies(self._space, _POSE, buf)
        flat = memoryview(buf.float_buf()).cast("d").tolist()
        return [tuple(flat[i : i + 5]) for i in range(0, 5 * len(self._body_list), 5)]

    def _observe(self) -> Observation:
        state = self._state
        half = self.params.robot.shin_l / 2
        ankles = []
        for index in self._shins:
            angle, x, z = state[index][:3]
            ankles.append((x + half * math.sin(angle), z - half * math.cos(angle)))
        angle, x, z, vx, vz = state[0]
        return Observation(
            t=self.time,
            hip=(x, z),
            hip_velocity=(vx, vz),
            torso_angle=angle,
            ankles=(ankles[0], ankles[1]),
            contacts=(self._contacts[0] > 0, self._contacts[1] > 0),
        )

    def _com(self, state: list[tuple[float, ...]]) -> tuple[float, float, float]:
        """Whole-body CoM (x, z) and forward velocity."""
        x = z = vx = 0.0
        for (_, bx, bz, bvx, _), m in zip(state, self._mass_list):
            x += m * bx
            z += m * bz
            vx += m * bvx
        return x / self._mass, z / self._mass, vx / self._mass

    def _tick(self) -> Tick:
        c = self.controller
        state = self._state
        x, z, vx = self._com(state)
        _, v_ref = c.reference()
        angles = [s[0] for s in state] + [0.0]
        q = tuple(angles[child] - angles[parent] for parent, child in self._chain)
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
            q=q,
            tau=tuple(self._motor_torques() if self.params.sim.motor == "box2d" else self._tau),
        )

    def _check_touchdown(self) -> None:
        c = self.controller
        swing = 1 - c.plan_.stance
        if self._touchdown is None and self._contacts[swing] > 0 and c.phase > 0.25 * c.plan_.gait.T_step:
            self._touchdown = self.time

    def _record_step(self, before: StepPlan, obs: Observation) -> None:
        c = self.controller
        new = c.plan_
        t0, x0 = self._step_start
        x_com = self._com(self._state)[0]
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
        reason = ""
        if self._part_contact:
            reason = "a part other than a foot touched the ground"
        elif z - self.terrain.height(x) < 0.5 * self.params.gait.h_c:
            reason = "torso too low"
        elif abs(angle) > _MAX_PITCH:
            reason = "torso tilted too far"
        if reason:
            self.fall = Fall(time=self.time, steps=self.step_count, reason=reason)


def _ground_shapes(body: pymunk.Body, terrain: Terrain, mu: float) -> list[pymunk.Segment]:
    """The terrain's pieces as static segments with the ground's friction, neighbours joined.

    Joined neighbours (`set_neighbors`) keep a foot from catching on the vertex between two pieces.
    """
    pieces = terrain.pieces()
    shapes = [pymunk.Segment(body, a, b, 0.0) for a, b in pieces]
    for i, shape in enumerate(shapes):
        shape.friction = mu
        shape.collision_type = _GROUND
        if len(shapes) > 1:
            shape.set_neighbors(
                pieces[i - 1][0] if i > 0 else pieces[i][0], pieces[i + 1][1] if i + 1 < len(shapes) else pieces[i][1]
            )
    return shapes


def _finite(state: list[tuple[float, ...]]) -> bool:
    """True when every body's pose and velocity is finite and no body runs away."""
    return all(math.isfinite(v) for body in state for v in body) and all(
        abs(body[3]) < _MAX_SPEED and abs(body[4]) < _MAX_SPEED for body in state
    )
