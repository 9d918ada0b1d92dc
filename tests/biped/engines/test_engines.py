"""The same controller on both engines: pymunk and Box2D share the simulation's shape and telemetry."""

import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import needs_box2d

from biped.engines import BOX2D_MISSING, make_simulation
from biped.kinematics import segment_end
from biped.params import (
    BOX2D_SPEED_GAINS,
    BOX2D_SPEED_GAINS_HELD_FEET,
    BOX2D_SPEED_GAINS_POINT_FEET,
    TORQUE_GAINS_POINT_FEET,
    Params,
    resolve,
    thesis_gains,
)
from biped.robot import initial_pose, total_mass
from biped.sweep import WalkTask, run_walk
from biped.walk import WALL_CLOCK_FIELDS, walk

# Biped Lab's servo (PD torque every 1 ms physics step) with the thesis's gains on each engine;
# Box2D's own defaults are Gym's one step a 50 Hz tick, its speed motor and the gains tuned for it.
SERVO_1MS = {"motor": "torque", "dt": 0.001, "substeps": 10}
FINAL = "feet-ankle-control"


def on(engine: str, **overrides: object) -> Params:
    return resolve({"engine": engine, **SERVO_1MS, **overrides})


@needs_box2d
@pytest.mark.parametrize("engine", ["pymunk", "box2d"])
def test_each_engine_walks_20_steps_under_the_same_controller(engine: str) -> None:
    result = walk(on(engine, strategy="thesis"), steps=20)
    assert result.summary["engine"] == engine
    assert result.summary["steps"] == 20 and not result.summary["fell"]
    assert result.summary["distance_m"] > 3.0
    steps = list(result.telemetry.steps)
    assert [s.index for s in steps] == list(range(1, 21))
    assert all(s.stance in ("left", "right") for s in steps)


@needs_box2d
def test_box2d_defaults_walk_the_final_robot_20_steps_at_50_hz_on_its_speed_motor() -> None:
    p = resolve({"variant": FINAL, "engine": "box2d", "strategy": "thesis"})
    assert (p.sim.motor, p.sim.dt, p.sim.substeps) == ("box2d-speed", 0.02, 1)
    assert all(p.get(name) == value for name, value in BOX2D_SPEED_GAINS.items())
    result = walk(p, steps=20)
    assert result.summary["steps"] == 20 and not result.summary["fell"]
    assert result.summary["distance_m"] > 3.0


@needs_box2d
def test_point_feet_on_box2d_defaults_take_a_few_steps_then_fall_as_in_the_thesis() -> None:
    result = walk(resolve({"variant": "point-feet", "engine": "box2d", "strategy": "thesis"}), steps=250)
    assert result.summary["fell"] and 3 <= result.summary["steps"] <= 8
    speeds = [s.v_mean for s in result.telemetry.steps]
    assert speeds[-1] > speeds[0]  # its speed rises until the fall


def test_point_feet_walk_250_steps_on_pymunk_under_the_default_law_and_fall_at_once_under_the_thesis() -> None:
    point = resolve({"variant": "point-feet"})
    assert gains(point) == {**thesis_gains("point-feet"), **TORQUE_GAINS_POINT_FEET}
    result = walk(point, steps=250)
    assert result.summary["steps"] == 250 and not result.summary["fell"]
    assert abs(result.summary["velocity_error_pct"]) < 5.0  # fell at step 0 on the thesis's gains
    thesis = resolve({"strategy": "thesis"}, point)
    assert gains(thesis) == thesis_gains("point-feet") and walk(thesis, steps=10).summary["steps"] == 0


@needs_box2d
def test_point_feet_walk_250_steps_on_box2d_under_the_default_law() -> None:
    result = walk(resolve({"variant": "point-feet", "engine": "box2d"}), steps=250)
    assert result.summary["steps"] == 250 and not result.summary["fell"]
    assert abs(result.summary["velocity_error_pct"]) < 15.0  # fell at step 25, near 2 m/s, on the scaled gains


@needs_box2d
def test_held_feet_walk_250_steps_on_box2d_under_the_default_law() -> None:
    result = walk(resolve({"variant": "feet-no-ankle-control", "engine": "box2d"}), steps=250)
    assert result.summary["steps"] == 250 and not result.summary["fell"]
    assert abs(result.summary["velocity_error_pct"]) < 15.0  # fell at step 190, 34 % fast, on a CoP it had not


@needs_box2d
def test_held_feet_walk_on_box2d_with_the_ankle_at_the_heel_and_fall_with_it_under_the_foot_centre() -> None:
    for x0 in (0.25, 0.173):  # the version's own start and the final robot's
        p = resolve({"variant": "feet-no-ankle-control", "engine": "box2d", "strategy": "thesis", "x0": x0})
        assert p.robot.ankle_at == 0.0 and gains(p) == {
            **thesis_gains("feet-no-ankle-control"),
            **BOX2D_SPEED_GAINS_HELD_FEET,
        }
        result = walk(p, steps=250)
        assert result.summary["steps"] == 250 and not result.summary["fell"]
        assert 0.4 < result.summary["mean_velocity_mps"] < 0.8
        centred = walk(resolve({"ankle_at": 0.5}, p), steps=250)
        assert centred.summary["fell"] and centred.summary["steps"] <= 5


@needs_box2d
def test_box2d_with_the_thesis_gains_at_50_hz_falls_on_either_motor() -> None:
    for motor in ("box2d-speed", "box2d"):
        p = resolve({"engine": "box2d", **thesis_gains(FINAL), "motor": motor, "strategy": "thesis"})
        result = walk(p, steps=20)
        assert result.summary["fell"] and result.summary["steps"] < 5


def gains(p: Params) -> dict[str, float]:
    return {name: p.get(name) for name in thesis_gains(FINAL)}


def test_gains_go_with_the_motor_and_the_thesis_numbers_with_the_robot_version() -> None:
    assert on("pymunk") == resolve({}) and gains(on("box2d")) == thesis_gains(FINAL)
    box2d = resolve({"engine": "box2d"})
    assert gains(box2d) == BOX2D_SPEED_GAINS
    for motor in ("box2d", "torque"):
        other = resolve({"motor": motor}, box2d)
        assert gains(other) == thesis_gains(FINAL) and (other.sim.dt, other.sim.motor) == (0.02, motor)
    point = resolve({"variant": "point-feet"}, box2d)  # a swept version keeps the engine's motor
    own, final = thesis_gains("point-feet"), thesis_gains(FINAL)
    assert gains(point) == {**own, **BOX2D_SPEED_GAINS_POINT_FEET}  # the default law's own (not the thesis's)
    for thesis in (
        resolve({"strategy": "thesis"}, point),
        resolve({"variant": "point-feet", "strategy": "thesis"}, box2d),
    ):
        assert gains(thesis) == pytest.approx(
            {k: v * own[k] / final[k] for k, v in BOX2D_SPEED_GAINS.items()}, rel=5e-3
        )
        assert gains(thesis)["kp_hip"] > BOX2D_SPEED_GAINS["kp_hip"] and gains(thesis)["kp_ankle"] == 0.0
        assert resolve({"strategy": "regression"}, thesis) == point
    assert (point.posture.theta_d, point.sim.motor, point.get("x0")) == (0.3, "box2d-speed", 0.25)
    assert resolve({"variant": FINAL}, point) == box2d
    assert resolve({"kp_hip": 3.0}, box2d).gains.kd_knee == BOX2D_SPEED_GAINS["kd_knee"]
    back = resolve({"engine": "pymunk"}, resolve({"motor": "box2d"}, box2d))
    assert back == resolve({"engine": "pymunk"})
    servo = resolve({"engine": "box2d", "motor": "torque", "dt": 0.001, "substeps": 10})
    for swept in ({"motor": "box2d"}, {"variant": "point-feet"}):  # a step rate stays unless the engine is named
        assert (resolve(swept, servo).sim.dt, resolve(swept, servo).sim.substeps) == (0.001, 10)
    assert resolve({"engine": "box2d"}, servo).sim.dt == 0.02


@needs_box2d
def test_a_swept_engine_brings_its_defaults_as_the_command_line_does() -> None:
    row = run_walk(WalkTask(Params(), (("engine", "box2d"),), 3))
    summary = walk(resolve({"engine": "box2d"}), steps=3).summary
    assert (row["steps"], row["fell"]) == (summary["steps"], summary["fell"]) == (3, False)
    out = run_cli("walk", "--engine", "box2d", "--param", "motor=box2d", "--seconds", "0.1", "--json")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["params"]["kp_knee"] == thesis_gains(FINAL)["kp_knee"]


@needs_box2d
def test_box2d_run_is_deterministic() -> None:
    p = resolve({"engine": "box2d", "init_noise": 0.05})
    runs = [walk(p, seed=3, seconds=2.0) for _ in range(2)]
    first, second = ({k: v for k, v in r.summary.items() if k not in WALL_CLOCK_FIELDS} for r in runs)
    assert first == second
    assert list(runs[0].telemetry.ticks) == list(runs[1].telemetry.ticks)
    sim = make_simulation(p, seed=3)
    ticks = [sim.step() for _ in range(30)]
    sim.reset()
    assert [sim.step() for _ in range(30)] == ticks


@needs_box2d
def test_engines_share_bodies_telemetry_and_overlay() -> None:
    sims = {engine: make_simulation(on(engine)) for engine in ("pymunk", "box2d")}
    for sim in sims.values():
        for _ in range(20):
            tick = sim.step()
        assert len(tick.q) == len(tick.q_des) == len(tick.tau) == 6
        assert sim.overlay().stance == tick.stance
    pymunk, box2d = sims["pymunk"], sims["box2d"]
    assert box2d.poses().keys() == pymunk.poses().keys()
    assert box2d.body_sizes() == pymunk.body_sizes()
    assert [f.name for f in dataclasses.fields(box2d.step())] == [f.name for f in dataclasses.fields(pymunk.step())]
    start = {name: make_simulation(on(name)).poses() for name in sims}
    for body, (x, z, angle) in start["pymunk"].items():
        assert start["box2d"][body] == pytest.approx((x, z, angle), abs=1e-6)


@pytest.mark.parametrize("ankle_at", [0.0, 0.25, 0.5, 1.0])
def test_the_ankle_joins_the_foot_where_ankle_at_says_and_the_target_footprint_follows_the_sole(
    ankle_at: float,
) -> None:
    p = resolve({"ankle_at": ankle_at})
    r = p.robot
    bodies = initial_pose(p).bodies
    x, z, angle = bodies["left/foot"]
    shin_x, shin_z, shin_angle = bodies["left/shin"]
    ankle_x, ankle_z = segment_end(shin_x, shin_z, shin_angle, r.shin_l / 2)
    assert angle == 0.0 and z == pytest.approx(ankle_z - r.foot_h / 2)
    assert x - r.foot_l / 2 == pytest.approx(ankle_x - ankle_at * r.foot_l)  # the heel
    sim = make_simulation(p)
    sim.step()
    plan = sim.controller.plan_
    assert sim.overlay().target_foot[0] == pytest.approx(plan.stance_x + plan.x_fe + (0.5 - ankle_at) * r.foot_l)


@pytest.mark.parametrize("x0", [0.25, 0.173])
def test_a_held_foot_hangs_from_its_top_heel_corner_at_its_held_angle(x0: float) -> None:
    p = resolve({"variant": "feet-no-ankle-control", "x0": x0})
    r, bodies = p.robot, initial_pose(p).bodies
    x, z, angle = bodies["right/foot"]
    ankle = segment_end(*bodies["right/shin"], r.shin_l / 2)
    assert angle - bodies["right/shin"][2] == pytest.approx(r.xi_fixed) and angle != 0.0
    heel_top = (  # the foot's corner (-l/2, +h/2) in its own frame, turned by its angle
        x - r.foot_l / 2 * math.cos(angle) - r.foot_h / 2 * math.sin(angle),
        z - r.foot_l / 2 * math.sin(angle) + r.foot_h / 2 * math.cos(angle),
    )
    assert heel_top == pytest.approx(ankle, abs=1e-12)


@needs_box2d
def test_box2d_soles_rest_on_the_ground_and_a_push_moves_the_robot() -> None:
    p = on("box2d", kp_posture=0.0, theta_d=0.0)
    sim = make_simulation(p)
    sim.step()
    assert sim._contacts == [1, 1]  # both feet on the ground at the start
    sole = sim.poses()["left/foot"][1] - p.robot.foot_h / 2
    assert sole == pytest.approx(0.0, abs=2e-3)
    v_before = sim.step().vx_com
    sim.push(0.5 * total_mass(p))
    assert sim.step().vx_com - v_before == pytest.approx(0.5, abs=0.15)


@needs_box2d
@pytest.mark.parametrize("part", ["thigh_w", "shin_w", "foot_h"])
def test_box2d_builds_the_thinnest_part_a_parameter_allows(part: str) -> None:
    sim = make_simulation(resolve({"engine": "box2d", part: 0.01}))  # thinner than Box2D's two skins
    sim.step()
    assert sim._contacts == [1, 1]  # built, and both feet stand on the ground


@needs_box2d
@pytest.mark.parametrize("motor", ["box2d-speed", "box2d"])
def test_box2d_motor_models_keep_to_their_torque_cap_and_joint_speeds(motor: str) -> None:
    p = resolve({"engine": "box2d", "motor": motor})
    sim = make_simulation(p)
    ticks = [sim.step() for _ in range(10)]
    assert all(abs(t) <= p.robot.tau_max * (1 + 1e-6) for tick in ticks for t in tick.tau)
    assert any(abs(t) > 1.0 for tick in ticks for t in tick.tau)
    speeds = (p.robot.omega_hip, p.robot.omega_knee, p.robot.omega_ankle) * 2
    for joint, speed in zip(sim._joints, speeds):
        assert joint is None or abs(joint.speed) <= 1.05 * speed  # the limits and contacts add a little


@needs_box2d
def test_box2d_falls_are_reported_like_pymunk_falls() -> None:
    sim = make_simulation(on("box2d", kp_hip=0.0, kd_hip=0.0, kp_knee=0.0, kd_knee=0.0))
    while sim.fall is None and sim.time < 5.0:
        sim.step()
    assert sim.fall is not None and not sim.fall.blow_up
    assert sim.fall.reason in ("torso too low", "torso tilted too far", "a part other than a foot touched the ground")


def run_cli(*args: str, code: str = "") -> subprocess.CompletedProcess:
    script = f"import sys; {code}from biped.cli import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.run([sys.executable, "-c", script, *args], capture_output=True, text=True, timeout=120)


@needs_box2d
def test_cli_reports_the_engine_in_the_json() -> None:
    out = run_cli("walk", "--engine", "box2d", "--seconds", "0.5", "--json")
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    assert summary["engine"] == "box2d" and summary["params"]["engine"] == "box2d"
    assert summary["params"]["motor"] == "box2d-speed" and summary["params"]["dt"] == 0.02
    out = run_cli("track", "--engine", "box2d", "--strategy", "thesis", "--speeds", "0.6", "--steps", "2", "--json")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["engine"] == "box2d"


@pytest.mark.parametrize(
    "args",
    [
        ["walk", "--engine", "box2d", "--seconds", "0.1"],
        ["pushes", "--engine", "box2d"],
        ["sweep", "--param", "engine=pymunk,box2d", "--steps", "1", "--jobs", "1", "--html"],
    ],
)
def test_missing_box2d_extra_exits_2_with_the_install_line(args: list[str], tmp_path: Path) -> None:
    if args[0] == "sweep":
        args = [*args, str(tmp_path / "atlas.html")]
    out = run_cli(*args, code="sys.modules['Box2D'] = None; ")
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [f"biped: error: {BOX2D_MISSING}"]
