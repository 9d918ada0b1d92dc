"""The robot's bodies as an engine builds them, and what every simulation reads of them.

`RobotBodies` is the part of `SimulationCore` an engine fills in: `_build` (filling `_bodies`
in `robot.segments` order and the foot-contact counts `_contacts`), `_servo_step`,
`_read_bodies`, `_apply_push`, `_motor_torques`, `_body_rates` and `idle_physics`. From the
bodies' states it gives the joint angles and rates (child less parent, `joint_chain`), the
whole-body CoM and the poses.
"""

from __future__ import annotations

import math

from ..params import Params
from ..robot import LEGS, body_sizes, segments

KNEE_MIN = -2.9  # rad, the most a knee can fold
MAX_SPEED = 50.0  # m/s, faster than this is a physics blow-up

BodyState = tuple[float, ...]  # (angle, x, z, vx, vz) of one body


class RobotBodies:
    """The bodies of one biped in an engine's world, their states as of the last finite tick."""

    params: Params
    _bodies: dict[str, object]  # engine bodies by segment name, torso first
    _contacts: list[int]  # ground contacts of each leg's foot (or point-foot tip)
    _part_contact: bool  # a part other than a foot has touched the ground
    _state: list[BodyState]  # body states at the end of the last tick

    def foot_contacts(self) -> tuple[bool, bool]:
        """Whether each leg's foot (or point-foot tip) touches the ground, LEGS order."""
        return self._contacts[0] > 0, self._contacts[1] > 0

    def body_states(self) -> list[BodyState]:
        """(angle, x, z, vx, vz) of every body, the torso first, as of the last finite tick (not a copy)."""
        return self._state

    def joint_torques(self) -> list[float]:
        """The torque each joint applied in the last physics step (N m, JOINTS order)."""
        return self._motor_torques()

    def com_state(self) -> tuple[float, float, float, float]:
        """Whole-body CoM x, z (m) and velocity vx, vz (m/s), as of the last finite tick."""
        x = z = vx = vz = 0.0
        for (_, bx, bz, bvx, bvz), m in zip(self._state, self._mass_list):
            x += m * bx
            z += m * bz
            vx += m * bvx
            vz += m * bvz
        return x / self._mass, z / self._mass, vx / self._mass, vz / self._mass

    def joint_state(self) -> tuple[tuple[float, ...], tuple[float, ...], float, float]:
        """(joint angles (rad), joint rates (rad/s), torso angle (rad), torso rate (rad/s)), rates unfiltered.

        Joints in JOINTS order (0 for a joint the robot lacks), the torso's angle counter-clockwise;
        angles as of the last finite tick, rates now.
        """
        angles = [body[0] for body in self._state]
        angles.append(0.0)
        rates = self._body_rates()
        rates.append(0.0)
        return self._across_joints(angles), self._across_joints(rates), angles[0], rates[0]

    def poses(self) -> dict[str, tuple[float, float, float]]:
        """World pose (x, z, angle) of every body by name, as of the last finite tick."""
        return {name: (x, z, angle) for name, (angle, x, z, _, _) in zip(self._bodies, self._state)}

    def body_sizes(self) -> dict[str, tuple[float, float]]:
        """Box size (along body x, along body z) of every body by name (m)."""
        return body_sizes(self.params)

    # -- what an engine supplies -------------------------------------------------------
    def idle_physics(self, n: int) -> None:
        """Advance `n` physics steps with the motors off and no controller (for benchmarks)."""
        raise NotImplementedError

    def _build(self) -> None:
        """Build the world from `self.params` and `self.seed`."""
        raise NotImplementedError

    def _servo_step(self, p: Params) -> None:
        """One physics step under the controller's joint servo."""
        raise NotImplementedError

    def _read_bodies(self) -> list[BodyState]:
        """(angle, x, z, vx, vz) of every body in build order."""
        raise NotImplementedError

    def _apply_push(self, impulse: float) -> None:
        """A horizontal impulse (N s) at the torso's centre."""
        raise NotImplementedError

    def _motor_torques(self) -> list[float]:
        """The torque each joint applied in the last physics step (N m), JOINTS order."""
        raise NotImplementedError

    def _body_rates(self) -> list[float]:
        """The angular velocity (rad/s) of every body in build order, now (a new list)."""
        raise NotImplementedError

    # -- shared bookkeeping ------------------------------------------------------------
    def _index_bodies(self) -> None:
        """Joint chain, masses and shin indices of the bodies `_build` made."""
        names = list(self._bodies)
        self._chain = joint_chain(names)
        masses = {seg.name: seg.mass for seg in segments(self.params)}
        self._mass_list = [masses[name] for name in names]
        self._mass = sum(self._mass_list)
        self._shins = [names.index(f"{leg}/shin") for leg in LEGS]

    def _across_joints(self, values: list[float]) -> tuple[float, ...]:
        """Child less parent of a per-body value (the ground's last) for each joint, JOINTS order: joint angles
        from body angles, joint rates from body rates."""
        return tuple([values[child] - values[parent] for parent, child in self._chain])


def joint_chain(names: list[str]) -> list[tuple[int, int]]:
    """(parent, child) body indices of the six joints in JOINTS order; (-1, -1) for no joint.

    Index -1 is the ground, after the robot's bodies (its angle and rate are 0).
    """
    chain = []
    for leg in LEGS:
        t, s, f = (names.index(f"{leg}/{n}") if f"{leg}/{n}" in names else -1 for n in ("thigh", "shin", "foot"))
        chain += [(0, t), (t, s), (s, f) if f >= 0 else (-1, -1)]
    return chain


def finite(state: list[BodyState]) -> bool:
    """True when every body's pose and velocity is finite and no body runs away.

    The compiled servo's `state_is_finite` is the same test.
    """
    return all(math.isfinite(v) for body in state for v in body) and all(
        abs(body[3]) < MAX_SPEED and abs(body[4]) < MAX_SPEED for body in state
    )
