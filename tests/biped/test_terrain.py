"""Uneven terrain: the ground's geometry, the robot on it, and the CLI's --terrain."""

import json
import math
import subprocess
import sys
from itertools import pairwise

import pytest

from biped.engines.pymunk import Simulation
from biped.params import ParamError, Params, with_overrides
from biped.terrain import GROUND_EXTENT, SPEC_FORMS, parse_terrain, terrain_profile, terrain_spec
from biped.walk import walk


def ground(spec: str) -> Params:
    return with_overrides(Params(), parse_terrain(spec))


def test_specs_round_trip_and_name_their_parameters() -> None:
    for spec in ("flat", "slope:5", "slope:-10", "stairs:0.04:0.45", "stairs:-0.04:0.45", "rough:0.02:3"):
        assert terrain_spec(ground(spec).ground) == spec
    assert parse_terrain("stairs:0.04:0.45") == {"terrain": "stairs", "stair_rise": 0.04, "stair_run": 0.45}


@pytest.mark.parametrize("spec", ["slope", "hill:3", "slope:x", "slope:45", "stairs:0.04", "rough:0.02:1.5", ""])
def test_a_bad_spec_names_the_valid_forms(spec: str) -> None:
    with pytest.raises(ParamError, match=SPEC_FORMS):
        parse_terrain(spec)


def test_flat_is_the_one_level_segment_of_before() -> None:
    flat = terrain_profile(Params().ground)
    assert flat.flat and flat.pieces() == [((GROUND_EXTENT[0], 0.0), (GROUND_EXTENT[1], 0.0))]


def test_a_slope_rises_at_its_angle_after_the_run_up() -> None:
    t = terrain_profile(ground("slope:10").ground)
    run_up = Params().ground.run_up
    assert t.height(run_up) == 0.0 and t.height(run_up - 1.0) == 0.0
    assert t.height(run_up + 3.0) == pytest.approx(3.0 * math.tan(math.radians(10)))
    assert t.slope(run_up + 1.0) == pytest.approx(math.tan(math.radians(10)))


def test_stairs_have_treads_of_the_run_and_risers_of_the_rise() -> None:
    t = terrain_profile(ground("stairs:-0.04:0.45").ground)
    risers = t.risers[:5]
    assert [b - a for a, b in pairwise(risers)] == pytest.approx([0.45] * 4)
    assert [t.height(x + 0.2) for x in risers] == pytest.approx([-0.04, -0.08, -0.12, -0.16, -0.20])
    assert t.tread == pytest.approx(0.45)
    assert all(a <= b for a, b in pairwise(t.xs))


def test_rough_ground_is_seeded_and_within_its_amplitude() -> None:
    one, again, other = (terrain_profile(ground(s).ground) for s in ("rough:0.02:1", "rough:0.02:1", "rough:0.02:2"))
    assert one == again and one != other
    assert max(abs(z) for z in one.zs) <= 0.02 and max(abs(z) for z in one.zs) > 0.015


def test_a_sole_rests_flat_on_its_tread_even_over_a_lower_edge() -> None:
    t = terrain_profile(ground("stairs:-0.04:0.45").ground)
    edge = t.risers[3]
    assert t.support(edge - 0.1, 0.19, 0.19) == pytest.approx((t.height(edge - 0.1), 0.0))
    slope = terrain_profile(ground("slope:5").ground)
    assert slope.support(10.0, 0.19, 0.19) == pytest.approx((slope.height(10.0), math.tan(math.radians(5))))


def test_a_stair_foothold_is_the_next_tread_and_clear_of_a_higher_riser() -> None:
    t = terrain_profile(ground("stairs:0.04:0.45").ground)
    stance = t.risers[2] + 0.2
    for law_target in (stance + 0.1, stance + 0.3, stance + 0.6):
        x = law_target + t.foothold(law_target, 0.19, 0.095, stance)
        assert t.risers[3] < x - 0.19 + 0.095 + 1e-9 and x + 0.19 < t.risers[4]


def test_a_descending_stair_foothold_keeps_its_heel_clear_of_the_riser_above_where_the_tread_holds_the_sole() -> None:
    for spec, clear in (("stairs:-0.04:0.5", True), ("stairs:-0.04:0.35", False), ("stairs:0.04:0.5", False)):
        t = terrain_profile(ground(spec).ground)
        stance = t.risers[2] + 0.2
        aim = t.risers[3] + 0.19  # the heel at the riser: the window's back end without clearance
        plain = aim + t.foothold(aim, 0.19, 0.095, stance)
        cleared = aim + t.foothold(aim, 0.19, 0.095, stance, clearance=0.05)
        assert cleared - plain == pytest.approx(0.025 if clear else 0.0)  # the window's middle moves by half


@pytest.mark.parametrize("ankle_at", [0.0, 0.5, 1.0])
def test_a_stair_foothold_keeps_the_whole_sole_on_its_tread_wherever_the_ankle_joins_the_foot(ankle_at: float) -> None:
    params = with_overrides(ground("stairs:0.04:0.45"), {"ankle_at": ankle_at})
    terrain = terrain_profile(params.ground)
    back, front = ankle_at * params.robot.foot_l, (1.0 - ankle_at) * params.robot.foot_l
    half, centre = params.robot.foot_l / 2, (front - back) / 2  # the sole's half length, its centre from the ankle
    overhang = 0.5 * half  # the heel may hang this far over the lower tread behind (`controller.planner._OVERHANG`)
    risers = terrain.risers
    for stance in (risers[0] - 0.3, risers[0] + 0.1, risers[1] + 0.2):  # ankles on the run-up and two treads
        for aim in (stance + 0.05 * i for i in range(1, 16)):  # where a law sends the swing ankle
            ankle = aim + terrain.foothold(aim + centre, half, overhang, stance + centre)
            assert all(r - (ankle - back) <= overhang + 1e-9 for r in risers if ankle - back < r < ankle + front)


@pytest.mark.parametrize("spec", ["slope:5", "slope:-5"])
def test_the_ground_a_plan_stands_on_is_the_ground_under_the_ankle_wherever_it_joins_the_foot(spec: str) -> None:
    sim = Simulation(with_overrides(ground(spec), {"ankle_at": 0.0}))
    checked = 0
    while sim.step_count < 12 and sim.fall is None:
        plan = sim.controller.plan_
        if plan.stance_x > sim.params.ground.run_up:  # a plane under the whole sole: it lies on the plane
            assert plan.ground_s == pytest.approx(sim.terrain.height(plan.stance_x), abs=1e-9)
            assert plan.ground_e == pytest.approx(sim.terrain.height(plan.stance_x + plan.x_fe), abs=1e-9)
            checked += 1
        sim.step()
    assert checked > 100


def test_flat_ground_walks_bit_for_bit_as_before_terrain() -> None:
    """Figures of `walk --steps 200 --seed 3 --param init_noise=0.05`: those of main before terrain existed
    (21b432a), 47.80389060348239 m and 0.5992182075099881 m/s, until the hip's height eased at each leg
    exchange (issue 24), then 47.804920678486084 m and 0.5991091142214241 m/s until the stance knee's gains held
    the leg's axial stiffness and the stance ankle was preloaded with the CoP's torque (issue 24), then
    47.83750370255466 m and 0.5995166994830939 m/s until the stance ankle's damping brake was partly fed
    forward (issue 24), and these since; terrain code leaves flat ground's walk as it was."""
    summary = walk(with_overrides(Params(), {"init_noise": 0.05}), seed=3, steps=200).summary
    assert summary["distance_m"] == 48.057750672062554
    assert summary["mean_velocity_mps"] == 0.6002597568171132
    assert summary["terrain"] == "flat" and summary["climb_m"] == 0.0


def test_falls_are_judged_above_the_local_ground() -> None:
    sim = Simulation(ground("slope:-10"))
    while sim.step_count < 40 and sim.fall is None:
        sim.step()
    assert sim.fall is None and sim.climb() < -1.0


def test_the_hip_reference_follows_the_constraint_line_up_stairs() -> None:
    sim = Simulation(ground("stairs:0.04:0.45"))
    while sim.step_count < 12:
        sim.step()
    plan = sim.controller.plan_
    assert plan.k == pytest.approx(0.04 / 0.45, abs=0.03)
    assert sim.controller.line_height(0.0) == pytest.approx(plan.ground_s + plan.gait.h_c)
    assert sim.fall is None and sim.climb() > 0.1


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "biped", *args], capture_output=True, text=True, timeout=120)


def test_walk_reports_the_terrain_and_the_height_climbed() -> None:
    out = run("walk", "--steps", "20", "--json", "--terrain", "slope:10")
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    assert summary["terrain"] == "slope:10" and summary["climb_m"] > 0.3 and not summary["fell"]


@pytest.mark.parametrize(
    "command", [["walk"], ["track"], ["pushes"], ["sweep", "--param", "v_d=0.5", "--html", "x.html"]]
)
def test_a_bad_terrain_exits_2_with_one_line_naming_the_forms(command: list[str]) -> None:
    out = run(*command, "--terrain", "hill:3")
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr.count("\n") == 1 and SPEC_FORMS in out.stderr


def test_the_same_terrain_and_seed_give_the_same_run() -> None:
    def figures(spec: str) -> tuple:
        summary = walk(ground(spec), steps=25).summary
        return summary["distance_m"], summary["climb_m"], summary["mean_velocity_mps"]

    for spec in ("rough:0.02:3", "stairs:-0.04:0.45"):
        assert figures(spec) == figures(spec)


@pytest.mark.parametrize("spec", ["flat", "stairs:0.05:0.45", "stairs:-0.04:0.45", "rough:0.03:2", "slope:-8"])
def test_the_top_is_no_lower_than_the_ground_anywhere(spec: str) -> None:
    t = terrain_profile(ground(spec).ground)
    xs = [-5.0 + 0.01 * i for i in range(5001)]  # the first 45 m, past the run-up
    assert t.top == max(t.zs) and all(t.height(x) <= t.top for x in xs)


def test_a_robot_held_low_on_stairs_up_falls_as_too_low() -> None:
    sim = Simulation(ground("stairs:0.06:0.45"))
    sim.step()
    angle, x, _, vx, vz = sim._state[0]
    sim._state[0] = (angle, x, sim.terrain.height(x) + 0.4 * sim.params.gait.h_c, vx, vz)
    sim._check_fall()
    assert sim.fall is not None and sim.fall.reason == "torso too low"
