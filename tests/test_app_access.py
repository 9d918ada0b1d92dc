"""The robot in words, the shortcuts switch, the links' accessibility switches and the images' alt text,
without a browser (frames on a simulated clock)."""

from __future__ import annotations

import io
import itertools
import re
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
import viser
from helpers import Frames

from app.classroom.scenario import Scenario, parse_scenario, scenario_query
from app.page import access
from app.page.describe import STEP_PERIOD, TEXTS
from app.page.images import image_html, png
from app.page.session import Session

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture
def session(server: viser.ViserServer) -> Iterator[Session]:
    with ThreadPoolExecutor(max_workers=1) as files:
        yield Session(server, server.gui, server.scene, owner=None, files=files)


def said(frames: Frames, seconds: float, log: list[tuple[float, str]]) -> None:
    """Run ``seconds`` of frames, keeping every new text of the live region with its wall time."""
    region = frames.session.controls.describer.region
    for _ in range(round(seconds / 0.25)):
        frames.run(0.25)
        text = re.sub(r"<[^>]+>", "", region.content)
        if not log or log[-1][1] != text:
            log.append((frames.now, text))


def test_the_description_says_the_steps_a_push_its_recovery_a_fall_and_a_reset(session: Session) -> None:
    session.set_describe(True)
    frames, log = Frames(session), []
    said(frames, 12.0, log)
    assert log[0][1] == TEXTS["standing"].format(v_d=0.6)
    steps = [at for at, text in log if text.startswith("Step ")]
    assert len(steps) >= 2 and all(b - a >= STEP_PERIOD for a, b in itertools.pairwise(steps))
    session.push(1.0)
    said(frames, 8.0, log)
    texts = [text for _, text in log]
    assert any(text.startswith("Pushed forward at step") and "0.50 m/s" in text for text in texts)
    assert any(text.startswith("Recovered from the push by step") for text in texts)
    session.set_push_impulse(1.0)
    for _ in range(2):
        session.push(-1.0)
    said(frames, 3.0, log)
    fall = session.sim.fall
    assert fall is not None and f"The robot fell at step {fall.steps}" in log[-1][1] and fall.reason in log[-1][1]
    session.reset()
    said(frames, 1.0, log)
    assert any(text.startswith("Reset: a new run from t = 0") for _, text in log[-3:])


def test_a_tab_without_the_description_is_sent_none_of_it(session: Session) -> None:
    region = session.controls.describer.region
    frames = Frames(session)
    session.push(1.0)
    frames.run(4.0)
    assert region.content == "" and not region.visible  # Nothing was assigned: no message was sent.
    session.set_describe(True)
    frames.run(1.0)
    assert region.visible and "Step " in region.content  # Turned on: where the run is, at once.
    session.set_describe(False)
    frames.run(0.5)
    assert not region.visible


def test_the_shortcuts_go_with_the_tab_and_the_teachers_choice(session: Session) -> None:
    controls = session.controls
    hotkeys = {command.label: key for command, key in controls._hotkeys}
    assert set(hotkeys.values()) == {"space", "R", "S", "C", "F", "B", "N"}

    def keys() -> set[object]:
        return {command.hotkey for command, _ in controls._hotkeys}

    controls.set_keys(on=False)
    assert keys() == {None} and not controls.access.keys.value
    assert controls.access.text.content == access.KEYS_OFF_TEXT
    controls.set_keys(on=True, allowed=False)  # The teacher's off wins over the tab's on.
    assert keys() == {None} and controls.access.keys.disabled
    assert controls.access.text.content == access.KEYS_CLASS_OFF_TEXT
    controls.set_keys(allowed=True)
    assert keys() == set(hotkeys.values()) and not controls.access.keys.disabled


def test_every_key_is_listed_in_the_panel_the_help_and_docs() -> None:
    shown = {"space": "Space"}
    keys = [shown.get(key, key) for key in ("space", "R", "S", "C", "F", "B", "N")]
    help_text = (ROOT / "app" / "data" / "help_text.md").read_text(encoding="utf-8")
    doc = (ROOT / "docs" / "accessibility.md").read_text(encoding="utf-8")
    for key in keys:
        assert f"**{key}**" in access.KEYS_ON_TEXT
        assert f"| {key} |" in help_text
        assert re.search(rf"^\| {key} \|", doc, re.MULTILINE)


def test_a_link_turns_the_description_on_and_the_shortcuts_off() -> None:
    scenario = Scenario(describe=True, keys=False)
    assert scenario_query(scenario) == "describe=1&keys=off"
    assert parse_scenario("describe=1&keys=off") == (scenario, [])
    assert parse_scenario("describe=On&keys=NO")[0] == scenario
    assert parse_scenario("")[0] == Scenario()


def test_a_bad_switch_in_a_link_gives_a_notice_and_its_default() -> None:
    scenario, notices = parse_scenario("describe=maybe&keys=sometimes&projector=2")
    assert (scenario.describe, scenario.keys, scenario.projector) == (False, True, False)
    assert notices == [
        "projector='2' ignored; use projector=on or projector=off",
        "describe='maybe' ignored; use describe=on or describe=off",
        "keys='sometimes' ignored; use keys=on or keys=off",
    ]


def test_an_image_is_a_png_with_its_alt_text() -> None:
    from PIL import Image

    rgb = np.random.default_rng(0).integers(0, 256, (7, 5, 3), dtype=np.uint8)
    assert np.array_equal(np.asarray(Image.open(io.BytesIO(png(rgb))).convert("RGB")), rgb)
    html = image_html(rgb, 'a "grid" <of> cells')
    assert html.startswith('<img src="data:image/png;base64,') and 'alt="a &quot;grid&quot; &lt;of&gt; cells"' in html
