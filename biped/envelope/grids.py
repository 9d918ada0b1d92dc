"""The walking envelope's sections and targets, and the grids and step budgets it walks (`Grids`, `QUICK`)."""

from __future__ import annotations

from dataclasses import dataclass

from ..params import ENGINES, VARIANTS, ParamError
from ..track import TRACK_SPEEDS

SECTIONS: tuple[str, ...] = ("atlas", "rough", "stairs", "slopes", "pushes", "versions", "track", "real_time")
ATLAS_PASS_PCT = 95.0  # % of the possible atlas cells that must pass
VELOCITY_BAND_PCT = 5.0  # %, the largest |velocity error| of a passing atlas cell or slope
TRACK_BAND_PCT = 1.0  # %, the largest |velocity error| of a passing track speed
PUSH_TARGET_MPS = 1.0  # m/s, the velocity change to survive at every phase, each way
REAL_TIME_RATIO = 0.6  # the full stack's speed over physics alone (`bench`'s full_over_physics_ratio)
STATUSES: tuple[str, ...] = ("pass", "slow-or-fast", "stalled", "fall", "error", "impossible", "skipped")
"""A cell's status: passed; walked every step too slow or too fast; fewer steps in the time limit without a
fall; fell; the walk raised; the robot cannot do it (not walked); its engine is not installed (not walked)."""


def _linspace(lo: float, hi: float, count: int) -> tuple[float, ...]:
    return tuple(round(lo + (hi - lo) * i / (count - 1), 12) for i in range(count))


@dataclass(frozen=True)
class Grids:
    """Every grid and step budget of the envelope; the defaults are the full benchmark.

    rough_min_shares: for each of rough_amps, the share of the seeds that must walk every step.
    push_step, push_resolution, push_limit: `pushes.largest_push`'s search (m/s).
    """

    name: str = "full"
    atlas_v_d: tuple[float, ...] = _linspace(0.3, 1.0, 6)
    atlas_T_step: tuple[float, ...] = _linspace(0.3, 0.55, 6)
    atlas_h_c: tuple[float, ...] = (0.9, 1.0, 1.1, 1.2)
    atlas_steps: int = 200
    rough_amps: tuple[float, ...] = (0.03, 0.04)
    rough_min_shares: tuple[float, ...] = (1.0, 0.9)
    rough_seeds: tuple[int, ...] = tuple(range(1, 21))
    rough_steps: int = 150
    stair_rises: tuple[float, ...] = tuple(round(0.01 * i, 2) for i in range(-5, 7) if i)
    stair_runs: tuple[float, ...] = (0.35, 0.45, 0.5, 0.6, 0.8)
    stairs_steps: int = 100
    slopes_deg: tuple[float, ...] = (-12.0, -6.0, 6.0, 12.0)
    slopes_steps: int = 150
    push_v_d: float = 0.6
    push_phases: int = 10
    push_step: float = 0.25
    push_resolution: float = 0.025
    push_limit: float = 3.0
    versions: tuple[str, ...] = VARIANTS
    engines: tuple[str, ...] = ENGINES
    versions_steps: int = 250
    track_speeds: tuple[float, ...] = TRACK_SPEEDS
    track_steps: int = 200
    bench_seconds: float = 10.0
    bench_rounds: int = 3

    def __post_init__(self) -> None:
        if len(self.rough_amps) != len(self.rough_min_shares):
            raise ParamError("rough_amps and rough_min_shares must have one entry each per amplitude")


FULL = Grids()
"""The full benchmark: `Grids`' defaults."""

QUICK = Grids(
    name="quick",
    atlas_v_d=(0.6,),
    atlas_T_step=(0.4,),
    atlas_h_c=(1.1, 1.3),
    atlas_steps=40,
    rough_amps=(0.03,),
    rough_min_shares=(1.0,),
    rough_seeds=(1,),
    rough_steps=40,
    stair_rises=(0.04,),
    stair_runs=(0.45,),
    stairs_steps=30,
    slopes_deg=(6.0,),
    slopes_steps=40,
    push_phases=2,
    push_step=0.5,
    push_resolution=0.5,
    push_limit=1.0,
    versions_steps=40,
    track_speeds=(0.6,),
    track_steps=40,
    bench_seconds=1.0,
    bench_rounds=1,
)
"""A few cells of every grid and short walks: the whole envelope in well under a minute, for tests."""


def parse_sections(text: str) -> tuple[str, ...]:
    """NAME[,NAME...] of SECTIONS, in SECTIONS order; ParamError naming the valid sections."""
    names = [name.strip() for name in text.split(",")]
    unknown = [name for name in names if name not in SECTIONS]
    if unknown or not names:
        raise ParamError(f"unknown section {', '.join(map(repr, unknown))}; choose from {', '.join(SECTIONS)}")
    return tuple(name for name in SECTIONS if name in names)
