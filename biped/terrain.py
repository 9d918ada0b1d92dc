"""The ground as pure geometry: a piecewise-linear height profile z = h(x), built from its parameters.

No physics here: each engine's simulation lays the profile's pieces down as static segments,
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

from .clamp import clamp
from .params import GroundParams, ParamError, parse_value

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
        return clamp(bisect_right(self.xs, x) - 1, 0, len(self.xs) - 2)

    def height(self, x: float) -> float:
        """Ground height h(x) (m)."""
        i = self._piece(x)
        x0, x1, z0, z1 = self.xs[i], self.xs[i + 1], self.zs[i], self.zs[i + 1]
        if x1 == x0:
            return z1
        s = clamp((x - x0) / (x1 - x0), 0.0, 1.0)
        return z0 + s * (z1 - z0)

    def slope(self, x: float) -> float:
        """Ground slope dh/dx of the piece under x (0 on a riser)."""
        i = self._piece(x)
        dx = self.xs[i + 1] - self.xs[i]
        return (self.zs[i + 1] - self.zs[i]) / dx if dx > 0 else 0.0

    def climb(self, x0: float, x1: float) -> float:
        """Height climbed (m) going from x0 to x1: h(x1) - h(x0)."""
        return self.height(x1) - self.height(x0)

    def profile(self, x0: float, x1: float) -> list[tuple[float, float]]:
        """The profile's points from x0 to x1 (x0 <= x1): both ends and every vertex between."""
        inside = range(bisect_right(self.xs, x0), bisect_right(self.xs, x1))
        return [(x0, self.height(x0)), *((self.xs[i], self.zs[i]) for i in inside), (x1, self.height(x1))]

    def highest(self, x0: float, x1: float) -> float:
        """Highest ground between x0 and x1 (m)."""
        return max(z for _, z in self.profile(min(x0, x1), max(x0, x1)))

    def support(self, x: float, back: float, front: float) -> tuple[float, float]:
        """(z, slope) at x of the line a rigid sole from x - back to x + front rests on, pressed down at x.

        The sole lies on the upper convex hull of the ground under it (monotone
        chain), on the hull's edge over x: on a plane that is the plane, on a tread
        it is the tread even where the sole hangs over a lower edge, on rough
        ground it bridges the hollows.
        """
        if back + front <= 0.0:
            return self.height(x), self.slope(x)
        hull: list[tuple[float, float]] = []
        for point in self.profile(x - back, x + front):
            while len(hull) > 1 and _cross(hull[-2], hull[-1], point) >= 0.0:
                hull.pop()
            hull.append(point)
        for (x0, z0), (x1, z1) in pairwise(hull):
            if x0 <= x <= x1 and x1 > x0:
                slope = (z1 - z0) / (x1 - x0)
                return z0 + slope * (x - x0), slope
        return self.height(x), self.slope(x)

    @cached_property
    def top(self) -> float:
        """The highest ground height anywhere (m)."""
        return max(self.zs)

    @cached_property
    def risers(self) -> tuple[float, ...]:
        """x of every vertical riser, in order."""
        pairs = zip(self.xs, self.xs[1:], self.zs, self.zs[1:])
        return tuple(x0 for x0, x1, z0, z1 in pairs if x0 == x1 and z0 != z1)

    @property
    def tread(self) -> float | None:
        """Length (m) of a stair tread, the same for every tread; None without stairs."""
        risers = self.risers
        return risers[1] - risers[0] if len(risers) > 1 else None

    def stairs_for(self, half: float) -> bool:
        """True when the treads are stair treads for a foot `half` long each way: shorter than two feet."""
        return self.tread is not None and _is_stair(0.0, self.tread, half)

    def foothold(self, x: float, half: float, overhang: float, stance_x: float, clearance: float = 0.0) -> float:
        """Shift (m) that puts a foot centred at x, `half` long each way, on one tread; 0 without risers.

        The tread is the stance foot's or a neighbour, the one nearest x; a stair
        tread (shorter than two feet) takes one foot at a time, so never the stance
        foot's own. The foot may reach `overhang` past a tread's edge where the next
        tread is lower (never into a higher riser). On a stair tread the shift goes
        to the middle of the ankle's window, which leaves the most room for a landing
        error either way; on longer ground, to the window's nearest point. On a stair
        tread that holds the whole sole, the heel keeps `clearance` off a higher riser
        behind (`_ankle_window`).
        """
        risers = self.risers
        if not risers:
            return 0.0
        edges = (-math.inf, *risers, math.inf)
        own = bisect_right(edges, stance_x) - 1
        near = (own - 1, own + 1) if _is_stair(edges[own], edges[own + 1], half) else (own - 1, own, own + 1)
        best, aim = math.inf, x
        for j in near:
            if 0 <= j < len(edges) - 1:
                a, b = edges[j], edges[j + 1]
                lo, hi = self._ankle_window(a, b, half, overhang, clearance)
                c = min(max(x, lo), hi)
                if abs(c - x) < abs(best):
                    best, aim = c - x, (lo + hi) / 2 if _is_stair(a, b, half) else c
        return aim - x

    def _ankle_window(
        self, a: float, b: float, half: float, overhang: float, clearance: float = 0.0
    ) -> tuple[float, float]:
        """(lo, hi): where the centre of a foot may go on the tread from a to b (m); its middle if nowhere.

        A stair tread that holds the whole sole (`_holds_sole`) keeps the heel `clearance` off
        the riser behind where it rises: a landing short of the window's middle by the swing
        servo's lag then leaves the heel on the tread, not on the edge above it.
        """
        z, behind = self.height((a + b) / 2), self.height(a - 1e-9)
        heel = clearance if behind > z and _holds_sole(a, b, half) else 0.0
        lo = a + half - (overhang if behind < z else 0.0) + heel
        hi = b - half + (overhang if self.height(b) < z else 0.0)
        return (lo, hi) if lo <= hi else ((a + b) / 2, (a + b) / 2)

    def pieces(self) -> list[tuple[tuple[float, float], tuple[float, float]]]:
        """The profile's straight pieces as ((x, z), (x, z)) end points, risers included."""
        points = list(zip(self.xs, self.zs))
        return [(a, b) for a, b in pairwise(points) if a != b]


def _is_stair(a: float, b: float, half: float) -> bool:
    """True for a tread from a to b shorter than two feet `half` long each way."""
    return b - a < 4.0 * half


def _holds_sole(a: float, b: float, half: float) -> bool:
    """True for a stair tread from a to b (`_is_stair`) on which a whole sole `half` long each way lies."""
    return 2.0 * half <= b - a < 4.0 * half


def _cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    """z of (a - o) x (b - o): positive when o, a, b turn counter-clockwise."""
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def terrain_profile(t: GroundParams) -> Terrain:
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
        edges = [x_up + i * t.stair_run for i in range(int(FEATURE_LENGTH / t.stair_run) + 1)]
        for i, (x0, x1) in enumerate(pairwise(edges), start=1):
            xs += [x0, x1]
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


def terrain_spec(t: GroundParams) -> str:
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
