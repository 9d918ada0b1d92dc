"""PTA swing trajectory: boundary conditions and peak."""

import pytest

from biped.swing import pta_x, pta_z

T, TM, ZFM = 0.4, 0.2, 0.222


def test_x_starts_and_ends_at_rest() -> None:
    assert pta_x(0.0, -0.2, 0.3, T) == pytest.approx((-0.2, 0.0))
    assert pta_x(T, -0.2, 0.3, T) == pytest.approx((0.3, 0.0))
    assert pta_x(T / 2, -0.2, 0.3, T)[0] == pytest.approx(0.05)


def test_z_lifts_to_peak_at_t_m_and_lands_with_zero_velocity() -> None:
    assert pta_z(0.0, 0.0, ZFM, 0.0, TM, T) == pytest.approx((0.0, 0.0))
    assert pta_z(TM, 0.0, ZFM, 0.0, TM, T) == pytest.approx((ZFM, 0.0))
    assert pta_z(T, 0.0, ZFM, 0.0, TM, T) == pytest.approx((0.0, 0.0), abs=1e-12)
    samples = [pta_z(i * T / 400, 0.0, ZFM, 0.0, TM, T)[0] for i in range(401)]
    assert max(samples) == pytest.approx(ZFM)
    assert min(samples) >= 0.0


def test_velocity_is_the_derivative_of_position() -> None:
    h = 1e-6
    for t in (0.05, 0.15, 0.25, 0.35):
        x1, x2 = pta_x(t - h, 0.0, 0.4, T)[0], pta_x(t + h, 0.0, 0.4, T)[0]
        z1, z2 = pta_z(t - h, 0.0, ZFM, 0.0, TM, T)[0], pta_z(t + h, 0.0, ZFM, 0.0, TM, T)[0]
        assert pta_x(t, 0.0, 0.4, T)[1] == pytest.approx((x2 - x1) / (2 * h), rel=1e-5)
        assert pta_z(t, 0.0, ZFM, 0.0, TM, T)[1] == pytest.approx((z2 - z1) / (2 * h), rel=1e-5)
