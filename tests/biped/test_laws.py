"""The controller under each foot-placement strategy: the thesis's overshoot, the others on measured state."""

import itertools
import math
import statistics
from dataclasses import replace

import pytest

from biped import pd, placement
from biped.controller import Controller, Observation, axial_gain_scale, bisect
from biped.engines.pymunk import Simulation
from biped.laws import ANKLE, LAWS, PRELOADED_ANKLE, Regression, law_for
from biped.lipm import lipm_state, lipm_state_cop
from biped.params import STRATEGIES, Params, params_for_preset, resolve, with_overrides
from biped.robot import sole_reach, total_mass
from biped.walk import WALL_CLOCK_FIELDS, WalkResult, walk

REGRESSION = LAWS["regression"]
assert isinstance(REGRESSION, Regression)
DV_MAX = REGRESSION.dv_max


def test_every_strategy_has_one_law_object_that_says_what_v_d_means() -> None:
    assert set(LAWS) == set(STRATEGIES)
    thesis_law = law_for("thesis")
    assert thesis_law.v_d_is_touchdown and not thesis_law.clamped  # the thesis's law, as written
    assert (thesis_law.swing_ik, thesis_law.posture_reset) == ("upright", "never") and not thesis_law.cop_needs_ankle
    for name in set(STRATEGIES) - {"thesis"}:
        law = law_for(name)
        assert not law.v_d_is_touchdown and law.clamped
        assert (law.swing_ik, law.posture_reset) == ("measured", "exchange")
    assert [name for name, law in LAWS.items() if law.uses_ankle] == ["regression"]


def test_a_law_aims_at_the_touchdown_speed_its_v_d_means() -> None:
    T, Tc, model = 0.4, 0.336, placement.lipm_step_model(0.4, 0.336, (1e-3, 1e-3, 1.0))
    assert law_for("thesis").touchdown_speed(0.6, T, Tc, model) == 0.6
    periodic = placement.touchdown_speed_for_mean(0.6, T, Tc)
    assert law_for("deadbeat").touchdown_speed(0.6, T, Tc, model) == periodic
    # the regression law's starting model is the ideal LIPM's, so its periodic gait is the LIPM's
    assert REGRESSION.touchdown_speed(0.6, T, Tc, model) == pytest.approx(periodic)


def thesis(**overrides) -> Params:
    return with_overrides(Params(), {"strategy": "thesis", **overrides})


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_every_strategy_walks(strategy: str) -> None:
    summary = walk(with_overrides(Params(), {"strategy": strategy}), steps=30).summary
    assert summary["fell"] is False and summary["steps"] == 30


def test_thesis_with_the_ideal_hand_over_and_a_per_step_posture_integral_keeps_touchdown_speed() -> None:
    result = walk(thesis(handover="ideal", posture_reset="exchange"), steps=40)
    steps = list(result.telemetry.steps)[10:]
    assert all(s.p_cmd == pytest.approx(0.1074, abs=1e-3) for s in steps)  # 0.405 v_d - 0.226 v_d, every step
    assert result.summary["mean_touchdown_velocity_mps"] == pytest.approx(0.57, abs=0.03)
    assert result.summary["mean_velocity_mps"] == pytest.approx(0.41, abs=0.03)


def _lean_and_landing(result: WalkResult) -> tuple[float, float]:
    """Mean torso lean (rad) from step 10 on, and how far short of its command the swing foot lands (m)."""
    ticks = [t for t in result.telemetry.ticks if t.step >= 10]
    steps = [s for s in result.telemetry.steps if s.index > 10]
    return statistics.mean(t.torso_pitch for t in ticks), statistics.mean(s.p_cmd - s.p_act for s in steps)


@pytest.mark.parametrize("preset", ["thesis-final", "thesis-x0-0.25"])
def test_thesis_presets_overshoot_v_d_like_the_thesis(preset: str) -> None:
    result = walk(params_for_preset(preset), steps=120)
    s = result.summary
    assert s["fell"] is False and s["steps"] == 120
    assert s["mean_velocity_mps"] > 1.08 * s["v_d"]  # the thesis: about 1.0 m/s for v_d = 0.6
    assert s["mean_touchdown_velocity_mps"] > 1.4 * s["v_d"]
    lean, short = _lean_and_landing(result)
    assert lean == pytest.approx(0.1, abs=0.01)  # the torso holds theta_d, as the thesis reports
    assert short > 0.03  # the upright-torso IK sets the leaning robot's swing foot down short


def test_thesis_overshoot_comes_from_the_held_lean_and_the_upright_torso_ik() -> None:
    per_step = walk(thesis(posture_reset="exchange"), steps=60)
    assert _lean_and_landing(per_step)[0] < 0.03  # restarted at each exchange, the integral never reaches theta_d
    assert per_step.summary["mean_touchdown_velocity_mps"] < 0.8
    measured_ik = walk(thesis(swing_ik="measured"), steps=60)
    assert abs(_lean_and_landing(measured_ik)[1]) < 0.01
    assert measured_ik.summary["mean_touchdown_velocity_mps"] == pytest.approx(0.6, abs=0.05)


def test_contact_exchange_ends_each_step_at_the_swing_foots_touchdown() -> None:
    result = walk(with_overrides(Params(), {"exchange": "contact", "T_step": 0.3}), steps=40)
    assert result.summary["fell"] is False  # at T_step 0.4 the swing now lands on the clock's time
    steps = list(result.telemetry.steps)[1:]
    assert all(s.t_end == s.t_touchdown for s in steps)
    assert len({round(s.t_end - s.t_start, 3) for s in steps}) > 1  # not the clock's T_step every time
    assert result.summary["mean_velocity_mps"] == pytest.approx(0.6, abs=0.03)


def test_thesis_strategy_ignores_p_max_and_auto_ik_but_not_measured_ik() -> None:
    base = walk(thesis(), seconds=4.0).telemetry.ticks
    assert walk(thesis(p_max=0.05, swing_ik="upright"), seconds=4.0).telemetry.ticks == base
    assert walk(thesis(swing_ik="measured"), seconds=4.0).telemetry.ticks != base


def test_laws_hold_p_to_p_max() -> None:
    steps = walk(with_overrides(Params(), {"p_max": 0.1}), steps=20).telemetry.steps
    assert max(abs(s.p_cmd) for s in steps) == pytest.approx(0.1)


def test_regression_runs_are_deterministic() -> None:
    runs = [walk(Params(), seed=2, steps=15) for _ in range(2)]
    first, second = ({k: v for k, v in r.summary.items() if k not in WALL_CLOCK_FIELDS} for r in runs)
    assert first == second and list(runs[0].telemetry.steps) == list(runs[1].telemetry.steps)


def test_a_strategy_change_waits_for_the_leg_exchange() -> None:
    sim = Simulation(thesis())
    while sim.step_count < 3:
        sim.step()
    sim.step()
    sim.set_params(Params())
    before = sim.step_count
    while sim.step_count == before:
        assert sim.controller.plan_.gait.strategy == "thesis"
        sim.step()
    assert sim.controller.plan_.gait.strategy == "regression"


def test_lipm_path_starts_at_the_step_start_and_spans_the_step() -> None:
    sim = Simulation()
    while sim.step_count < 5:
        sim.step()
    plan = sim.controller.plan_
    path = sim.controller.lipm_path(8)
    assert len(path) == 9
    assert path[0] == pytest.approx((plan.stance_x + plan.x0, plan.gait.h_c + plan.z_off))  # where the hip was
    assert path[-1][0] > path[0][0] and path[-1][1] == pytest.approx(plan.gait.h_c)  # eased onto the line


def test_regression_model_learns_the_robot() -> None:
    sim = Simulation()
    start = sim.controller.model.theta.copy()
    while sim.step_count < 25:
        sim.step()
    assert (sim.controller.model.theta != start).any()


def test_regression_law_takes_a_large_error_out_over_steps() -> None:
    T, Tc = 0.4, Params().Tc
    model = placement.lipm_step_model(T, Tc, (1e-3, 1e-3, 1.0))
    b_max = -0.25 * math.sinh(T / Tc) / Tc
    (a, b, c), _ = model.theta
    for v_s in (-0.5, 0.2, 1.0, 1.8):
        p = placement.regression(model, v_s, 0.6, b_max, DV_MAX)
        v_next = a * v_s + b * p + c
        v_star = placement.touchdown_speed_for_mean(0.6, T, Tc)
        assert v_next == pytest.approx(min(max(v_star, v_s - DV_MAX), v_s + DV_MAX))
    assert placement.regression(model, 0.8, 0.6, b_max, DV_MAX) == pytest.approx(placement.deadbeat(0.8, 0.6, T, Tc))


def test_regression_predicts_from_the_hand_over_speed_times_cos_of_the_leg_angle_and_brakes_on_the_foot() -> None:
    params = Params()
    T, Tc = params.gait.T_step, params.Tc
    x0, v = -0.3, 1.5
    obs = Observation(
        t=0.0, hip=(x0, params.gait.h_c), hip_velocity=(v, 0.0), torso_angle=0.0, ankles=((0.0, 0.1), (-0.5, 0.1))
    )
    speed = v * params.gait.h_c / math.hypot(params.gait.h_c, x0)
    regression = Controller(with_overrides(params, {"x0": x0, "xdot0": v}), obs)
    plan = regression.plan_
    assert plan.xdot0 == v and plan.u == ANKLE.u_max  # far too fast: the CoP goes forward on the foot as far as allowed
    # its ankle is preloaded (pymunk's torque motor): the offset delivers the LIPM's whole change
    assert PRELOADED_ANKLE.efficiency == 1.0
    assert plan.v_s == pytest.approx(lipm_state_cop(x0, speed, T, Tc, ANKLE.u_max)[1])
    assert plan.v_s < lipm_state(x0, speed, T, Tc)[1]
    box2d = Controller(with_overrides(params, {"x0": x0, "xdot0": v, "motor": "box2d-speed"}), obs).plan_
    assert box2d.v_s == pytest.approx(placement.cop_end_state(x0, speed, T, Tc, ANKLE.u_max, ANKLE.efficiency)[1])
    assert regression.reference() == pytest.approx(lipm_state_cop(x0, v, 0.0, Tc, ANKLE.u_max))
    plan = Controller(with_overrides(params, {"strategy": "deadbeat", "x0": x0, "xdot0": v}), obs).plan_
    assert plan.u == 0.0 and plan.v_s == pytest.approx(lipm_state(x0, v, T, Tc)[1])


def test_the_ankle_strategy_keeps_the_centre_of_pressure_on_the_sole() -> None:
    params = Params()
    x0, v = -0.3, 1.5  # far too fast: the CoP goes forward, as far as the sole allows
    obs = Observation(
        t=0.0, hip=(x0, params.gait.h_c), hip_velocity=(v, 0.0), torso_angle=0.0, ankles=((0.0, 0.1), (-0.5, 0.1))
    )

    def offset(speed: float, **overrides: float | str) -> float:
        hip = replace(obs, hip_velocity=(speed, 0.0))
        return Controller(with_overrides(params, {"x0": x0, "xdot0": speed, **overrides}), hip).plan_.u

    assert offset(v, ankle_at=0.0) == ANKLE.u_max  # the whole sole ahead of the ankle
    assert offset(v, ankle_at=1.0) == 0.0  # the ankle at the toe: no sole ahead of it
    assert offset(v, ankle_at=0.6) == pytest.approx(params.robot.foot_l * 0.4 - ANKLE.edge)  # edge inside the toe
    assert offset(v, variant="point-feet") == 0.0
    # far too slow: the CoP goes back, and with the ankle at the heel it cannot
    assert offset(0.0, ankle_at=0.0) == 0.0 and offset(0.0) == -ANKLE.u_max


def test_the_ankle_strategy_keeps_the_centre_of_pressure_at_an_ankle_no_servo_drives() -> None:
    x0, v = -0.3, 1.5  # far too fast: on a driven ankle the CoP would go forward, as far as the sole allows
    obs = Observation(t=0.0, hip=(x0, 1.11), hip_velocity=(v, 0.0), torso_angle=0.0, ankles=((0.0, 0.1), (-0.5, 0.1)))
    held = Controller(resolve({"variant": "feet-no-ankle-control", "x0": x0, "xdot0": v}), obs)
    assert sole_reach(held.params) == (0.0, held.params.robot.foot_l)  # the ankle at the heel, the sole ahead
    assert held.plan_.u == 0.0 and held.cop_range(REGRESSION) == (0.0, 0.0)
    assert held.cop_range(law_for("thesis")) == sole_reach(held.params)  # the thesis's law as it was
    final = Controller(with_overrides(Params(), {"x0": x0, "xdot0": v}), obs)
    assert final.cop_range(REGRESSION) == sole_reach(final.params) and final.plan_.u == ANKLE.u_max


def test_the_regression_law_preloads_the_stance_ankle_with_the_cop_offsets_torque() -> None:
    obs = Observation(
        t=0.0, hip=(-0.3, 1.2), hip_velocity=(1.5, 0.0), torso_angle=0.0, ankles=((0.0, 0.1), (-0.5, 0.1))
    )

    def stance_ankle(**overrides: float | str) -> tuple[float, float]:
        undamped = {"x0": -0.3, "xdot0": 1.5, "kd_ankle": 0.0, **overrides}  # no damping's rate feed-forward
        controller = Controller(with_overrides(Params(), undamped), obs)
        controller.update(obs, controller.params, 0.01)
        return controller.q_des[2], controller.plan_.u

    params = Params()
    preloaded, u = stance_ankle()
    weight = (total_mass(params) - params.robot.foot_m) * params.robot.g
    assert u == ANKLE.u_max
    assert PRELOADED_ANKLE.torque(u, weight) == pytest.approx(-weight * u)
    assert pd.preload(-weight * u, 0.0) == 0.0
    for motor in ("box2d", "box2d-speed"):  # a speed motor carries the load without a deflection
        unloaded, _ = stance_ankle(motor=motor)
        assert preloaded - unloaded == pytest.approx(-weight * u / params.gains.kp_ankle)


def test_the_ideal_hand_over_starts_each_step_at_the_speed_its_law_planned_for() -> None:
    sim = Simulation(with_overrides(Params(), {"handover": "ideal"}))  # the regression law, ankle strategy and all
    plans = [sim.controller.plan_]
    while sim.step_count < 6:
        sim.step()
        if sim.controller.plan_.t_start != plans[-1].t_start:
            plans.append(sim.controller.plan_)
        else:
            plans[-1] = sim.controller.plan_  # the step's plan as it ends
    assert len(plans) == 7
    for old, new in itertools.pairwise(plans):
        assert (new.x0, new.xdot0) == (-old.p, old.v_s)


def test_the_stance_knee_holds_the_legs_axial_stiffness_near_a_straight_knee() -> None:
    tuned = 0.964
    assert axial_gain_scale(tuned, tuned, 0.57, 0.57) == pytest.approx(1.0)
    assert axial_gain_scale(1.5, tuned, 0.57, 0.57) == 1.0  # a knee bent more keeps the thesis's gains
    assert axial_gain_scale(0.4, tuned, 0.57, 0.57) == pytest.approx((math.sin(0.2) / math.sin(tuned / 2)) ** 2)
    assert axial_gain_scale(0.0, tuned, 0.57, 0.57) == 0.0
    for strategy, softened in (("regression", True), ("thesis", False)):
        sim = Simulation(with_overrides(Params(), {"h_c": 1.2, "strategy": strategy}))
        for _ in range(20):
            sim.step()
        c = sim.controller
        knee = 3 * c.plan_.stance + 1
        assert (c.kp[knee] < sim.params.gains.kp_knee) is softened
        assert c.kp[knee + 3 - 6 * c.plan_.stance] == sim.params.gains.kp_knee  # the swing knee keeps its gain


def test_a_step_ends_before_the_hip_passes_the_stance_legs_reach() -> None:
    params = with_overrides(Params(), {"h_c": 1.2, "T_step": 0.45, "v_d": 0.72})
    result = walk(params, steps=20)
    assert not result.summary["fell"]
    first = result.telemetry.steps[0]
    assert first.t_end < 0.45 - 0.1  # from rest, the hip would reach v* only 0.33 m past the ankle
    assert all(not t.ik_clamped for t in result.telemetry.ticks)
    thesis = walk(with_overrides(params, {"strategy": "thesis"}), steps=1)
    assert thesis.telemetry.steps[0].t_end == pytest.approx(0.45)


def test_bisect_narrows_the_bracket_about_where_the_condition_stops_holding() -> None:
    lo, hi = bisect(lambda x: x * x <= 2.0, 1.0, 2.0)
    assert lo * lo <= 2.0 < hi * hi and hi - lo == pytest.approx(2.0**-20)
    assert lo == pytest.approx(math.sqrt(2.0), abs=1e-6)
