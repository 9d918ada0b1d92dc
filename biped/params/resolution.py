"""From a few named values to a run's parameters: which values travel with a robot version, engine,
motor or law (`profile_defaults`, `law_gains`), laid down in order by `resolve`."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from .gains import LAW_VERSION_MOTOR_GAINS, motor_gains
from .schema import ENGINES, PARAM_SPECS, ParamError, Params, parse_value, with_overrides
from .versions import GAIN_NAMES, PRESETS, VARIED, params_for_variant, thesis_gains

ENGINE_DEFAULTS: dict[str, dict[str, Any]] = {
    "pymunk": {name: PARAM_SPECS[name].default for name in ("dt", "substeps", "motor")},
    "box2d": {"dt": 0.02, "substeps": 1, "motor": "box2d-speed"},
}
"""Each engine's own time step, sub-steps and motor: pymunk's are the defaults; Box2D's are
Gymnasium's BipedalWalker's, one physics step per 50 Hz control tick, and its speed motor."""
PROFILES: tuple[str, ...] = ("variant", "engine", "motor")
"""The parameters that bring defaults of their own for others (`profile_defaults`)."""
ENGINE_BOUND: frozenset[str] = frozenset(
    {"engine", *(name for own in ENGINE_DEFAULTS.values() for name in own), *GAIN_NAMES}
)
"""The values that go with the physics engine: it, its motor and step rate, and the gains, which go with the motor."""


def profile_defaults(
    variant: str, engine: str, motor: str | None = None, strategy: str = PARAM_SPECS["strategy"].default
) -> dict[str, Any]:
    """Every value a run's robot version, engine and motor choose, by flat name.

    The version's thesis numbers (its start x0, theta_d and gains); the engine's time step,
    sub-steps and motor (`motor` instead when given); then the gains tuned for that motor,
    if it has its own (`motor_gains`: gains go with the motor, docs/design.md).
    """
    if engine not in ENGINE_DEFAULTS:
        raise ParamError(f"unknown engine {engine!r}; choose one of: {', '.join(ENGINES)}")
    sim = {"engine": engine, **ENGINE_DEFAULTS[engine]}
    if motor is not None:
        sim["motor"] = parse_value("motor", motor)
    version = params_for_variant(variant)
    own = {name: version.get(name) for name in ("variant", *VARIED, *GAIN_NAMES)}
    return {**own, **sim, **motor_gains(variant, sim["motor"], strategy)}


def resolve(overrides: dict[str, Any], base: Params | None = None) -> Params:
    """`base` (default: all defaults) with `overrides` by flat name, each checked.

    When `overrides` name a robot version, engine or motor (`PROFILES`), their defaults
    (`profile_defaults`, with `base`'s version and engine, and its motor unless the engine
    is named) come first, so that `engine=box2d` brings Box2D's step rate and `motor=box2d`
    the thesis's gains back. The step rate is the engine's: without `engine` named, `base`'s
    time step and sub-steps stay. A law named alone brings the gains that depend on it (`law_gains`).
    """
    base = base or Params()
    if not overrides.keys() & set(PROFILES):
        return with_overrides(base, {**law_gains(base, overrides), **overrides})
    variant = parse_value("variant", overrides.get("variant", base.variant))
    engine = parse_value("engine", overrides.get("engine", base.sim.engine))
    motor = overrides.get("motor", None if "engine" in overrides else base.sim.motor)
    strategy = parse_value("strategy", overrides.get("strategy", base.gait.strategy))
    defaults = profile_defaults(variant, engine, motor, strategy)
    if "engine" not in overrides:
        defaults.update(dt=base.sim.dt, substeps=base.sim.substeps)
    return with_overrides(base, {**defaults, **overrides})


def law_gains(base: Params, overrides: dict[str, Any]) -> dict[str, float]:
    """The gains a change of law in `overrides` brings where the version's gains depend on the law
    (`LAW_VERSION_MOTOR_GAINS`: to or from `thesis`), as `profile_defaults` gives them; {} otherwise."""
    key = (base.variant, base.sim.motor)
    if "strategy" not in overrides or key not in LAW_VERSION_MOTOR_GAINS:
        return {}
    new = parse_value("strategy", overrides["strategy"])
    if (new == "thesis") == (base.gait.strategy == "thesis"):
        return {}
    return {**thesis_gains(base.variant), **motor_gains(*key, new)}


def travelling_values(base: Params, overrides: Mapping[str, Any]) -> dict[str, Any]:
    """The values that change along with `overrides`, beyond those they name: what `resolve(overrides, base)`
    sets differently from `base`, by flat name.

    A robot version, engine or motor named brings its defaults (`profile_defaults`), a change of law the
    gains that depend on it (`law_gains`); a value that brings nothing of its own gives {}.
    """
    resolved = resolve(dict(overrides), base)
    return {name: value for name, value in resolved.flat().items() if name not in overrides and value != base.get(name)}


def params_for_preset(name: str, engine: str = "pymunk") -> Params:
    """The parameters of a named preset on `engine`, with that engine's defaults (`resolve`)."""
    if name not in PRESETS:
        raise ParamError(f"unknown preset {name!r}; choose one of: {', '.join(PRESETS)}")
    return resolve({**PRESETS[name], "engine": engine})
