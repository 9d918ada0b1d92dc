"""Scenario links: a setup (parameters, robot version, law, folders shown or locked, a name, the tab's
accessibility switches) carried in a URL.

viser 1.1's client opens its websocket at the page's path with the query stripped,
or at the URL given by its ``?websocket=`` parameter, and its HTTP server serves only
its own files. So a link is the plain class page with ``?websocket=`` pointing back
at the same server with the scenario in the websocket URL's query::

    http://HOST:PORT/?websocket=ws%3A//HOST%3APORT/%3Fv_d%3D0.8%26lock%3Dgait%26name%3DAnn

The server reads the scenario from the websocket request's path when the tab
connects (:func:`app.viser_internals.websocket_path`). Nothing is stored in the
browser, the link survives a reload, and a tab opened without it is a plain student tab.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from urllib.parse import parse_qsl, quote, urlencode, urlsplit

from app.page.biped_texts import biped_text
from app.page.choice import off_defaults
from app.page.folders import FOLDERS, Value
from app.page.language import LANGUAGES, N_, Translate, code_of
from biped.params import (
    STRATEGIES,
    VARIANTS,
    ParamError,
    Params,
    parse_value,
    resolve,
)

FOLDER_KEYS = {
    "run": "Run",
    "robot": "Robot",
    "gait": "Gait (LIPM)",
    "posture": "Posture and filter",
    "hip": "Hip gains",
    "knee": "Knee gains",
    "ankle": "Ankle gains",
    "exchange": "Leg exchange",
    "terrain": "Terrain",
}
"""Short names of the control folders in a link, and their titles on the panel."""
assert set(FOLDERS) <= set(FOLDER_KEYS.values())
NAME_LENGTH = 40
"""Longest student name kept (characters)."""
SWITCHES = ("hide", "lock", "name", "projector", "ghost", "describe", "keys", "lang")
"""Link keys that are not parameters."""
ON, OFF = ("1", "on", "true", "yes"), ("0", "off", "false", "no", "")
"""How a link turns a switch (``projector``, ``describe``, ``keys``) on or off."""
CODES = ", ".join(LANGUAGES)
"""The languages a link's ``lang=`` names."""


@dataclass(frozen=True)
class Scenario:
    """A setup a link carries. ``values`` are parameter overrides by name (the thesis's symbols where it has one)."""

    variant: str = Params().variant
    values: dict[str, Value] = field(default_factory=dict)
    hidden: frozenset[str] = frozenset()  # folder keys (FOLDER_KEYS) left off the panel
    locked: frozenset[str] = frozenset()  # folder keys shown but disabled
    name: str = ""  # the student's name on the teacher page
    projector: bool = False  # large fonts, thick lines
    ghost: str | None = None  # foot-placement law of a ghost robot beside this one
    describe: bool = False  # the robot described in words for a screen reader
    keys: bool = True  # single-key shortcuts on
    lang: str | None = None  # the page's language (`app.page.language`); None: the class's or the browser's


def _folders(text: str, key: str, notices: list[str], t: Translate) -> frozenset[str]:
    names = {part.strip().lower() for part in text.split(",") if part.strip()}
    if unknown := names - set(FOLDER_KEYS):
        notices.append(
            t("{key}={unknown} ignored: folders are {folders}").format(
                key=key, unknown=",".join(sorted(unknown)), folders=", ".join(FOLDER_KEYS)
            )
        )
    return frozenset(names & set(FOLDER_KEYS))


def _switch(pairs: dict[str, str], key: str, default: bool, notices: list[str], t: Translate) -> bool:
    """A link's on/off switch ``key``; its default if absent or neither on nor off (with a notice)."""
    text = pairs.get(key)
    if text is None:
        return default
    if text.strip().lower() in ON + OFF:
        return text.strip().lower() in ON
    notices.append(t("{key}={text} ignored; use {key}=on or {key}=off").format(key=key, text=repr(text)))
    return default


def _affordable(variant: str, values: dict[str, Value], notices: list[str], t: Translate) -> dict[str, Value]:
    """``values`` without a time step, sub-steps or solver iterations that would make the tab dearer to run
    than its engine's defaults: one link must not slow the class's robots down."""
    defaults = resolve({"variant": variant, "engine": values.get("engine", Params().sim.engine)}).sim
    kept = dict(values)

    def drop_if(dearer: bool, name: str, default: float) -> None:
        if name in kept and dearer:
            notices.append(
                t("{name}={value} costs more than its engine's {default}: using that").format(
                    name=name, value=kept.pop(name), default=f"{default:g}"
                )
            )

    drop_if(float(kept.get("dt", defaults.dt)) < defaults.dt, "dt", defaults.dt)
    control_dt = float(kept.get("dt", defaults.dt)) * int(kept.get("substeps", defaults.substeps))
    drop_if(control_dt < defaults.control_dt * (1 - 1e-9), "substeps", defaults.substeps)
    drop_if(int(kept.get("iterations", defaults.iterations)) > defaults.iterations, "iterations", defaults.iterations)
    return kept


def parse_scenario(query: str, t: Translate = N_) -> tuple[Scenario, list[str]]:
    """The scenario of a link's query (``v_d=0.8&lock=gait``) and one notice per value ignored (in ``t``'s
    language).

    A bad value falls back to the default for that value alone.
    """
    notices: list[str] = []
    pairs = dict(parse_qsl(query.lstrip("?"), keep_blank_values=True))
    variant = pairs.pop("variant", Params().variant)
    if variant not in VARIANTS:
        notices.append(
            t("variant={variant} ignored; choose one of: {choices}").format(
                variant=repr(variant), choices=", ".join(VARIANTS)
            )
        )
        variant = Params().variant
    values: dict[str, Value] = {}
    for key, text in pairs.items():
        if key in SWITCHES:
            continue
        try:
            values[key] = parse_value(key, text)
        except ParamError as error:
            notices.append(t("{error}; using the default").format(error=biped_text(str(error), t)))
    values = _affordable(variant, values, notices, t)
    ghost = pairs.get("ghost") or None
    if ghost is not None and ghost not in STRATEGIES:
        notices.append(
            t("ghost={ghost} ignored; choose a law: {laws}").format(ghost=repr(ghost), laws=", ".join(STRATEGIES))
        )
        ghost = None
    lang = code_of(pairs["lang"]) if "lang" in pairs else None
    if "lang" in pairs and lang is None:
        notices.append(t("lang={lang} ignored; choose one of: {codes}").format(lang=repr(pairs["lang"]), codes=CODES))
    scenario = Scenario(
        variant=variant,
        values=values,
        hidden=_folders(pairs.get("hide", ""), "hide", notices, t),
        locked=_folders(pairs.get("lock", ""), "lock", notices, t),
        name=pairs.get("name", "").strip()[:NAME_LENGTH],
        projector=_switch(pairs, "projector", False, notices, t),
        ghost=ghost,
        describe=_switch(pairs, "describe", False, notices, t),
        keys=_switch(pairs, "keys", True, notices, t),
        lang=lang,
    )
    return scenario, notices


def scenario_query(scenario: Scenario) -> str:
    """The query of a link to ``scenario``: its robot version and what differs from its defaults
    (`off_defaults`)."""
    pairs: dict[str, str] = {}
    if scenario.variant != Params().variant:
        pairs["variant"] = scenario.variant
    for name, value in off_defaults(scenario.variant, scenario.values).items():
        pairs[name] = f"{value:g}" if isinstance(value, float) else str(value)
    for key, folders in (("hide", scenario.hidden), ("lock", scenario.locked)):
        if folders:
            pairs[key] = ",".join(k for k in FOLDER_KEYS if k in folders)
    if scenario.name:
        pairs["name"] = scenario.name
    if scenario.projector:
        pairs["projector"] = "1"
    if scenario.ghost:
        pairs["ghost"] = scenario.ghost
    if scenario.describe:
        pairs["describe"] = "1"
    if not scenario.keys:
        pairs["keys"] = "off"
    if scenario.lang:
        pairs["lang"] = scenario.lang
    return urlencode(pairs)


def scenario_link(class_url: str, scenario: Scenario) -> str:
    """A link that opens the class page (``http://host:port``) with ``scenario`` applied."""
    host = urlsplit(class_url).netloc
    query = scenario_query(scenario)
    websocket = f"ws://{host}/" + (f"?{query}" if query else "")
    return f"http://{host}/?websocket={quote(websocket, safe='')}"
