"""Any parameter value in range, at its extremes, keeps the simulation finite; blow-ups are caught."""

import math
import random

import pytest

from biped.engines.pymunk import Simulation
from biped.params import PARAM_SPECS, Params, with_overrides


def random_overrides(rng: random.Random) -> dict:
    overrides = {}
    for name, spec in PARAM_SPECS.items():
        if rng.random() > 0.4:
            continue
        if spec.choices:
            overrides[name] = rng.choice(spec.choices)
            continue
        r = rng.random()
        value = spec.lo if r < 0.25 else spec.hi if r < 0.5 else rng.uniform(spec.lo, spec.hi)
        overrides[name] = round(value) if spec.is_int else value
    return overrides


def finite_tick(tick) -> bool:
    values = [
        tick.t,
        tick.x_com,
        tick.z_com,
        tick.vx_com,
        tick.v_ref,
        tick.torso_pitch,
        *tick.q,
        *tick.q_des,
        *tick.tau,
    ]
    return all(map(math.isfinite, values))


@pytest.mark.parametrize("trial", range(40))
def test_random_parameters_never_raise_or_leak_non_finite_values(trial: int) -> None:
    overrides = random_overrides(random.Random(trial))
    sim = Simulation(with_overrides(Params(), overrides))
    for _ in range(60):
        assert finite_tick(sim.step()), overrides
        assert all(math.isfinite(v) for pose in sim.poses().values() for v in pose)


def test_unreachable_height_is_clamped_and_reported() -> None:
    sim = Simulation(with_overrides(Params(), {"h_c": 1.3}))
    assert sim.step().ik_clamped


def test_blow_up_is_detected_frozen_and_reset_recovers() -> None:
    sim = Simulation()
    for _ in range(30):
        sim.step()
    sim.push(1e6)
    for _ in range(20):
        sim.step()
    assert sim.fall is not None and sim.fall.blow_up
    frozen = sim.time
    assert finite_tick(sim.step()) and sim.time == frozen
    assert all(math.isfinite(v) for pose in sim.poses().values() for v in pose)
    sim.reset()
    while sim.step_count < 20:
        sim.step()
    assert sim.fall is None
