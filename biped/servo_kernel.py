"""The joint servo's physics-rate loop as one compiled call per control tick.

Each of a tick's physics steps reads every body's angle and rate, low-pass filters
the joint and torso rates, applies the thesis's PD on the filtered velocity, clips
the torque to tau_max, puts the torques onto the bodies and steps the space: the
same operations, in the same order, as `Controller.servo` with `torque_motor`
(`biped.pd`), so both give the same run bit for bit.

The kernel calls Chipmunk's C functions through addresses it is given (pymunk's
cffi exports them; `biped.engines.pymunk` passes them in), so this module needs numba
but not pymunk. Without numba, `AVAILABLE` is False and the Python servo runs.
"""

from __future__ import annotations

from typing import Any

import numpy as np

try:
    from llvmlite import ir
    from numba import njit, types
    from numba.extending import intrinsic
except ImportError:  # the Python servo is the fallback
    AVAILABLE = False
else:
    AVAILABLE = True

CHIPMUNK_FUNCTIONS = (
    "cpSpaceStep",
    "cpBodyGetAngle",
    "cpBodyGetAngularVelocity",
    "cpBodySetTorque",
    "cpBodyGetPosition",
    "cpBodyGetVelocity",
)
"""The C functions the kernel calls, in the order `servo_tick` takes their addresses."""

RATES_AT, SERVO_INPUTS = 18, 25
"""`servo_tick`'s servo array: K_p, K_d and q_d of the six joints, then (from RATES_AT) the seven filtered rates."""

if AVAILABLE:
    _PTR = ir.IntType(8).as_pointer()

    @intrinsic
    def _call_pointer_double(typingctx: Any, fn: Any, ptr: Any, value: Any) -> Any:
        """Call the C function void f(void *, double) at address `fn`."""

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            fnty = ir.FunctionType(ir.VoidType(), [_PTR, ir.DoubleType()])
            function = builder.inttoptr(args[0], fnty.as_pointer())
            builder.call(function, [builder.inttoptr(args[1], _PTR), args[2]])
            return context.get_dummy_value()

        return types.void(types.intp, types.intp, types.float64), codegen

    @intrinsic
    def _call_pointer(typingctx: Any, fn: Any, ptr: Any) -> Any:
        """Call the C function double f(void *) at address `fn`."""

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            fnty = ir.FunctionType(ir.DoubleType(), [_PTR])
            function = builder.inttoptr(args[0], fnty.as_pointer())
            return builder.call(function, [builder.inttoptr(args[1], _PTR)])

        return types.float64(types.intp, types.intp), codegen

    @intrinsic
    def _call_pointer_vect(typingctx: Any, fn: Any, ptr: Any) -> Any:
        """Call the C function cpVect f(void *) at address `fn`; cpVect is a struct of two doubles."""
        pair = types.UniTuple(types.float64, 2)

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            fnty = ir.FunctionType(ir.LiteralStructType([ir.DoubleType(), ir.DoubleType()]), [_PTR])
            function = builder.inttoptr(args[0], fnty.as_pointer())
            vect = builder.call(function, [builder.inttoptr(args[1], _PTR)])
            return context.make_tuple(builder, pair, [builder.extract_value(vect, 0), builder.extract_value(vect, 1)])

        return pair(types.intp, types.intp), codegen

    @njit(cache=True)
    def state_is_finite(state: np.ndarray, max_speed: float) -> bool:
        """True when every body's (angle, x, z, vx, vz) is finite and no speed reaches `max_speed`."""
        for i in range(state.shape[0]):
            for k in range(5):
                if not np.isfinite(state[i, k]):
                    return False
            if abs(state[i, 3]) >= max_speed or abs(state[i, 4]) >= max_speed:
                return False
        return True

    @njit(cache=True)
    def servo_tick(
        functions: np.ndarray,
        space: int,
        bodies: np.ndarray,
        parents: np.ndarray,
        children: np.ndarray,
        servo: np.ndarray,
        a: float,
        tau_max: float,
        dt: float,
        substeps: int,
        servo_on: bool,
        max_speed: float,
        tau: np.ndarray,
        state: np.ndarray,
    ) -> bool:
        """Run `substeps` physics steps of the joint servo, then read the bodies' states.

        `bodies` holds the dynamic bodies' addresses in build order; body index
        len(bodies) is the static body (angle and rate 0). `parents[j]`, `children[j]`
        are joint j's bodies. `servo` holds the six joints' K_p, K_d and q_d, then
        the rates: the six filtered joint rates and the torso's. With `servo_on` False
        (a fallen robot) the motors are off. Updated in place: the rates, `tau` (the
        last step's torques) and `state` (angle, x, z, vx, vz of every body). Returns
        `state_is_finite(state, max_speed)`.
        """
        kp, kd, q_des, rates = servo[0:6], servo[6:12], servo[12:RATES_AT], servo[RATES_AT:SERVO_INPUTS]
        get_angle, get_rate = functions[1], functions[2]
        n = bodies.shape[0]
        angles = np.zeros(n + 1)
        omegas = np.zeros(n + 1)
        torques = np.zeros(n + 1)
        for _ in range(substeps):
            for i in range(n):
                angles[i] = _call_pointer(get_angle, bodies[i])
                omegas[i] = _call_pointer(get_rate, bodies[i])
            if servo_on:
                rates[6] = rates[6] + a * (omegas[0] - rates[6])
            for j in range(6):
                u = 0.0
                if servo_on:
                    parent, child = parents[j], children[j]
                    q = angles[child] - angles[parent]
                    qdot = omegas[child] - omegas[parent]
                    rates[j] = rates[j] + a * (qdot - rates[j])
                    u = kp[j] * (q_des[j] - q) - kd[j] * rates[j]
                if u > tau_max:
                    u = tau_max
                elif u < -tau_max:
                    u = -tau_max
                tau[j] = u
            _body_torques(parents, children, tau, torques)
            _physics_step(functions, space, bodies, torques, dt)
        return _read_states(functions, bodies, max_speed, state)

    @njit(cache=True)
    def torque_tick(
        functions: np.ndarray,
        space: int,
        bodies: np.ndarray,
        parents: np.ndarray,
        children: np.ndarray,
        tau_max: float,
        dt: float,
        substeps: int,
        on: bool,
        max_speed: float,
        tau: np.ndarray,
        state: np.ndarray,
    ) -> bool:
        """Run `substeps` physics steps with the joints under the torques `tau` (N m, clipped to tau_max in
        place; all 0 unless `on`), then read the bodies' states as `servo_tick` does."""
        torques = np.zeros(bodies.shape[0] + 1)
        for j in range(6):
            tau[j] = min(max(tau[j], -tau_max), tau_max) if on else 0.0
        _body_torques(parents, children, tau, torques)
        for _ in range(substeps):
            _physics_step(functions, space, bodies, torques, dt)
        return _read_states(functions, bodies, max_speed, state)

    @njit(cache=True)
    def _body_torques(parents: np.ndarray, children: np.ndarray, tau: np.ndarray, torques: np.ndarray) -> None:
        """`torques` (one a body, the static body's last): each joint's torque on its child, its reaction on its
        parent."""
        torques[:] = 0.0
        for j in range(6):
            torques[children[j]] += tau[j]
            torques[parents[j]] -= tau[j]

    @njit(cache=True)
    def _physics_step(functions: np.ndarray, space: int, bodies: np.ndarray, torques: np.ndarray, dt: float) -> None:
        """Every dynamic body's torque set, then one `cpSpaceStep` of dt."""
        for i in range(bodies.shape[0]):
            _call_pointer_double(functions[3], bodies[i], torques[i])
        _call_pointer_double(functions[0], space, dt)

    @njit(cache=True)
    def _read_states(functions: np.ndarray, bodies: np.ndarray, max_speed: float, state: np.ndarray) -> bool:
        """`state` read from the bodies (angle, x, z, vx, vz each); `state_is_finite(state, max_speed)`."""
        for i in range(bodies.shape[0]):
            state[i, 0] = _call_pointer(functions[1], bodies[i])
            state[i, 1], state[i, 2] = _call_pointer_vect(functions[4], bodies[i])
            state[i, 3], state[i, 4] = _call_pointer_vect(functions[5], bodies[i])
        return state_is_finite(state, max_speed)


def compile_now() -> None:
    """Compile the kernel (or load it from numba's cache) now, not at the first tick: a call with no steps."""
    if AVAILABLE:
        none, six = np.zeros(0, dtype=np.intp), np.zeros(6)
        joints = np.zeros(6, dtype=np.intp)
        functions, state = np.zeros(len(CHIPMUNK_FUNCTIONS), dtype=np.intp), np.zeros((0, 5))
        servo_tick(functions, 0, none, joints, joints, np.zeros(SERVO_INPUTS), 0.0, 0.0, 0.0, 0, False, 1.0, six, state)
        torque_tick(functions, 0, none, joints, joints, 0.0, 0.0, 0, False, 1.0, six, state)
