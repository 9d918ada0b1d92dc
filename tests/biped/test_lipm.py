"""LIPM closed form, the thesis's foot-placement law, orbital energy and capture point."""

import math

import pytest
from helpers import step_mean_velocity

from biped.lipm import (
    capture_point,
    lipm_state,
    orbital_energy,
    thesis_foot_placement,
    time_constant,
)

G, H_C, T_STEP = 9.81, 1.11, 0.4
TC = time_constant(H_C, G)


def integrate(x: float, v: float, t: float, n: int = 20000) -> tuple[float, float]:
    """RK4 on xddot = g / h_c x."""
    h, w2 = t / n, G / H_C
    for _ in range(n):
        k1x, k1v = v, w2 * x
        k2x, k2v = v + h / 2 * k1v, w2 * (x + h / 2 * k1x)
        k3x, k3v = v + h / 2 * k2v, w2 * (x + h / 2 * k2x)
        k4x, k4v = v + h * k3v, w2 * (x + h * k3x)
        x += h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    return x, v


def test_time_constant_matches_notes() -> None:
    assert TC == pytest.approx(0.3364, abs=1e-4)
    assert T_STEP / TC == pytest.approx(1.19, abs=0.01)


@pytest.mark.parametrize(("x0", "v0", "t"), [(0.173, 0.0, 0.4), (-0.1, 0.6, 0.3), (0.05, -0.2, 0.7)])
def test_closed_form_matches_numerical_integration(x0: float, v0: float, t: float) -> None:
    assert lipm_state(x0, v0, t, TC) == pytest.approx(integrate(x0, v0, t), abs=1e-9)


def test_placement_coefficients_match_notes() -> None:
    # p = 0.405 v_s - 0.226 v_d for the thesis numbers
    assert thesis_foot_placement(1.0, 0.0, T_STEP, TC) == pytest.approx(0.405, abs=1e-3)
    assert thesis_foot_placement(0.0, 1.0, T_STEP, TC) == pytest.approx(-0.226, abs=1e-3)


@pytest.mark.parametrize("v_s", [0.2, 0.6, 0.77, 1.3])
@pytest.mark.parametrize("v_d", [0.3, 0.6, 1.0])
def test_foot_placement_reaches_v_d_at_next_touchdown(v_s: float, v_d: float) -> None:
    p = thesis_foot_placement(v_s, v_d, T_STEP, TC)
    assert lipm_state(-p, v_s, T_STEP, TC)[1] == pytest.approx(v_d, abs=1e-12)


def test_ideal_gait_mean_speed_is_below_touchdown_speed() -> None:
    p = thesis_foot_placement(0.6, 0.6, T_STEP, TC)
    assert step_mean_velocity(-p, 0.6, T_STEP, TC) == pytest.approx(0.54, abs=0.01)


def test_orbital_energy_is_constant_along_a_stance() -> None:
    e0 = orbital_energy(-0.1, 0.6, H_C, G)
    for t in (0.1, 0.2, 0.4, 0.9):
        assert orbital_energy(*lipm_state(-0.1, 0.6, t, TC), H_C, G) == pytest.approx(e0, abs=1e-12)


def test_foot_at_the_capture_point_brings_the_pendulum_to_rest() -> None:
    x, v = 0.05, 0.4
    xi = capture_point(x, v, TC)
    x_rel, v_rel = lipm_state(x - xi, v, 5.0, TC)
    assert abs(x_rel) < 1e-6 and abs(v_rel) < 1e-6
    assert math.isclose(orbital_energy(x - xi, v, H_C, G), 0.0, abs_tol=1e-12)
