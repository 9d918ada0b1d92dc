"""The thesis's final robot walks, deterministically, and its telemetry says what happened."""

import dataclasses
import math

import pytest

from biped.engines.pymunk import Simulation
from biped.params import Params, params_for_variant, with_overrides
from biped.report import html_report
from biped.robot import JOINTS, total_mass
from biped.walk import WALL_CLOCK_FIELDS, walk


@pytest.fixture(scope="module")
def walk200() -> dict:
    return walk(Params(), steps=200).summary


def test_default_robot_walks_200_steps_without_falling(walk200: dict) -> None:
    assert walk200["steps"] >= 200
    assert walk200["fell"] is False
    assert walk200["distance_m"] > 20.0
    assert walk200["mean_velocity_mps"] == pytest.approx(walk200["v_d"], abs=0.05)  # the default law's aim


def test_thesis_law_as_written_regulates_touchdown_speed() -> None:
    params = with_overrides(Params(), {"strategy": "thesis", "handover": "ideal", "posture_reset": "exchange"})
    summary = walk(params, steps=60).summary
    assert summary["mean_touchdown_velocity_mps"] == pytest.approx(0.6, abs=0.1)
    assert summary["mean_velocity_mps"] < 0.54  # below the ideal LIPM's mean: no overshoot without the lean


def test_thesis_law_overshoots_v_d() -> None:
    summary = walk(with_overrides(Params(), {"strategy": "thesis"}), steps=60).summary
    assert summary["fell"] is False
    assert summary["mean_velocity_mps"] > 0.64 and summary["mean_touchdown_velocity_mps"] > 0.85


def test_same_parameters_and_seed_give_the_same_run() -> None:
    p = with_overrides(Params(), {"init_noise": 0.05})
    runs = [walk(p, seed=3, seconds=4.0) for _ in range(2)]
    first, second = ({k: v for k, v in r.summary.items() if k not in WALL_CLOCK_FIELDS} for r in runs)
    assert first == second
    assert list(runs[0].telemetry.ticks) == list(runs[1].telemetry.ticks)


def test_seed_changes_the_run_when_noise_is_on() -> None:
    p = with_overrides(Params(), {"init_noise": 0.05})
    a, b = (walk(p, seed=s, seconds=2.0).telemetry.ticks[-1].x_com for s in (1, 2))
    assert a != b


def test_reset_restarts_the_same_run() -> None:
    sim = Simulation()
    first = [sim.step() for _ in range(50)]
    sim.reset()
    assert sim.time == 0.0 and sim.step_count == 0
    assert [sim.step() for _ in range(50)] == first


def test_tick_telemetry_has_every_joint() -> None:
    sim = Simulation()
    tick = sim.step()
    assert len(tick.q) == len(tick.q_des) == len(tick.tau) == len(JOINTS)
    assert tick.t == pytest.approx(sim.params.sim.control_dt)
    assert all(math.isfinite(v) for pose in sim.poses().values() for v in pose)


def test_step_records_commanded_and_actual_landing() -> None:
    result = walk(Params(), steps=12)
    steps = list(result.telemetry.steps)
    assert [s.index for s in steps] == list(range(1, 13))
    late = steps[5:]
    assert all(0.0 < s.p_act < 0.3 and 0.0 < s.p_cmd < 0.3 for s in late)
    assert all(s.t_start < s.t_touchdown <= s.t_end for s in late)
    assert "p_cmd" in result.telemetry.steps_csv().splitlines()[0]


def test_fall_is_detected_with_time_and_step() -> None:
    result = walk(params_for_variant("point-feet"), steps=50)
    assert result.summary["fell"] is True
    assert result.summary["fall_time_s"] > 0.0
    assert result.summary["steps"] < 50


def test_the_robot_only_has_the_thesis_masses() -> None:
    assert total_mass(Params()) == pytest.approx(0.42 + 2 * (0.05 + 0.04 + 0.038))


def test_a_push_changes_the_velocity_by_impulse_over_mass() -> None:
    sim = Simulation()
    for _ in range(30):
        sim.step()
    before = sim.step().vx_com
    sim.push(0.1)
    after = sim.step().vx_com
    assert after - before == pytest.approx(0.1 / total_mass(sim.params), abs=0.05)


def test_params_are_frozen() -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        Params().gait.h_c = 1.0  # type: ignore[misc]


def test_live_changes_wait_for_their_boundary() -> None:
    sim = Simulation()
    for _ in range(5):
        sim.step()
    sim.set_params(with_overrides(Params(), {"v_d": 0.3, "x0": 0.25, "h_c": 1.0, "substeps": 5}))
    assert sim.params.gait.v_d == 0.3  # next tick
    assert sim.params.gait.x0 == 0.173 and sim.params.sim.substeps == 10  # at reset
    assert sim.controller.plan_.gait.h_c == 1.11  # until the next leg exchange
    while sim.step_count < 1:
        sim.step()
    assert sim.controller.plan_.gait.h_c == 1.0
    sim.reset()
    assert sim.params.gait.x0 == 0.25 and sim.params.sim.substeps == 5


def test_the_same_run_gives_the_same_report_byte_for_byte() -> None:
    first, second = (walk(Params(), steps=3) for _ in range(2))
    assert first.summary["wall_time_s"] != second.summary["wall_time_s"]
    page = html_report(first.telemetry, Params(), first.summary)
    assert page == html_report(second.telemetry, Params(), second.summary) and "wall_time_s" not in page
