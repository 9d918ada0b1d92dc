"""Clamping a number to an interval, the one operation every module's equations share."""

from __future__ import annotations


def clamp(x: float, lo: float, hi: float) -> float:
    """x held to [lo, hi] (lo <= hi): the same value as min(max(x, lo), hi), NaN and signed zeros included,
    at a fraction of the cost of the two builtins on the control tick's path."""
    return lo if x < lo else hi if x > hi else x
