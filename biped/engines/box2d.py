"""The biped in Box2D, the engine the thesis ran on: the only module of `biped` that imports Box2D.

The same robot, controller and telemetry as the pymunk engine (`engines.core.SimulationCore`),
built in Box2D (pybox2d, the engine behind Gymnasium's BipedalWalker). Needs the `box2d` extra.
Where the thesis is silent, Gymnasium's BipedalWalker decides: its solver iterations, step
rate and motor models; the skins, friction mixing and joints are docs/design.md's, "The Box2D
back end".
"""

from __future__ import annotations

import Box2D
from Box2D import b2

from ..params import Params
from ..pd import SPEED_MOTORS, torque_motor
from ..robot import LEGS, ankles_held, has_feet, initial_pose, point_foot_radius, segments
from .bodies import KNEE_MIN, BodyState
from .core import SimulationCore

VELOCITY_ITERATIONS, POSITION_ITERATIONS = 180, 60  # Gymnasium's BipedalWalker
_NO_SELF_COLLISION = -1  # Box2D group index shared by the robot's fixtures
_GROUND = "ground"


class _Contacts(Box2D.b2ContactListener):
    """Counts each leg's foot contacts with the ground and notes any other part touching it."""

    def __init__(self) -> None:
        super().__init__()
        self.feet = [0, 0]
        self.part = False

    def _touch(self, contact: b2.contact, change: int) -> None:
        a, b = contact.fixtureA.userData, contact.fixtureB.userData
        other = b if a == _GROUND else a if b == _GROUND else None
        if isinstance(other, int):
            self.feet[other] += change
        elif other is not None and change > 0:
            self.part = True

    def BeginContact(self, contact: b2.contact) -> None:
        self._touch(contact, 1)

    def EndContact(self, contact: b2.contact) -> None:
        self._touch(contact, -1)


class Simulation(SimulationCore):
    """One biped on the ground of its parameters under the walking controller, in Box2D."""

    @property
    def _part_contact(self) -> bool:
        return self._listener.part

    def idle_physics(self, n: int) -> None:
        """Advance `n` physics steps with the motors off and no controller (for benchmarks)."""
        for joint in self._joints:
            if joint is not None:
                joint.motorEnabled = False
        for _ in range(n):
            self._world.Step(self.params.sim.dt, VELOCITY_ITERATIONS, POSITION_ITERATIONS)

    # -- building ----------------------------------------------------------------------
    def _build(self) -> None:
        p, r = self.params, self.params.robot
        self._listener = _Contacts()
        self._contacts = self._listener.feet
        world = b2.world(gravity=(0.0, -r.g), doSleep=False, contactListener=self._listener)
        ground = world.CreateStaticBody(position=(0.0, b2.linearSlop - b2.polygonRadius))
        for a, b in self.terrain.pieces():
            ground.CreateEdgeFixture(vertices=[a, b], friction=r.mu, userData=_GROUND)
        pose = initial_pose(p)
        vx = self._initial_speed()
        self._bodies: dict[str, b2.body] = {}
        for seg in segments(p):
            x, z, angle = pose.bodies[seg.name]
            body = world.CreateDynamicBody(position=(x, z), angle=angle, linearVelocity=(vx, 0.0))
            w, h = seg.size
            leg = LEGS.index(seg.name.split("/")[0]) if "/" in seg.name else None
            sole = leg if seg.name.endswith("foot") else "part"
            part = {"friction": r.mu_part, "groupIndex": _NO_SELF_COLLISION, "density": 1.0}
            core = (max(w / 2 - b2.polygonRadius, b2.linearSlop), max(h / 2 - b2.polygonRadius, b2.linearSlop))
            body.CreatePolygonFixture(box=core, userData=sole, **part)
            if seg.name.endswith("shin") and not has_feet(p):
                body.CreateCircleFixture(radius=point_foot_radius(p), pos=(0.0, -h / 2), userData=leg, **part)
            body.massData = b2.massData(mass=seg.mass, center=(0.0, 0.0), I=seg.mass * (w * w + h * h) / 12.0)
            self._bodies[seg.name] = body
        self._torso = self._bodies["torso"]
        self._joints: list[b2.revoluteJoint | None] = []
        for leg in LEGS:
            self._add_leg_joints(world, leg)
        self._world = world
        self._body_list = list(self._bodies.values())

    def _add_leg_joints(self, world: b2.world, leg: str) -> None:
        p, r = self.params, self.params.robot
        torso, thigh, shin = self._torso, self._bodies[f"{leg}/thigh"], self._bodies[f"{leg}/shin"]
        motor = p.sim.motor in SPEED_MOTORS
        hip = self._joint(world, torso, thigh, torso.position, motor)
        knee = self._joint(world, thigh, shin, thigh.GetWorldPoint((0.0, -r.thigh_l / 2)), motor, (KNEE_MIN, 0.0))
        ankle = None
        if has_feet(p):
            fixed = ankles_held(p)
            limits = (r.xi_fixed, r.xi_fixed) if fixed else None
            point = shin.GetWorldPoint((0.0, -r.shin_l / 2))
            joint = self._joint(world, shin, self._bodies[f"{leg}/foot"], point, motor and not fixed, limits)
            ankle = None if fixed else joint
        self._joints += [hip, knee, ankle]

    @staticmethod
    def _joint(
        world: b2.world,
        a: b2.body,
        b: b2.body,
        anchor: b2.vec2,
        motor: bool,
        limits: tuple[float, float] | None = None,
    ) -> b2.revoluteJoint:
        """A revolute joint at world point `anchor`, angle phi_b - phi_a, optionally limited and motorised."""
        return world.CreateRevoluteJoint(
            bodyA=a,
            bodyB=b,
            localAnchorA=a.GetLocalPoint(anchor),
            localAnchorB=b.GetLocalPoint(anchor),
            referenceAngle=0.0,
            enableLimit=limits is not None,
            lowerAngle=limits[0] if limits else 0.0,
            upperAngle=limits[1] if limits else 0.0,
            enableMotor=motor,
            motorSpeed=0.0,
            maxMotorTorque=0.0,
        )

    # -- stepping ----------------------------------------------------------------------
    def _servo_step(self, p: Params) -> None:
        """One physics step with the joint servo: read the bodies, command the motors, step."""
        bodies = self._body_list
        u = self._servo_commands([b.angle for b in bodies] + [0.0], [b.angularVelocity for b in bodies] + [0.0])
        r = p.robot
        if p.sim.motor in SPEED_MOTORS:
            command = SPEED_MOTORS[p.sim.motor]
            for joint, speed, ui in zip(self._joints, self._speeds, u):
                if joint is not None:
                    joint.motorSpeed, joint.maxMotorTorque = command(ui, speed, r.tau_max)
        else:
            tau = self._tau = [torque_motor(ui, r.tau_max) for ui in u]
            for (parent, child), t in zip(self._chain, tau):
                if child >= 0 and t:
                    bodies[child].ApplyTorque(t, True)
                    bodies[parent].ApplyTorque(-t, True)
        self._world.Step(p.sim.dt, VELOCITY_ITERATIONS, POSITION_ITERATIONS)

    def _apply_push(self, impulse: float) -> None:
        self._torso.ApplyLinearImpulse((impulse, 0.0), self._torso.worldCenter, True)

    def _motor_torques(self) -> list[float]:
        """The torque model's clipped PD output, or the torque each Box2D motor applied (N m)."""
        if self.params.sim.motor not in SPEED_MOTORS:
            return self._tau
        inv_dt = 1.0 / self.params.sim.dt
        return [j.GetMotorTorque(inv_dt) if j is not None else 0.0 for j in self._joints]

    def _body_rates(self) -> list[float]:
        return [body.angularVelocity for body in self._body_list]

    def _read_bodies(self) -> list[BodyState]:
        """(angle, x, z, vx, vz) of every body in build order."""
        out = []
        for b in self._body_list:
            (x, z), (vx, vz) = b.position, b.linearVelocity
            out.append((b.angle, x, z, vx, vz))
        return out
