"""The thesis's robot versions and the named runs (presets): their own numbers over the defaults.

Thesis chapter "Experimentation and Results": the point-feet robot used hip K_p 100.5 and
theta_d 0.3; the robot with its feet held at 0.71 rad used hip K_p 45.5, no ankle gains and
theta_d 0.2; the final robot is the default. Both earlier versions start from the set-up's
x0 = 0.25 (l. 618); x0 = 0.173 came with the final robot (l. 1092). The thesis does not say
where the ankle joins the foot: over its centre on the final robot, at its heel for the held
feet, whose sole then rocks about the ankle the LIPM pivots on (docs/design.md, "Where the
ankle joins the foot").
"""

from __future__ import annotations

from dataclasses import fields
from functools import cache
from typing import Any

from .schema import VARIANTS, FilterParams, GainParams, ParamError, Params, with_overrides

_EARLIER = {"kp_ankle": 0.0, "kd_ankle": 0.0, "x0": 0.25}
_VARIANT_OVERRIDES: dict[str, dict[str, Any]] = {
    "point-feet": {**_EARLIER, "kp_hip": 100.5, "theta_d": 0.3},
    "feet-no-ankle-control": {**_EARLIER, "kp_hip": 45.5, "theta_d": 0.2, "ankle_at": 0.0},
    "feet-ankle-control": {},
}

# The thesis's final robot from its two initial positions (section "Feet with correct
# ankle control"): its law on the measured state at each leg exchange (l. 420, 468) and
# one running posture integral (l. 503, 711), so that the torso holds theta_d (l. 1139)
# and the robot walks faster than v_d, as the thesis's did (l. 1090, 1169).
_THESIS_FINAL: dict[str, Any] = {
    "variant": "feet-ankle-control",
    "strategy": "thesis",
    "handover": "measured",
    "posture_reset": "never",
}
_STAIRS = {"variant": "feet-ankle-control", "terrain": "stairs", "stair_run": 0.45}
PRESETS: dict[str, dict[str, Any]] = {
    "thesis-final": {**_THESIS_FINAL, "x0": 0.173},
    "thesis-x0-0.25": {**_THESIS_FINAL, "x0": 0.25},
    "ramp up 5°": {"variant": "feet-ankle-control", "terrain": "slope", "slope_deg": 5.0},
    "ramp down 5°": {"variant": "feet-ankle-control", "terrain": "slope", "slope_deg": -5.0},
    "stairs up 4 cm": {**_STAIRS, "stair_rise": 0.04},
    "stairs down 4 cm": {**_STAIRS, "stair_rise": -0.04, "stair_run": 0.35},  # 0.45 m treads fall going down
    "rough 2 cm": {"variant": "feet-ankle-control", "terrain": "rough", "rough_amp": 0.02, "rough_seed": 1},
}
"""Named runs: the thesis's final robot from its two starts, and the default robot on each terrain."""

GAIN_NAMES: tuple[str, ...] = tuple(f.name for cls in (GainParams, FilterParams) for f in fields(cls))
"""The thesis's joint and posture gains and the filter weight, by flat name: what a robot version and a motor tune."""
VARIED: tuple[str, ...] = tuple(dict.fromkeys(name for values in _VARIANT_OVERRIDES.values() for name in values))
"""Every value some robot version sets for itself (its start, theta_d, gains)."""


@cache
def params_for_variant(variant: str) -> Params:
    """The thesis's parameters for one robot version on pymunk (any engine: `resolve`), built once."""
    if variant not in _VARIANT_OVERRIDES:
        raise ParamError(f"unknown robot variant {variant!r}; choose one of: {', '.join(VARIANTS)}")
    return with_overrides(Params(), {"variant": variant, **_VARIANT_OVERRIDES[variant]})


def thesis_gains(variant: str) -> dict[str, float]:
    """The thesis's joint and posture gains and filter weight for one robot version, by flat name."""
    version = params_for_variant(variant)
    return {name: version.get(name) for name in GAIN_NAMES}
