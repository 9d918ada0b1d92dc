"""What the robot cannot do (`biped.reach`): the leg's geometry, the swing's joint rates, and the lines that say so."""

import math

import pytest

from biped import reach
from biped.params import Params, resolve


def test_leg_length_is_the_cosine_rule_and_straight_is_thigh_plus_shin() -> None:
    assert reach.leg_length(0.57, 0.57, 0.0) == pytest.approx(1.14)
    assert reach.leg_length(0.3, 0.4, math.pi / 2) == pytest.approx(0.5)  # a right angle at the knee: 3-4-5


def test_the_thesis_robot_reaches_its_own_h_c_but_not_1_3_m() -> None:
    top = reach.hip_height_max(Params())
    assert Params().gait.h_c < top < 0.10 + 1.14  # below thigh + shin + foot, the leg straight
    assert reach.limits(Params()) == ()
    (line,) = reach.limits(resolve({"h_c": 1.3}))
    assert line.startswith("h_c 1.30 m is above what the leg reaches with a bent knee")


def test_the_step_the_leg_allows_shrinks_to_nothing_at_the_top_height() -> None:
    p = Params()
    assert reach.half_step_max(p, reach.hip_height_max(p)) == pytest.approx(0.0, abs=1e-6)
    assert reach.half_step_max(p, 1.2) < reach.half_step_max(p, 1.0)
    (line,) = reach.limits(resolve({"h_c": 1.2, "T_step": 0.55, "v_d": 1.0}))
    assert line.startswith("v_d 1.00 m/s needs steps of 0.55 m") and "at most" in line


def test_a_short_step_asks_more_of_the_knee_than_a_speed_capped_motor_gives() -> None:
    slow, fast = (reach.swing_joint_rates(resolve({"T_step": T})) for T in (0.5, 0.3))
    assert fast[0] > slow[0] and fast[1] > slow[1]  # the same swing in less time
    (line,) = reach.limits(resolve({"T_step": 0.3, "motor": "box2d-speed"}))
    assert line.startswith("T_step 0.30 s is too short for the swing: the knee")
    assert reach.limits(resolve({"T_step": 0.3, "motor": "box2d-speed", "omega_knee": 10.0})) == ()  # a faster one
    assert reach.limits(resolve({"T_step": 0.3})) == ()  # the torque motor caps no joint's speed
