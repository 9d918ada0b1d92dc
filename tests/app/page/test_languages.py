"""The catalogs (complete, up to date with the code, placeholders kept), biped's texts mapped, the choice of a tab's
language, and a page switched at run time, without a browser."""

from __future__ import annotations

import re
import sys
from collections import Counter
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
import viser
from babel.messages.pofile import read_po
from helpers import ROOT, Frames, page_session, shown_status

from app.classroom.lesson import EXERCISES, LessonTab
from app.page import choice
from app.page.biped_texts import PARAM_DOCS, WHOLE, biped_text, translated_figure
from app.page.folders import PARAMS
from app.page.help import HELP, help_markdown
from app.page.inputs import MARK, default_mark
from app.page.language import DEFAULT, LANGUAGES, N_, PSEUDO, accepted, choose, code_of, language
from app.page.session import Session
from biped.analysis import analysis_figures, v_d_meaning
from biped.engines.core import BLOW_UP
from biped.params import PARAM_SPECS, STRATEGIES, ParamError, parse_value, resolve
from biped.reach import limits

sys.path.insert(0, str(ROOT / "scripts"))

import catalogs

SHIPPED = tuple(code for code in LANGUAGES if code != "en")


def po(path: Path, code: str | None = None):
    with open(path, "rb") as file:
        return read_po(file, locale=code)


def template_ids() -> set[str]:
    return {message.id for message in po(catalogs.POT) if message.id}


def marks(text: str) -> Counter[str]:
    """What a translation must keep of its message: the placeholders, bold and code marks."""
    return Counter(re.findall(r"\{[^{}]*\}", text)) + Counter({"**": text.count("**"), "`": text.count("`")})


@pytest.mark.parametrize("code", SHIPPED)
def test_every_message_has_a_translation_that_keeps_its_placeholders(code: str) -> None:
    catalog = {message.id: message for message in po(catalogs.LOCALE / code / "LC_MESSAGES" / "messages.po", code)}
    catalog.pop("", None)
    assert set(catalog) == template_ids()
    untranslated = [mid for mid, message in catalog.items() if not message.string or message.fuzzy]
    assert not untranslated, f"{code}: {len(untranslated)} untranslated, e.g. {untranslated[:3]}"
    changed = [mid for mid, message in catalog.items() if marks(mid) != marks(message.string)]
    assert not changed, f"{code}: placeholders or marks differ in {changed[:3]}"
    for mid, message in catalog.items():  # and each formats with the names the code gives
        names = dict.fromkeys(re.findall(r"\{(\w+)", mid), 1.0)
        assert message.string.format(**names) if names else message.string


def test_the_catalogs_are_up_to_date_with_the_code_and_the_help_text() -> None:
    extracted = {message.id for message in catalogs.extracted() if message.id}
    template = template_ids()
    assert extracted == template, (
        f"run scripts/catalogs.py: new {sorted(extracted - template)[:3]}, gone {sorted(template - extracted)[:3]}"
    )
    stale = [path for path, content in catalogs.catalogs().items() if path.read_bytes() != content]
    assert not stale, f"run scripts/catalogs.py: {stale} not up to date"


def test_the_pseudo_locale_marks_every_message_and_keeps_its_placeholders() -> None:
    pseudo = language(PSEUDO)
    assert pseudo("Reset") == "⟦Rését⟧"
    assert pseudo("Step {steps}: mean speed {mean:.2f} m/s, touchdown speed {touchdown:.2f} m/s, v_d {v_d:.2f} m/s;"
                  " {distance:.1f} m walked.").count("{mean:.2f}") == 1  # fmt: skip
    assert catalogs.pseudo("see `lang=de` and <b>{x}</b>") == "⟦séé `lang=de` áñd <b>{x}</b>⟧"


def test_biped_texts_are_all_mapped() -> None:
    """Every text biped gives the page is a message: the panel's parameter docs, the fall reasons, what v_d
    means, what the robot cannot do, the analysis figures' words."""
    assert {PARAM_SPECS[name].doc for name in PARAMS} <= set(PARAM_DOCS)
    source = (ROOT / "biped" / "engines" / "core.py").read_text(encoding="utf-8")
    reasons = {BLOW_UP, *re.findall(r'reason = "([^"]+)"', source)}
    assert len(reasons) >= 4 and reasons <= set(WHOLE)
    de = language("de")
    texts = [v_d_meaning(resolve({"strategy": law})) for law in STRATEGIES]
    texts += limits(resolve({"h_c": 1.3})) + limits(resolve({"v_d": 1.5, "T_step": 0.6, "engine": "box2d"}))
    texts += [f"{error}" for error in _param_errors()]
    assert len(texts) > len(STRATEGIES) + 2
    assert all(biped_text(text, de) != text for text in texts), [t for t in texts if biped_text(t, de) == t]


def _param_errors() -> list[str]:
    errors = []
    for name, value in (("v_d", "fast"), ("v_d", "9"), ("strategy", "magic"), ("nonsense", "1"), ("rough_seed", "1.5")):
        try:
            parse_value(name, value)
        except ParamError as error:
            errors.append(str(error))
    return errors


def test_the_analysis_figures_are_translated() -> None:
    params = resolve({})
    zh = language("zh")
    for figure in analysis_figures([], params):
        english = [figure.layout.title.text, figure.layout.xaxis.title.text, figure.layout.yaxis.title.text]
        english += [trace.name for trace in figure.data if trace.name]
        translated_figure(figure, zh)
        shown = [figure.layout.title.text, figure.layout.xaxis.title.text, figure.layout.yaxis.title.text]
        shown += [trace.name for trace in figure.data if trace.name]
        assert all(s != e or e in ("v_d",) for s, e in zip(shown, english)), shown


def test_the_help_text_is_its_messages_put_together() -> None:
    original = HELP.read_text(encoding="utf-8")
    assert " ".join(help_markdown(N_).split()) == " ".join(original.split())
    german = help_markdown(language("de"))
    assert "## Wie der Roboter geht" in german and "    ẍ = (g / h_c) · x" in german
    assert german.count("\n| ") == original.count("\n| ")  # the table's rows


def test_a_tabs_language_is_its_own_choice_then_the_class_then_the_browser() -> None:
    assert [code_of(tag) for tag in ("de-AT", "zh-CN", "zh-Hans-SG", "zh-TW", "pt-BR", "en-XA")] == [
        "de", "zh", "zh", None, None, PSEUDO
    ]  # fmt: skip
    assert list(accepted("pt-BR,fr;q=0.5,de-DE;q=0.8,en;q=0.1,es;q=0")) == ["de", "fr", "en"]
    assert list(accepted("en-XA")) == []  # the pseudo-locale only by a link
    assert choose("es", "fr", "de") == "es"
    assert choose(None, "fr", "de") == "fr"
    assert choose(None, None, "de-CH, en;q=0.5") == "de"
    assert choose(None, None, "pt, ja") == "en"


@pytest.fixture
def session(server: viser.ViserServer) -> Iterator[Session]:
    with ThreadPoolExecutor(max_workers=1) as files:
        yield page_session(server, files)


def hints(controls) -> set[str]:
    return {handle.hint for handles in controls.members.values() for handle in handles if handle.hint}


def test_switching_the_language_retranslates_the_page_and_keeps_the_run(session: Session) -> None:
    frames, controls = Frames(session), session.page.controls
    frames.run(2.0)
    assert controls.reset.label == "Reset" and "steps" in controls.status.content
    english = hints(controls)
    session.toggle_pause()
    session.set_language("de")
    frames.run(1.0)
    time = session.mirror.time
    assert (controls.reset.label, controls.pause.label, controls.step.label) == ("Zurücksetzen", "Weiter", "Einzeltakt")
    assert controls.inputs["h_c"].hint.startswith("h_c: konstante LIPM-Höhe der Hüfte")
    assert controls.folders["Gait (LIPM)"].label == "Gang (LIPM)" and "Schritte" in controls.status.content
    assert controls.push.options == ("◀ nach hinten stoßen", "nach vorn stoßen ▶")
    assert controls.access.language.value == "Deutsch"
    assert hints(controls) and not english & hints(controls)  # every input's hint, each slider's too
    session.set_language("fr", own=False)  # the class's language leaves a student's own choice
    session.toggle_pause()
    frames.run(1.0)
    assert controls.reset.label == "Zurücksetzen" and session.mirror.time > time > 0
    session.set_language("zh")
    frames.run(0.5)
    assert controls.reset.label == "重置" and controls.pause.label == "暂停"
    assert "步" in controls.status.content


def test_a_sliders_mark_is_a_word_but_the_law_thesis_a_name() -> None:
    de = language("de")
    assert default_mark("h_c", resolve({}), lambda label: de.pgettext(MARK, label)) == ((1.11, "Dissertation"),)
    assert de("thesis") == "thesis" and "thesis" not in language(DEFAULT)  # a dropdown's name stays


def test_the_sessions_notices_are_said_in_its_language(session: Session, monkeypatch: pytest.MonkeyPatch) -> None:
    """The notices the new layout moved out of the session (a setup's missing engine from `choice.loaded`, a
    recording too short from the `Recorder`, a refused value) come in the page's language."""
    monkeypatch.setattr(choice, "engine_missing", lambda engine: "pip install 'biped-lab[box2d]'" * (engine == "box2d"))
    frames = Frames(session)
    session.set_language("de")
    session.load("point-feet", {"engine": "box2d", "v_d": 0.3})
    frames.run(0.5)
    assert said(session).startswith("Die Engine dieser Einstellung fehlt (pip")
    assert session.mirror.params.sim.engine == "pymunk" and session.mirror.params.gait.v_d == 0.3
    session.toggle_record(None)
    frames.run(0.05)
    session.toggle_record(None)
    frames.run(0.05)
    assert said(session) == "Aufnahme verworfen: kürzer als 0.2 s."
    session.choose(engine="nonexistent")
    frames.run(0.05)
    assert said(session).startswith("Ignoriert: engine='nonexistent' ist")
    assert "Ignoriert" in shown_status(session)
    session.set_language("fr")  # the last notice is said again in the new language
    frames.run(0.05)
    assert said(session).startswith("Ignoré") and "Ignoriert" not in shown_status(session)


def said(session: Session) -> str:
    """The session's last notice, as its page shows it now."""
    assert session.notice is not None
    return session.notice(session.texts)


def test_a_verdict_shown_is_said_again_in_the_new_language(session: Session) -> None:
    """A Lesson verdict on the page is judged again on the run it judged (not the run now), in the new language."""
    frames = Frames(session)
    lesson = LessonTab(session.gui, session.call_soon, lambda: session.runs, lambda *_: None)
    frames.run(1.0)
    steps = session.runs.step_count
    lesson._check(EXERCISES[0], "0.8 m/s")
    shown = lesson.results[EXERCISES[0].key]
    assert shown.content.startswith("❌ **Not yet**: walk at least") and "You predicted: 0.8 m/s" in shown.content
    frames.run(1.0)  # the run goes on walking
    session.set_language("de")
    frames.run(0.05)
    assert shown.content.startswith("❌ **Noch nicht**: laufe zuerst mindestens 10 Schritte")
    assert f"(bisher {steps})" in shown.content and "Deine Vorhersage: 0.8 m/s" in shown.content
