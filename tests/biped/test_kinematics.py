"""Inverse kinematics round-trips through forward kinematics; unreachable targets are clamped."""

import math

import pytest

from biped.kinematics import extension_rate, joint_angles, leg_ik, segment_end


def leg_fk(thigh: float, shin: float, l_thigh: float, l_shin: float) -> tuple[float, float]:
    """Ankle position (dx, dz) from the hip for absolute segment angles: the forward kinematics the IK inverts."""
    return segment_end(*segment_end(0.0, 0.0, thigh, l_thigh), shin, l_shin)


L = 0.57


@pytest.mark.parametrize(
    ("dx", "dz"), [(0.0, -1.01), (-0.173, -1.01), (0.3, -0.8), (0.2, -0.6), (-0.4, -0.9), (0.0, -0.3)]
)
def test_ik_round_trips_through_fk(dx: float, dz: float) -> None:
    legs = leg_ik(dx, dz, L, L)
    assert legs.reachable
    assert leg_fk(legs.thigh, legs.shin, L, L) == pytest.approx((dx, dz), abs=1e-12)
    assert legs.shin - legs.thigh <= 0.0  # the knee bends forward, within its cap


def test_unequal_segments_round_trip() -> None:
    legs = leg_ik(0.1, -0.7, 0.5, 0.4)
    assert leg_fk(legs.thigh, legs.shin, 0.5, 0.4) == pytest.approx((0.1, -0.7), abs=1e-12)


def test_matches_the_thesis_equations_for_the_stance_leg() -> None:
    x_t, h = 0.1, 1.11 - 0.1
    lv = math.hypot(x_t, h)
    theta1 = math.acos((2 * L * L - lv * lv) / (2 * L * L))
    gamma1 = (math.pi - theta1) / 2 - math.atan(x_t / h)
    legs = leg_ik(-x_t, -h, L, L)
    hip, knee, _ = joint_angles(legs, 0.0)
    assert hip == pytest.approx(gamma1)
    assert knee == pytest.approx(-(math.pi - theta1))


def test_unreachable_target_is_clamped_and_reported() -> None:
    legs = leg_ik(0.0, -2.0, L, L)
    assert not legs.reachable
    assert leg_fk(legs.thigh, legs.shin, L, L) == pytest.approx((0.0, -2 * L), abs=1e-9)


def test_level_foot_ankle() -> None:
    legs = leg_ik(0.1, -1.0, L, L)
    _, _, ankle = joint_angles(legs, 0.0)
    assert legs.shin + ankle == pytest.approx(0.0)


@pytest.mark.parametrize("bend", [0.05, 0.3, 0.5, 0.964, 1.5, 2.5])
def test_extension_rate_is_the_leg_lengths_derivative_by_the_knee(bend: float) -> None:
    def length(q: float) -> float:
        return math.sqrt(2.0 * L * L * (1.0 + math.cos(q)))

    h = 1e-6
    assert extension_rate(L, L, bend) == pytest.approx(-(length(bend + h) - length(bend - h)) / (2 * h), rel=1e-6)
    assert extension_rate(L, L, bend) == pytest.approx(L * math.sin(bend / 2.0), rel=1e-12)  # equal segments
