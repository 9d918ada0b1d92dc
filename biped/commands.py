"""A policy's commands to the joints, in place of the walking controller's (`SimulationCore.step_commanded`).

The narrow interface by which a simulation's joints are driven: the walking
controller and a `JointCommands` both offer `servo()` (the motor commands of one
physics step) and the gains, targets and filtered rates the compiled servo reads.
"""

from __future__ import annotations

from collections.abc import Sequence

from .controller import Controller
from .params import Params
from .pd import joint_gains
from .robot import ankles_controlled


class JointCommands:
    """One control tick's joint commands: torques (N m) held over the tick, or PD targets (rad) for the servo.

    With targets, each physics step runs the walking controller's joint servo
    u = K_p (q_d - q) - K_d qdot_f on the low-pass-filtered rates (`Controller.servo`,
    thesis "PD Controllers"), with the gains of `params` (0 for ankles no servo drives),
    through the engine's motor model. With torques, every joint gets its torque, clipped
    to tau_max: the motor model must then be `torque`. JOINTS order throughout.
    """

    def __init__(self, params: Params) -> None:
        self.params = params
        self.kp, self.kd = joint_gains(params.gains, ankles_controlled(params))
        self.q_des = [0.0] * 6
        self.rates = [0.0] * 7  # filtered joint rates (JOINTS order) and torso rate, as the controller's
        self.torques: list[float] | None = None

    def hold_torques(self, torques: Sequence[float]) -> None:
        """Drive the joints by these torques (N m) from the next tick on."""
        if self.params.sim.motor != "torque":
            raise ValueError(f"joint torques need motor=torque, not {self.params.sim.motor!r}")
        self.torques = list(torques)

    def set_targets(self, q_des: Sequence[float]) -> None:
        """Servo the joints to these angles (rad) from the next tick on."""
        self.torques = None
        self.q_des[:] = q_des

    def servo(self, q: Sequence[float], qdot: Sequence[float], torso_rate: float) -> list[float]:
        """The motor commands of one physics step: the held torques, or the controller's servo on the targets."""
        if self.torques is not None:
            return self.torques
        return Controller.servo(self, q, qdot, torso_rate)  # type: ignore[arg-type]
