"""A few cells of each kind of the walking envelope under the default law (the whole envelope: `biped envelope`)."""

from itertools import pairwise

import pytest

from biped.controller import eased_offset
from biped.engines import make_simulation
from biped.params import Params, resolve
from biped.pushes import PushTrial, push_trial
from biped.sweep import WalkTask, run_walk


def walked(steps: int, **overrides: object) -> dict:
    return run_walk(WalkTask(Params(), tuple(overrides.items()), steps))


@pytest.mark.parametrize(
    ("steps", "overrides"),
    [
        (200, {"T_step": 0.3, "h_c": 1.0, "v_d": 0.72}),  # a short step: the RLS learns the swing's lag
        (150, {"terrain": "slope", "slope_deg": -12.0}),
        (150, {"terrain": "slope", "slope_deg": 12.0}),
    ],
)
def test_the_default_law_walks_and_holds_v_d_within_5_percent(steps: int, overrides: dict) -> None:
    row = walked(steps, **overrides)
    assert row["steps"] == steps and not row["fell"]
    assert abs(row["velocity_error_pct"]) <= 5.0


@pytest.mark.parametrize(
    ("steps", "overrides"),
    [
        (150, {"terrain": "rough", "rough_amp": 0.04, "rough_seed": 1}),
        (150, {"terrain": "rough", "rough_amp": 0.03, "rough_seed": 7}),
        (100, {"terrain": "stairs", "stair_rise": 0.05, "stair_run": 0.45}),
        (100, {"terrain": "stairs", "stair_rise": -0.05, "stair_run": 0.35}),
        (100, {"terrain": "stairs", "stair_rise": -0.05, "stair_run": 0.5}),  # the heel clear of the riser above
        (250, {"variant": "feet-no-ankle-control"}),
    ],
)
def test_the_default_law_walks_without_a_fall(steps: int, overrides: dict) -> None:
    row = walked(steps, **overrides)
    assert row["steps"] == steps and not row["fell"], row["fall_reason"]


@pytest.mark.parametrize("dv", [0.5, -1.0])
def test_a_push_mid_step_is_survived(dv: float) -> None:
    assert not push_trial(PushTrial(Params(), dv, 0.5))["fell"]


def test_the_height_error_at_a_leg_exchange_is_taken_out_smoothly_over_the_ease() -> None:
    assert eased_offset(0.1, 0.0, 0.4) == pytest.approx(0.1)
    assert eased_offset(0.1, 0.2, 0.4) == pytest.approx(0.05)  # the cubic blend's midpoint
    assert eased_offset(0.1, 0.4, 0.4) == eased_offset(0.1, 1.0, 0.4) == 0.0
    values = [eased_offset(0.1, 0.01 * i, 0.4) for i in range(41)]
    assert all(a >= b for a, b in pairwise(values))


def test_the_hip_height_reference_starts_where_the_hip_is_but_not_under_the_thesis_law() -> None:
    for strategy, eased in (("regression", True), ("thesis", False)):
        sim = make_simulation(resolve({"strategy": strategy, "x0": 0.173}))
        while sim.step_count < 3:
            sim.step()
        c = sim.controller
        assert (c.height_offset(0.0) == c.plan_.z_off != 0.0) is eased
        assert c.height_offset(c.plan_.gait.T_step) == 0.0
