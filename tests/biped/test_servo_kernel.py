"""The compiled joint servo gives the Python reference's run bit for bit, and falls back without numba."""

from __future__ import annotations

import pytest

from biped import servo_kernel
from biped.engines.pymunk import Simulation
from biped.params import Params, params_for_preset, params_for_variant, with_overrides
from biped.telemetry import Tick

pytestmark = pytest.mark.skipif(not servo_kernel.AVAILABLE, reason="numba is a dependency; this checks the kernel")


def run(params: Params, compiled: bool, seconds: float, events: dict[int, object]) -> list[Tick]:
    """Every tick of a walk; `events` maps a tick index to an impulse (N s) or new parameters."""
    sim = Simulation(params, compiled=compiled)
    assert sim.compiled is compiled
    ticks = []
    for i in range(round(seconds / params.sim.control_dt)):
        event = events.get(i)
        if isinstance(event, Params):
            sim.set_params(event)
        elif event is not None:
            sim.push(event)
        ticks.append(sim.step())
    return ticks


def test_kernel_matches_the_python_servo_over_20_s_with_a_push_and_a_live_change() -> None:
    params = Params()
    changed = with_overrides(params, {"v_d": 0.7, "kp_hip": 55.0, "kd_knee": 4.5, "a": 0.1, "h_c": 1.08})
    events = {300: 0.5, 900: changed, 1500: -0.5}
    compiled, python = run(params, True, 20.0, events), run(params, False, 20.0, events)
    assert compiled[-1].step > 40  # it walked the whole time
    for i, (a, b) in enumerate(zip(compiled, python)):
        assert a == b, f"tick {i} differs"


@pytest.mark.parametrize(
    "params", [params_for_preset("thesis-final"), params_for_variant("point-feet")], ids=["thesis", "point-feet"]
)
def test_kernel_matches_on_other_robots_and_through_a_fall(params: Params) -> None:
    events = {200: 10.0}  # a shove that floors the robot: the motors switch off after the fall
    compiled, python = run(params, True, 5.0, events), run(params, False, 5.0, events)
    assert compiled[-1].tau == (0.0,) * 6  # fallen: motors off
    assert compiled == python


def test_kernel_and_python_servo_see_the_same_blow_up() -> None:
    falls = []
    for compiled in (True, False):
        sim = Simulation(params_for_preset("thesis-final"), compiled=compiled)
        for i in range(300):
            if i == 200:
                sim.push(40.0)  # faster than the blow-up speed limit
            sim.step()
        falls.append(sim.fall)
    assert falls[0] is not None and falls[0].blow_up
    assert falls[0] == falls[1]


def test_without_numba_the_python_servo_runs(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(servo_kernel, "AVAILABLE", False)
    assert Simulation(Params()).compiled is False
    with pytest.raises(RuntimeError, match="pip install numba"):
        Simulation(Params(), compiled=True)


def test_box2d_motor_model_runs_in_python() -> None:
    params = with_overrides(Params(), {"motor": "box2d"})
    sim = Simulation(params)
    sim.step()
    assert sim.time == pytest.approx(params.sim.control_dt)
    assert run(params, True, 1.0, {}) == run(params, False, 1.0, {})
