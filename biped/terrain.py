"""The ground as pure geometry: a piecewise-linear height profile z = h(x), built from its parameters.

No physics here: `simulation` lays the profile's pieces down as static segments,
and the controller asks it for the ground height and slope under its feet. Four
kinds (`TERRAINS`), each a flat run-up from the start, then its feature for
`FEATURE_LENGTH` metres, then flat again:
- flat: z = 0 everywhere (one piece, the ground before terrain existed);
- slope: a ramp at slope_deg degrees, uphill positive;
- stairs: treads of stair_run with risers of stair_rise (negative: down);
- rough: heights drawn uniformly within +-rough_amp from rough_seed, every
  rough_spacing metres, joined by straight pieces.
A vertical riser is two vertices at the same x; the height there is the upper
piece's (the profile is continuous from the right).
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass
from functools import cached_property
from itertools import pairwise

import numpy as np

from .params import ParamError, TerrainParams, parse_value

GROUND_EXTENT = (-100.0, 100_000.0)  # m, where the ground begins and ends
FEATURE_LENGTH = 200.0  # m, length of a terrain's slope, stairs or rough stretch after the run-up
SPEC_FORMS = "flat, slope:DEGREES, stairs:RISE_M:RUN_M, rough:AMPLITUDE_M:SEED"
_SPEC_FIELDS = {
    "flat": (),
    "slope": ("slope_deg",),
    "stairs": ("stair_rise", "stair_run"),
    "rough": ("rough_amp", "rough_seed"),
}


@dataclass(frozen=True)
class Terrain:
    """A ground profile: vertices (xs[i], zs[i]) with xs non-decreasing (equal xs: a riser)."""

    xs: tuple[float, ...]
    zs: tuple[float, ...]
    spec: str

    @property
    def flat(self) -> bool:
        """True for level ground at z = 0 everywhere."""
        return not any(self.zs)

    def _piece(self, x: float) -> int:
        """Index i of the piece (xs[i], xs[i + 1]) under x, the upper one at a riser."""
        return min(max(bisect_right(self.xs, x) - 1, 0), len(self.xs) - 2)

    def height(self, x: float) -> float:
        """Ground height h(x) (m)."""
        i = self._piece(x)
        x0, x1, z0, z1 = self.xs[i], self.xs[i + 1], self.zs[i], self.zs[i + 1]
        if x1 == x0:
            return z1
        s = min(max((x - x0) / (x1 - x0), 0.0), 1.0)
        return z0 + s * (z1 - z0)

    def slope(self, x: float) -> float:
        """Ground slope dh/dx of the piece under x (0 on a riser)."""
        i = self._piece(x)
        dx = self.xs[i + 1] - self.xs[i]
        return (self.zs[i + 1] - self.zs[i]) / dx if dx > 0 else 0.0

    def highest(self, x0: float, x1: float) -> float:
        """Highest ground between x0 and x1 (m), vertices and both ends."""
        lo, hi = min(x0, x1), max(x0, x1)
        inside = [z for x, z in zip(self.xs, self.zs) if lo <= x <= hi]
        return max([self.height(lo), self.height(hi), *inside])

    @cached_property
    def risers(self) -> tuple[float, ...]:
        """x of every vertical riser, in order."""
        pairs = zip(self.xs, self.xs[1:], self.zs, self.zs[1:])
        return tuple(x0 for x0, x1, z0, z1 in pairs if x0 == x1 and z0 != z1)

    def foothold(self, x: float, half: float) -> float:
        """Shift (m) that puts a foot centred at x, `half` long each way, wholly on one tread.

        0 where no riser lies under the foot; else the smallest move onto this tread
        or a neighbour (a tread shorter than the foot takes it at its middle).
        """
        risers = self.risers
        if not risers:
            return 0.0
        edges = (-math.inf, *risers, math.inf)
        i = bisect_right(edges, x) - 1
        best = math.inf
        for j in (i - 1, i, i + 1):
            if 0 <= j < len(edges) - 1:
                a, b = edges[j], edges[j + 1]
                c = min(max(x, a + half), b - half) if b - a >= 2 * half else (a + b) / 2
                best = c - x if abs(c - x) < abs(best) else best
        return best

    def pieces(self) -> list[tuple[tuple[float, float], tuple[float, float]]]:
        """The profile's straight pieces as ((x, z), (x, z)) end points, risers included."""
        points = list(zip(self.xs, self.zs))
        return [(a, b) for a, b in pairwise(points) if a != b]


def terrain_profile(t: TerrainParams) -> Terrain:
    """The ground of these terrain parameters; the same parameters give the same profile."""
    start, end = GROUND_EXTENT
    x_up, x_end = t.run_up, t.run_up + FEATURE_LENGTH
    if t.terrain == "flat":
        xs, zs = [start, end], [0.0, 0.0]
    elif t.terrain == "slope":
        climb = FEATURE_LENGTH * math.tan(math.radians(t.slope_deg))
        xs, zs = [start, x_up, x_end, end], [0.0, 0.0, climb, climb]
    elif t.terrain == "stairs":
        xs, zs = [start, x_up], [0.0, 0.0]
        for i in range(1, int(FEATURE_LENGTH / t.stair_run) + 1):
            x = x_up + (i - 1) * t.stair_run
            xs += [x, x + t.stair_run]
            zs += [i * t.stair_rise, i * t.stair_rise]
        xs.append(end)
        zs.append(zs[-1])
    else:
        n = int(FEATURE_LENGTH / t.rough_spacing)
        heights = np.random.default_rng(t.rough_seed).uniform(-t.rough_amp, t.rough_amp, n)
        heights[-1] = 0.0
        xs = [start, *(x_up + i * t.rough_spacing for i in range(n + 1)), end]
        zs = [0.0, 0.0, *(float(z) for z in heights), 0.0]
    return Terrain(tuple(xs), tuple(zs), terrain_spec(t))


def terrain_spec(t: TerrainParams) -> str:
    """The terrain as the CLI writes it: flat, slope:DEGREES, stairs:RISE_M:RUN_M or rough:AMPLITUDE_M:SEED."""
    return ":".join([t.terrain, *(f"{getattr(t, name):g}" for name in _SPEC_FIELDS[t.terrain])])


def parse_terrain(text: str) -> dict[str, object]:
    """Parameter overrides for a terrain SPEC (`SPEC_FORMS`); ParamError naming the valid forms."""
    kind, *values = (part.strip() for part in text.split(":"))
    names = _SPEC_FIELDS.get(kind)
    if names is None or len(values) != len(names):
        raise ParamError(f"bad terrain {text!r}; valid forms: {SPEC_FORMS}")
    try:
        return {"terrain": kind, **{name: parse_value(name, v) for name, v in zip(names, values)}}
    except ParamError as error:
        raise ParamError(f"bad terrain {text!r}: {error}; valid forms: {SPEC_FORMS}") from None
