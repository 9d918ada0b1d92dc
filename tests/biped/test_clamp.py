"""`biped.clamp`: the interval hold the equations share is min(max(x, lo), hi), to the bit."""

import math

import pytest

from biped.clamp import clamp


@pytest.mark.parametrize("x", [-2.0, -1.0, -0.5, -0.0, 0.0, 0.25, 1.0, 3.0, math.inf, -math.inf])
@pytest.mark.parametrize(("lo", "hi"), [(-1.0, 1.0), (0.0, 1.0), (-0.0, 0.0), (0.5, 0.5)])
def test_clamp_is_min_of_max_to_the_bit(x: float, lo: float, hi: float) -> None:
    expected = min(max(x, lo), hi)
    got = clamp(x, lo, hi)
    assert got == expected and math.copysign(1.0, got) == math.copysign(1.0, expected)


def test_clamp_passes_nan_through_as_min_of_max_does() -> None:
    assert math.isnan(clamp(math.nan, 0.0, 1.0)) and math.isnan(min(max(math.nan, 0.0), 1.0))


def test_clamp_keeps_integers() -> None:
    assert clamp(7, 0, 5) == 5 and clamp(-3, 0, 5) == 0 and clamp(2, 0, 5) == 2
