"""Each foot-placement law in the ideal LIPM: its fixed point, reached from a perturbed start (no physics)."""

import itertools
import math

import numpy as np
import pytest
from helpers import step_mean_velocity

from biped import placement
from biped.lipm import lipm_state, lipm_state_cop
from biped.params import STRATEGIES, Params

T, TC = 0.4, math.sqrt(1.11 / 9.81)
B_MAX = -0.25 * math.sinh(T / TC) / TC


def law(name: str, v_end: float, mean: float, v_d: float, model: placement.StepModel) -> float:
    if name == "raibert":
        return placement.raibert(mean, v_d, T, 0.03)
    if name == "regression":
        return placement.regression(model, v_end, v_d, B_MAX)
    return getattr(placement, name)(v_end, v_d, T, TC)


def walk_lipm(name: str, v_d: float, steps: int, x0: float = -0.02, v0: float = 0.15, bias: float = 0.0):
    """Step the ideal LIPM under a law; `bias` (m/s) is added to every touchdown speed (an unmodelled loss).

    Returns the mean speed and touchdown speed of each step.
    """
    model = placement.lipm_step_model(T, TC, (1e-3, 1e-3, 1.0))
    means, touchdowns, placed = [], [], None
    for _ in range(steps):
        _, v_end = lipm_state(x0, v0, T, TC)
        v_end += bias
        mean = step_mean_velocity(x0, v0, T, TC)
        p = law(name, v_end - bias, mean, v_d, model)  # the law sees the LIPM prediction, not the bias
        if placed is not None:
            model = placement.rls_update(model, *placed, v_end - bias, mean, 0.9, 0.05, 10.0)
        placed = (v_end - bias, p)
        means.append(mean)
        touchdowns.append(v_end)
        x0, v0 = -p, v_end
    return means, touchdowns


def test_strategy_names_match_the_laws() -> None:
    assert set(STRATEGIES) == {"thesis", "deadbeat", "raibert", "capture_point", "regression"}
    assert Params().gait.strategy == "regression"


def test_periodic_gait_for_a_mean_speed() -> None:
    v = placement.touchdown_speed_for_mean(0.6, T, TC)
    x0 = -0.6 * T / 2
    x_end, v_end = lipm_state(x0, v, T, TC)
    assert x_end == pytest.approx(-x0)
    assert v_end == pytest.approx(v)
    assert step_mean_velocity(x0, v, T, TC) == pytest.approx(0.6)


def test_thesis_law_reaches_touchdown_speed_v_d_and_a_lower_mean() -> None:
    means, touchdowns = walk_lipm("thesis", 0.6, 6)
    assert touchdowns[-1] == pytest.approx(0.6, abs=1e-9)
    assert means[-1] == pytest.approx(0.538, abs=1e-3)  # the thesis's v_d is the touchdown speed


@pytest.mark.parametrize("name", ["deadbeat", "regression"])
def test_deadbeat_laws_reach_mean_v_d_in_two_steps(name: str) -> None:
    means, touchdowns = walk_lipm(name, 0.6, 6)
    assert means[2:] == pytest.approx([0.6] * 4, abs=1e-9)
    assert touchdowns[-1] == pytest.approx(placement.touchdown_speed_for_mean(0.6, T, TC), abs=1e-9)


def test_regression_with_the_lipm_model_is_the_deadbeat_law() -> None:
    model = placement.lipm_step_model(T, TC, (1e-3, 1e-3, 1.0))
    for v_s in (0.2, 0.7, 1.3):
        assert placement.regression(model, v_s, 0.8, B_MAX) == pytest.approx(placement.deadbeat(v_s, 0.8, T, TC))


def test_capture_point_law_settles_geometrically_on_mean_v_d() -> None:
    means, _ = walk_lipm("capture_point", 0.6, 20)
    errors = [abs(m - 0.6) for m in means[2:8]]
    assert all(b < a for a, b in itertools.pairwise(errors))
    assert means[-1] == pytest.approx(0.6, abs=1e-4)


def test_capture_point_law_puts_the_dcm_offset_b_after_each_step() -> None:
    v_s, v_d = 0.9, 0.6
    p = placement.capture_point(v_s, v_d, T, TC)
    xi_from_new_foot = TC * v_s - p  # x = -p, xdot = v_s at touchdown
    assert xi_from_new_foot == pytest.approx(v_d * T / math.expm1(T / TC))


def test_raibert_reaches_mean_v_d_slowly() -> None:
    means, _ = walk_lipm("raibert", 0.6, 40)
    assert abs(means[5] - 0.6) > 0.01
    assert means[-1] == pytest.approx(0.6, abs=1e-3)


def test_plain_raibert_keeps_a_speed_offset() -> None:
    x0, v0 = -0.05, 0.4
    for _ in range(60):
        mean = step_mean_velocity(x0, v0, T, TC)
        x0, v0 = -placement.raibert(mean, 0.6, T, 0.0), lipm_state(x0, v0, T, TC)[1]
    assert abs(step_mean_velocity(x0, v0, T, TC) - 0.6) > 0.05


def test_regression_learns_an_unmodelled_loss_that_defeats_deadbeat() -> None:
    deadbeat_means, _ = walk_lipm("deadbeat", 0.6, 80, bias=-0.05)
    regression_means, _ = walk_lipm("regression", 0.6, 80, bias=-0.05)
    assert abs(deadbeat_means[-1] - 0.6) > 0.02
    assert regression_means[-1] == pytest.approx(0.6, abs=0.005)


def test_rls_recovers_a_linear_map_from_excited_data() -> None:
    truth = np.array([[1.5, -3.0, 0.1], [0.9, -1.4, 0.05]])
    model = placement.lipm_step_model(T, TC, (1e4, 1e4, 1e4))  # a weak prior
    rng = np.random.default_rng(0)
    for _ in range(200):
        v, p = rng.uniform(0.3, 1.2), rng.uniform(0.0, 0.3)
        v_next, v_mean = truth @ [v, p, 1.0]
        model = placement.rls_update(model, v, p, v_next, v_mean, 1.0, 10.0, 1e5)
    assert model.theta == pytest.approx(truth, abs=1e-3)


def test_rls_skips_a_disturbed_step_clips_a_residual_and_bounds_its_covariance() -> None:
    model = placement.lipm_step_model(T, TC, (1e-3, 1e-3, 1.0))
    pushed = placement.rls_update(model, 0.7, 0.12, 5.0, 5.0, 0.9, 0.05, 10.0)
    assert (pushed.theta == model.theta).all() and (pushed.P == model.P).all()
    v_next, v_mean = model.theta @ [0.7, 0.12, 1.0]
    nudged = placement.rls_update(model, 0.7, 0.12, v_next + 0.09, v_mean, 0.9, 0.05, 10.0)
    shift = (nudged.theta - model.theta) @ [0.7, 0.12, 1.0]
    assert 0.0 < shift[0] <= 0.05 and shift[1] == pytest.approx(0.0)
    for _ in range(500):
        model = placement.rls_update(model, 0.7, 0.12, 0.7, 0.6, 0.9, 0.05, 10.0)
    assert np.trace(model.P) <= 10.0 + 1e-9


def test_periodic_speed_of_the_lipm_model_is_the_periodic_gaits() -> None:
    model = placement.lipm_step_model(T, TC, (1e-3, 1e-3, 1.0))
    for v_d in (0.3, 0.6, 1.0):
        expected = placement.touchdown_speed_for_mean(v_d, T, TC)
        assert placement.periodic_speed(model, v_d, B_MAX) == pytest.approx(expected)


def test_cop_offset_takes_a_touchdown_speed_error_out_within_the_step() -> None:
    x0, v0, target = -0.12, 0.9, 0.72
    _, v_end = lipm_state(x0, v0, T, TC)
    u = placement.cop_offset(v_end, target, T, TC, 0.19, 1.0)
    assert u > 0.0  # too fast: the CoP moves ahead of the ankle and brakes
    assert lipm_state_cop(x0, v0, T, TC, u)[1] == pytest.approx(target)
    assert placement.cop_offset(v_end, target, T, TC, 0.01, 1.0) == 0.01
    assert placement.cop_offset(-v_end, target, T, TC, 0.05, 1.0) == -0.05


def test_cop_end_state_delivers_a_share_of_the_offsets_effect() -> None:
    x0, v0, u = -0.12, 0.9, 0.08
    free = lipm_state(x0, v0, T, TC)
    ideal = lipm_state_cop(x0, v0, T, TC, u)
    assert placement.cop_end_state(x0, v0, T, TC, u, 0.0) == pytest.approx(free)
    assert placement.cop_end_state(x0, v0, T, TC, u, 1.0) == pytest.approx(ideal)
    half = placement.cop_end_state(x0, v0, T, TC, u, 0.5)
    assert half == pytest.approx(((free[0] + ideal[0]) / 2, (free[1] + ideal[1]) / 2))
    u_full = placement.cop_offset(free[1], 0.7, T, TC, 1.0, 0.75)
    assert placement.cop_end_state(x0, v0, T, TC, u_full, 0.75)[1] == pytest.approx(0.7)
