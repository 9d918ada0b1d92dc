"""A robot's setup across switches: which values a change of robot version, preset or physics engine keeps,
and which a setup or a link must carry (the rest its robot version and engine bring back)."""

from __future__ import annotations

from collections.abc import Collection, Mapping

from app.page.folders import Value
from biped.engines import EngineMissingError, simulation_class
from biped.params import (
    ENGINE_BOUND,
    PARAM_SPECS,
    Params,
    params_for_preset,
    resolve,
    travelling_values,
    with_overrides,
)


def engine_missing(engine: str) -> str | None:
    """Why ``engine`` cannot run on this server (the install line of its missing extra), else None."""
    try:
        simulation_class(engine)
    except EngineMissingError as error:
        return str(error)
    return None


def off_defaults(variant: str, values: Mapping[str, Value]) -> dict[str, Value]:
    """Those of ``values`` that differ from the robot version's defaults on their engine (`resolve`), the
    engine itself if not pymunk: what a link or a setup must carry, since that engine brings the rest back."""
    plain = Params()
    defaults = resolve({"variant": variant, "engine": values.get("engine", plain.sim.engine)})
    return {
        name: value for name, value in values.items() if value != (plain if name == "engine" else defaults).get(name)
    }


def off_panel(params: Params, panel: Collection[str]) -> dict[str, Value]:
    """The values of ``params`` that no ``panel`` input shows and that differ from its robot version's
    defaults on its engine (`off_defaults`): what a link set beyond the panel, which a setup carries on."""
    hidden = {name: params.get(name) for name in PARAM_SPECS if name not in {*panel, "variant"}}
    return {name: value for name, value in off_defaults(params.variant, hidden).items() if name != "engine"}


def chosen(
    base: Params,
    values: Mapping[str, Value],
    preset_in_use: str | None,
    variant: str | None,
    preset: str | None,
    engine: str | None,
) -> tuple[Params, str | None]:
    """The new base and preset when a tab running ``base`` with ``values`` (its setup) picks a robot version,
    a preset or an engine: a version or preset runs on the engine in use; an engine alone runs these values
    there, but with the gains of that engine's motor. Raises ParamError for a name no dropdown offers."""
    switch = engine is not None and variant is None and preset is None
    engine = engine or base.sim.engine
    if preset:
        return params_for_preset(preset, engine), preset
    if switch:
        kept = {name: value for name, value in values.items() if name not in ENGINE_BOUND}
        return resolve({"variant": base.variant, **kept, "engine": engine}), preset_in_use
    return resolve({"variant": variant or base.variant, "engine": engine}), preset


def loaded(variant: str, values: Mapping[str, Value]) -> tuple[Params, str | None]:
    """The base of a setup (robot version and values, checked already), and why its engine is missing here
    (`engine_missing`; None: it is not): then the rest of it runs on pymunk, with the thesis's gains (the
    session says so in the page's language)."""
    missing = engine_missing(str(values.get("engine", Params().sim.engine)))
    if missing:
        values = {name: value for name, value in values.items() if name not in ENGINE_BOUND}
    return resolve({"variant": variant, **values}), missing


def with_law(base: Params, values: Mapping[str, Value], law: str) -> dict[str, Value]:
    """The panel's ``values`` over ``base`` once the foot-placement law is ``law``: the gains tuned for that law
    on this robot come with it (`biped.params.travelling_values`), as a link to the same setup gives them.
    Raises ParamError for a value that cannot be used."""
    brought = travelling_values(with_overrides(base, dict(values)), {"strategy": law})
    return {**values, "strategy": law, **{name: value for name, value in brought.items() if name in values}}


def changed(base: Params, values: Mapping[str, Value], changes: Mapping[str, Value]) -> dict[str, Value]:
    """The panel's ``values`` after ``changes``: a new foot-placement law brings the gains tuned for it
    (`with_law`), unless the same changes set them. Raises ParamError for a value that cannot be used."""
    law = changes.get("strategy", values["strategy"])
    if law == values["strategy"]:
        return {**values, **changes}
    return {**with_law(base, values, str(law)), **changes}
