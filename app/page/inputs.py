"""The panel's parameter inputs as pure functions of their specs: a dropdown's label, a slider's label, step and
mark, and each input's hint (in the page's language)."""

from __future__ import annotations

import math

from app.page.biped_texts import biped_text
from app.page.language import N_, NP_, Translate
from biped.params import MOTOR_GAIN_UNITS, PARAM_SPECS, Params, ParamSpec, motor_gains

CHOICE_LABELS = {
    "strategy": N_("Foot placement"),
    "handover": N_("LIPM hand-over"),
    "posture_reset": N_("Posture integral"),
    "exchange": N_("Exchange legs by"),
    "terrain": N_("Ground"),
}
WHEN = {
    "tick": N_("applies at the next control tick"),
    "step": N_("applies at the next step boundary (leg exchange)"),
    "reset": N_("applies at the next Reset"),
}


FINEST_STEP = 1e-7
"""viser shows a slider's value to at most 7 decimals."""


def slider_step(spec: ParamSpec, value: float | None = None) -> float:
    """A power-of-ten step of about 1/200 of the range that still hits the thesis value (and ``value``)."""
    step = 10.0 ** math.floor(math.log10((spec.hi - spec.lo) / 200.0))
    targets = [float(spec.default)] if value is None else [float(spec.default), value]
    while step > FINEST_STEP and any(abs(round(t / step) * step - t) > 1e-9 * max(1.0, abs(t)) for t in targets):
        step /= 10.0
    return step


def decimals(step: float) -> int:
    """Decimals a slider of this power-of-ten step shows."""
    return max(0, -math.floor(math.log10(step) + 1e-9))


def slider_label(spec: ParamSpec, motor: str) -> str:
    """Symbol and unit; a joint gain's unit on one of BipedalWalker's motors is that motor's (`MOTOR_GAIN_UNITS`)."""
    unit = MOTOR_GAIN_UNITS.get(motor, {}).get(spec.name, spec.unit)
    return f"{spec.symbol} [{unit}]" if unit else spec.symbol


MARK = "slider mark"
"""The catalogs' context of a slider mark's label: there "thesis" is a word to translate, not the law's name."""


def default_mark(name: str, defaults: Params, t: Translate = N_) -> tuple[tuple[float, str], ...]:
    """A slider's mark: the value ``defaults`` (a robot version's on its engine) give it, "tuned" where that
    engine's motor brings gains tuned for it under that law (`motor_gains`), else "thesis" (as ``t`` says them
    in the context MARK)."""
    spec = PARAM_SPECS[name]
    value = min(max(float(defaults.get(name)), float(spec.lo)), float(spec.hi))
    tuned = motor_gains(defaults.variant, defaults.sim.motor, defaults.gait.strategy)
    return ((value, t(NP_("slider mark", "tuned") if name in tuned else NP_("slider mark", "thesis"))),)


def hint(spec: ParamSpec, t: Translate = N_) -> str:
    """Symbol, meaning, thesis value (the default) and when a change takes effect, in ``t``'s language."""
    unit = f" {spec.unit}" if spec.choices is None and spec.unit not in ("", "-") else ""
    default = str(spec.default) if spec.choices is not None else f"{spec.default:g}{unit}"
    return t("{symbol}: {doc}. Default {default}; {when}.").format(
        symbol=spec.symbol, doc=biped_text(spec.doc, t), default=default, when=t(WHEN[spec.applies])
    )
