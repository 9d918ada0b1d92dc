"""A simulation's joints driven by a policy's commands (`SimulationCore.step_commanded`) instead of the controller."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import needs_box2d

from biped import servo_kernel
from biped.commands import JointCommands
from biped.engines import make_simulation
from biped.engines.core import SimulationCore
from biped.engines.pymunk import Simulation
from biped.params import Params, resolve
from biped.telemetry import Tick


def sim_for(params: Params, compiled: bool | None) -> SimulationCore:
    if params.sim.engine == "pymunk":
        return Simulation(params, seed=2, compiled=compiled)
    return make_simulation(params, 2)


def walk(sim: SimulationCore, ticks: int) -> list[Tick]:
    out = []
    for i in range(ticks):
        if i == 150:
            sim.push(0.3)
        out.append(sim.step())
    return out


def walk_commanded(sim: SimulationCore, ticks: int) -> list[Tick]:
    """The controller planning outside the simulation and its targets, gains and rates sent as commands."""
    commands, c, p = JointCommands(sim.params), sim.controller, sim.params
    commands.rates = c.rates
    out = []
    for i in range(ticks):
        if i == 150:
            sim.push(0.3)
        c.update(sim.observation(), p, p.sim.control_dt)
        commands.kp, commands.kd = list(c.kp), list(c.kd)
        commands.set_targets(c.q_des)
        out.append(sim.step_commanded(commands))
    return out


CASES = [
    pytest.param("pymunk", True, id="pymunk-compiled"),
    pytest.param("pymunk", False, id="pymunk-python"),
    pytest.param("box2d", None, id="box2d", marks=needs_box2d),
]


@pytest.mark.parametrize(("engine", "compiled"), CASES)
def test_the_controllers_own_commands_give_its_walk_bit_for_bit(engine: str, compiled: bool | None) -> None:
    if compiled and not servo_kernel.AVAILABLE:
        pytest.skip("numba is a dependency; this checks the kernel")
    params = resolve({"engine": engine, "init_noise": 0.05})
    ticks = round(4.0 / params.sim.control_dt)
    default = walk(sim_for(params, compiled), ticks)
    commanded = walk_commanded(sim_for(params, compiled), ticks)
    assert default[-1].step >= 8
    assert commanded == default


def test_held_torques_run_the_same_compiled_and_in_python() -> None:
    if not servo_kernel.AVAILABLE:
        pytest.skip("numba is a dependency; this checks the kernel")
    rng = np.random.default_rng(0)
    torques = rng.uniform(-1.0, 1.0, (80, 6)).tolist()
    runs = []
    for compiled in (True, False):
        sim = Simulation(Params(), compiled=compiled)
        commands = JointCommands(sim.params)
        ticks = []
        for tau in torques:
            commands.hold_torques(tau)
            ticks.append(sim.step_commanded(commands))
        runs.append((ticks, sim.fall))
    assert runs[0] == runs[1]
    assert runs[0][0][-1].tau != runs[0][0][0].tau or runs[0][1] is not None


def test_torques_need_the_torque_motor_and_the_controller_stands_still() -> None:
    box2d_motor = resolve({"motor": "box2d-speed"})
    with pytest.raises(ValueError, match="motor=torque"):
        JointCommands(box2d_motor).hold_torques([0.0] * 6)
    sim = Simulation(Params())
    plan = sim.controller.plan_
    commands = JointCommands(sim.params)
    commands.hold_torques([0.5, -0.5, 0.0, 0.5, -0.5, 0.0])
    for _ in range(3):
        tick = sim.step_commanded(commands)
    assert sim.fall is None and tick.tau == (0.5, -0.5, 0.0, 0.5, -0.5, 0.0)
    assert sim.controller.plan_ is plan and sim.ticks == 3 and sim.controller.phase == 0.0
    sim.step()  # the walking controller takes over again
    assert sim._servo is sim.controller
