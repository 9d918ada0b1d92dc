"""The English texts that reach the page from biped (and from the layers under the page), as the app's messages:
a fall's reason, what v_d means under a law, what the robot cannot do, a parameter's meaning, a refused value,
the analysis figures' words, the server's capacity line, a recording's limit.

biped stays free of the app's catalogs: each of its texts is listed here, whole or as a template whose
``{fields}`` match its figures, and `biped_text` translates one (tests/app/page/test_languages.py checks that the
list still matches biped's texts).
"""

from __future__ import annotations

import re
from functools import lru_cache

import plotly.graph_objects as go

from app.page.language import N_, Translate

WHOLE = (
    N_("a part other than a foot touched the ground"),
    N_("torso too low"),
    N_("torso tilted too far"),
    N_("physics blow-up (non-finite or runaway state)"),
    N_("Touchdown return map with orbital-energy contours"),
    N_("Landing offset p per step: commanded vs actual"),
    N_("step"),
    N_("speed (m/s)"),
    N_("mean speed (CoM)"),
    N_("touchdown speed (hip)"),
    N_("orbital energy E (J/kg)"),
    N_("touchdowns"),
    N_("LIPM target"),
    N_("hip x from the new stance ankle at touchdown (m)"),
    N_("hip speed at touchdown (m/s)"),
    N_("commanded p"),
    N_("actual p"),
    N_("actual - commanded"),
    N_("ankle ahead of hip (m)"),
    N_("hip"),
    N_("knee"),
)
"""biped's texts that have no figures in them."""
PARAM_DOCS = (
    N_("foot-placement law (biped.placement); thesis: v_d is touchdown speed"),
    N_("constant LIPM height of the hip (CoM)"),
    N_("duration of one step"),
    N_("desired forward speed: mean speed, or touchdown speed under strategy=thesis"),
    N_("initial hip (LIPM point) ahead of the stance foot"),
    N_("desired forward torso lean"),
    N_("torso-angle gain"),
    N_("torso-rate gain"),
    N_("low-pass filter weight per servo step"),
    N_("hip stiffness"),
    N_("hip damping"),
    N_("knee stiffness"),
    N_("knee damping"),
    N_("ankle stiffness"),
    N_("ankle damping"),
    N_("LIPM state at leg exchange: measured hip (thesis l. 420) or ideal x0' = -p, xdot0' = v_s (l. 466)"),
    N_(
        "posture integral: restarted at each leg exchange, or never (one running integral, thesis l. 503);"
        " auto: never for strategy=thesis"
    ),
    N_("leg exchange: clock (after T_step) or contact (at the swing foot's touchdown, thesis l. 406)"),
    N_("ground: flat, slope, stairs or rough (after a flat run-up)"),
    N_("slope angle, uphill positive"),
    N_("stair riser height, negative for down"),
    N_("stair tread length"),
    N_("rough ground: largest height either way"),
    N_("rough ground: random seed of the profile"),
)
"""What each parameter on the panel means (`biped.params.PARAM_SPECS`' docs)."""
TEMPLATES = (
    N_("the {law} law aims v_d at the touchdown speed (the peak of a step)"),
    N_("the {law} law aims v_d at the mean speed of a step"),
    N_("Speed per step against v_d: {meaning}"),
    N_("h_c {h_c} m is above what the leg reaches with a bent knee ({top} m)"),
    N_(
        "v_d {v_d} m/s needs steps of {length} m; at h_c {h_c} m the leg reaches {reach} m in T_step {T_step} s"
        " (at most {v_max} m/s)"
    ),
    N_(
        "T_step {T_step} s is too short for the swing: the {joint} would turn at {rate} rad/s, its motor at most"
        " {limit}"
    ),
    N_("{name}={value} is not a valid choice; choose one of: {choices}"),
    N_("{name}={value} is not a number; {range}"),
    N_("{name}={value} is out of range; {range}"),
    N_("{name}={value} must be a whole number; {range}"),
    N_("{name} must be between {lo} and {hi}"),
    N_("unknown parameter {name}; valid names: {names}"),
    N_("server at capacity: {tabs} tabs, running at {rtf}x real time"),
    N_("server at capacity: {tabs} tab, running at {rtf}x real time"),
    N_("it reached the {seconds} s limit"),
    N_("it reached the {size} MB size limit"),
)
"""biped's texts with figures (or other texts) in them: a ``{field}`` stands for each."""


@lru_cache(maxsize=len(TEMPLATES))
def _pattern(template: str) -> re.Pattern[str]:
    parts = re.split(r"\{(\w+)\}", template)
    return re.compile(
        "".join(re.escape(part) if i % 2 == 0 else f"(?P<{part}>.+?)" for i, part in enumerate(parts)), re.DOTALL
    )


def biped_text(text: str, t: Translate) -> str:
    """``text`` (one of biped's) translated by ``t``: whole, or by the first template it fits, its fields
    translated in turn; a text that fits none stays as it is."""
    if text in WHOLE or text in PARAM_DOCS:
        return t(text)
    for template in TEMPLATES:
        if match := _pattern(template).fullmatch(text):
            return t(template).format(**{name: biped_text(value, t) for name, value in match.groupdict().items()})
    return t(text)


def translated_figure(figure: go.Figure, t: Translate) -> go.Figure:
    """One of biped's analysis figures with its title, axis titles and trace names translated."""
    figure.update_layout(
        title_text=biped_text(figure.layout.title.text or "", t),
        xaxis_title_text=biped_text(figure.layout.xaxis.title.text or "", t),
        yaxis_title_text=biped_text(figure.layout.yaxis.title.text or "", t),
    )
    figure.for_each_trace(lambda trace: trace.update(name=biped_text(trace.name or "", t)))
    return figure
