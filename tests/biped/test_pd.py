"""Low-pass filter step response, PD law and the motor models."""

import math

import pytest

from biped.params import Params
from biped.pd import (
    SPEED_MOTORS,
    box2d_motor,
    box2d_speed_motor,
    joint_gains,
    low_pass,
    pd_output,
    posture_rate,
    torque_motor,
)


def test_filter_step_response_is_first_order() -> None:
    a, y = 0.075, 0.0
    for n in range(1, 60):
        y = low_pass(y, 1.0, a)
        assert y == pytest.approx(1.0 - (1.0 - a) ** n)
    assert 0.98 < y < 1.0


def test_filter_with_a_one_passes_through() -> None:
    assert low_pass(0.3, 2.0, 1.0) == 2.0


def test_pd_law() -> None:
    assert pd_output(48.5, 0.85, 0.3, 0.1, 2.0) == pytest.approx(48.5 * 0.2 - 0.85 * 2.0)


def test_torque_motor_clips_at_the_limit() -> None:
    assert torque_motor(250.0, 100.0) == 100.0
    assert torque_motor(-250.0, 100.0) == -100.0
    assert torque_motor(12.5, 100.0) == 12.5


def test_box2d_motor_sign_picks_speed_magnitude_scales_cap() -> None:
    assert box2d_motor(0.25, 4.0, 100.0) == (4.0, 25.0)
    assert box2d_motor(-3.0, 6.0, 100.0) == (-6.0, 100.0)


def test_box2d_speed_motor_clips_u_to_the_joint_speed_and_keeps_the_full_cap() -> None:
    assert box2d_speed_motor(2.5, 4.0, 100.0) == (2.5, 100.0)
    assert box2d_speed_motor(-9.0, 6.0, 100.0) == (-6.0, 100.0)
    assert box2d_speed_motor(0.0, 4.0, 100.0) == (0.0, 100.0)
    assert SPEED_MOTORS == {"box2d": box2d_motor, "box2d-speed": box2d_speed_motor}


def test_posture_rate_pushes_toward_theta_d() -> None:
    assert posture_rate(1.5, 0.1, 0.1, 0.3, 0.0) < 0.0  # leaning too far forward: rotate back
    assert posture_rate(1.5, 0.1, 0.1, 0.1, 0.0) == 0.0
    assert math.copysign(1, posture_rate(1.5, 0.1, 0.1, 0.1, 1.0)) == -1


def test_joint_gains_are_both_legs_alike_and_zero_at_undriven_ankles() -> None:
    g = Params().gains
    kp, kd = joint_gains(g, ankles=True)
    assert kp == [g.kp_hip, g.kp_knee, g.kp_ankle] * 2 and kd == [g.kd_hip, g.kd_knee, g.kd_ankle] * 2
    kp, kd = joint_gains(g, ankles=False)
    assert kp[2] == kp[5] == kd[2] == kd[5] == 0.0 and kp[:2] == kp[3:5] == [g.kp_hip, g.kp_knee]
