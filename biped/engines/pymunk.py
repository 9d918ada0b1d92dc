"""The biped in pymunk: the only module of `biped` that imports pymunk.

The control tick, telemetry, falls and overlay are the engine-independent
`engines.core.SimulationCore`; this module builds the world in pymunk. Each physics
step runs the controller's joint servo (PD on filtered velocity) and applies its
output through the chosen motor model; with the torque model a tick's physics
steps run in one compiled call (`biped.servo_kernel`), the Python servo being the
reference. The robot moves only by gravity, ground contact and its joint motors.

Friction, collision slop and the knee caps are decisions on the engine: docs/design.md.
"""

from __future__ import annotations

import array

import numpy as np
import pymunk
from pymunk import batch

from .. import servo_kernel
from ..commands import JointCommands
from ..params import Params
from ..pd import SPEED_MOTORS, torque_motor
from ..robot import LEGS, ankles_held, has_feet, initial_pose, point_foot_radius, segments
from ..terrain import Terrain
from .bodies import KNEE_MIN, MAX_SPEED, BodyState
from .core import SimulationCore

_GROUND, _FOOT, _PART = 1, 2, 3
_RATES = batch.BodyFields.ANGLE | batch.BodyFields.ANGULAR_VELOCITY
_TORQUE = batch.BodyFields.TORQUE
_POSE = batch.BodyFields.ANGLE | batch.BodyFields.POSITION | batch.BodyFields.VELOCITY


class Simulation(SimulationCore):
    """One biped on the ground of its parameters under the walking controller, in pymunk."""

    def __init__(
        self,
        params: Params | None = None,
        seed: int = 0,
        max_ticks: int | None = None,
        max_steps: int | None = None,
        compiled: bool | None = None,
    ) -> None:
        """`max_ticks` and `max_steps` bound the telemetry buffers (None keeps everything).

        `compiled` picks the joint servo of the torque motor model: the compiled kernel
        (`biped.servo_kernel`) or the Python reference; None takes the kernel when numba is there.
        Both give the same run bit for bit; the Box2D motor models always run in Python.
        """
        if compiled and not servo_kernel.AVAILABLE:
            raise RuntimeError("the compiled servo needs numba: pip install numba")
        self.compiled = servo_kernel.AVAILABLE if compiled is None else compiled
        super().__init__(params, seed, max_ticks, max_steps)

    def _physics_tick(self, p: Params) -> tuple[list[BodyState], bool]:
        if self.compiled and p.sim.motor == "torque":
            return self._compiled_tick(p)
        return super()._physics_tick(p)

    def _commanded_tick(self, p: Params, commands: JointCommands) -> tuple[list[BodyState], bool]:
        if self.compiled and p.sim.motor == "torque":
            return self._compiled_tick(p) if commands.torques is None else self._torque_tick(p, commands.torques)
        return super()._commanded_tick(p, commands)

    def idle_physics(self, n: int) -> None:
        """Advance `n` physics steps with the motors off and no controller (for benchmarks)."""
        for _ in range(n):
            self._space.step(self.params.sim.dt)

    # -- building ----------------------------------------------------------------------
    def _build(self) -> None:
        p, r = self.params, self.params.robot
        space = pymunk.Space()
        space.gravity = (0.0, -r.g)
        space.iterations = p.sim.iterations
        space.collision_slop = 0.001
        space.add(*_ground_shapes(space.static_body, self.terrain, r.mu))
        pose = initial_pose(p)
        vx = self._initial_speed()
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
        self._buffer = batch.Buffer()
        self._torques = array.array("d", bytes(8 * (len(self._body_list) + 1)))
        self._torque_buffer = batch.Buffer()
        self._torque_buffer.set_float_buf(self._torques)

    def _index_bodies(self) -> None:
        super()._index_bodies()
        if self.compiled:
            self._kernel_args = self._kernel_addresses()
            # the kernel's servo array (`servo_kernel.servo_tick`), torques and body states, filled and read each tick
            self._kernel_io = (np.zeros(servo_kernel.SERVO_INPUTS), np.zeros(6), np.zeros((len(self._body_list), 5)))

    def _kernel_addresses(self) -> tuple[np.ndarray, int, np.ndarray, np.ndarray, np.ndarray]:
        """Chipmunk's function, space and body addresses and the joint chain, for the compiled servo."""
        ffi, lib = pymunk._chipmunk.ffi, pymunk._chipmunk.lib

        def address(pointer: object) -> int:
            return int(ffi.cast("intptr_t", pointer))

        functions = [address(ffi.addressof(lib, name)) for name in servo_kernel.CHIPMUNK_FUNCTIONS]
        static = len(self._body_list)  # the kernel's index of the static body (-1 in the batch order)
        parents = [static if parent < 0 else parent for parent, _ in self._chain]
        children = [static if child < 0 else child for _, child in self._chain]
        bodies = [address(body._body) for body in self._body_list]
        functions, bodies, parents, children = (
            np.array(v, dtype=np.intp) for v in (functions, bodies, parents, children)
        )
        return functions, address(self._space._space), bodies, parents, children

    def _add_leg_joints(self, space: pymunk.Space, leg: str) -> None:
        p, r = self.params, self.params.robot
        torso, thigh, shin = self._torso, self._bodies[f"{leg}/thigh"], self._bodies[f"{leg}/shin"]
        knee = thigh.local_to_world((0.0, -r.thigh_l / 2))
        ankle = shin.local_to_world((0.0, -r.shin_l / 2))
        joints: list[pymunk.Constraint] = [
            pymunk.PivotJoint(torso, thigh, torso.position),
            pymunk.PivotJoint(thigh, shin, knee),
            pymunk.RotaryLimitJoint(thigh, shin, KNEE_MIN, 0.0),
        ]
        pairs = [(torso, thigh), (thigh, shin)]
        if has_feet(p):
            foot = self._bodies[f"{leg}/foot"]
            joints.append(pymunk.PivotJoint(shin, foot, ankle))
            if ankles_held(p):
                joints.append(pymunk.RotaryLimitJoint(shin, foot, r.xi_fixed, r.xi_fixed))
            else:
                pairs.append((shin, foot))
        for a, b in pairs:
            motor = pymunk.SimpleMotor(a, b, 0.0) if p.sim.motor in SPEED_MOTORS else None
            if motor is not None:
                motor.max_force = 0.0
                joints.append(motor)
            self._motors.append(motor)
        if len(pairs) == 2:
            self._motors.append(None)
        space.add(*joints)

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
        u = self._servo_commands(state[0::2], state[1::2])
        chain = self._chain
        r = p.robot
        if p.sim.motor in SPEED_MOTORS:
            command = SPEED_MOTORS[p.sim.motor]
            for motor, speed, ui in zip(self._motors, self._speeds, u):
                if motor is not None:
                    rate, cap = command(ui, speed, r.tau_max)
                    motor.rate, motor.max_force = -rate, cap
        else:
            tau = self._tau = [torque_motor(ui, r.tau_max) for ui in u]
            torques = [0.0] * (len(state) // 2)
            for (parent, child), t in zip(chain, tau):
                torques[child] += t
                torques[parent] -= t
            torques[-1] = 0.0
            self._torques[:] = array.array("d", torques)
            batch.set_space_bodies(self._space, _TORQUE, self._torque_buffer)
        self._space.step(p.sim.dt)

    def _compiled_tick(self, p: Params) -> tuple[list[list[float]], bool]:
        """A control tick's physics steps with the torque motor model, in one compiled call.

        Returns the bodies' states as `_read_bodies` reads them and whether they are finite.
        """
        c, on = self._servo, self.fall is None
        servo, tau, state = self._kernel_io
        servo[:] = c.kp + c.kd + c.q_des + c.rates
        finite = servo_kernel.servo_tick(
            *self._kernel_args,
            servo,
            c.params.filter.a,
            p.robot.tau_max,
            p.sim.dt,
            p.sim.substeps,
            on,
            MAX_SPEED,
            tau,
            state,
        )
        if on:
            c.rates[:] = servo[servo_kernel.RATES_AT :].tolist()
        self._tau = tau.tolist()
        return state.tolist(), finite

    def _torque_tick(self, p: Params, torques: list[float]) -> tuple[list[list[float]], bool]:
        """A control tick's physics steps with the joints under held torques (`step_commanded`), compiled."""
        _, tau, state = self._kernel_io
        tau[:] = torques
        finite = servo_kernel.torque_tick(
            *self._kernel_args, p.robot.tau_max, p.sim.dt, p.sim.substeps, self.fall is None, MAX_SPEED, tau, state
        )
        self._tau = tau.tolist()
        return state.tolist(), finite

    def _apply_push(self, impulse: float) -> None:
        self._torso.apply_impulse_at_world_point((impulse, 0.0), self._torso.position)

    def _motor_torques(self) -> list[float]:
        """The torque model's clipped PD output, or the torque each Box2D-model motor applied (N m)."""
        if self.params.sim.motor not in SPEED_MOTORS:
            return self._tau
        dt = self.params.sim.dt
        return [m.impulse / dt if m is not None else 0.0 for m in self._motors]

    def _body_rates(self) -> list[float]:
        return [body.angular_velocity for body in self._body_list]

    def _read_bodies(self) -> list[tuple[float, ...]]:
        """(angle, x, z, vx, vz) of every body in build order, in one batch read."""
        buf = self._buffer
        buf.clear()
        batch.get_space_bodies(self._space, _POSE, buf)
        flat = memoryview(buf.float_buf()).cast("d").tolist()
        return [tuple(flat[i : i + 5]) for i in range(0, 5 * len(self._body_list), 5)]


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
