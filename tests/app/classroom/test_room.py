"""Scenario links, the lesson's checks on real headless runs, the teacher's table, chart and QR code."""

from __future__ import annotations

from dataclasses import replace
from urllib.parse import parse_qs, urlsplit

import numpy as np
import pytest
import viser
from helpers import scenario_params

from app.classroom.lesson import EXERCISES, check_point_feet, check_push, check_speed
from app.classroom.room import _describe, change_text
from app.classroom.scenario import Scenario, parse_scenario, scenario_link, scenario_query
from app.classroom.teacher import class_figure, qr_image, table_html
from app.page.language import language
from app.sim.runs import RunLog
from app.viser_internals import websocket_path
from biped.engines.pymunk import Simulation
from biped.params import Params, params_for_preset, params_for_variant, resolve, with_overrides
from biped.robot import total_mass


def test_a_link_round_trips_its_scenario() -> None:
    scenario = Scenario(
        variant="point-feet",
        values={"v_d": 0.8, "strategy": "thesis", "T_step": 0.5},
        hidden=frozenset({"hip"}),
        locked=frozenset({"gait", "robot"}),
        name="Ann B",
        projector=True,
        ghost="deadbeat",
        describe=True,
        keys=False,
    )
    link = scenario_link("http://192.0.2.2:8080", scenario)
    (websocket,) = parse_qs(urlsplit(link).query)["websocket"]
    assert websocket.startswith("ws://192.0.2.2:8080/?")
    parsed, notices = parse_scenario(urlsplit(websocket).query)
    assert notices == []
    assert parsed == scenario
    assert scenario_params(parsed).gait.v_d == 0.8 and scenario_params(parsed).variant == "point-feet"


def test_a_bad_value_falls_back_alone_with_one_notice_each() -> None:
    scenario, notices = parse_scenario("v_d=fast&T_step=0.5&strategy=magic&lock=gait,nothing&ghost=x&variant=wheels")
    assert scenario.values == {"T_step": 0.5}
    assert scenario.locked == frozenset({"gait"})
    assert scenario.ghost is None and scenario.variant == Params().variant
    assert len(notices) == 5
    assert any("v_d" in n and "between" in n for n in notices)
    assert any("strategy" in n and "regression" in n for n in notices)


def test_a_link_cannot_make_its_tab_dearer_than_its_engines_defaults() -> None:
    scenario, notices = parse_scenario("dt=0.0001&substeps=5&iterations=100&mu=0.5")
    assert scenario.values == {"mu": 0.5} and len(notices) == 3
    assert "dt=0.0001 costs more than its engine's 0.001" in notices[0]
    box2d, notices = parse_scenario("engine=box2d&dt=0.001")
    assert box2d.values == {"engine": "box2d"} and "0.02" in notices[0]
    cheaper, notices = parse_scenario("dt=0.002&substeps=5")
    assert cheaper.values == {"dt": 0.002, "substeps": 5} and notices == []


def test_only_what_differs_from_the_defaults_goes_in_the_link() -> None:
    defaults = params_for_variant(Params().variant)
    assert scenario_query(Scenario(values={"v_d": defaults.gait.v_d})) == ""
    assert scenario_query(Scenario(values={"v_d": 0.75})) == "v_d=0.75"


def test_the_teachers_table_names_each_change_of_setup_one_dropped_too() -> None:
    before = ("feet-ankle-control", {"engine": "pymunk", "mu": 0.5, "v_d": 0.6})
    dropped = _describe(before, ("feet-ankle-control", {"engine": "pymunk", "v_d": 0.7}))
    assert change_text(dropped) == "v_d 0.6 → 0.7, mu 0.5 → default"
    assert change_text(_describe(before, ("point-feet", dict(before[1])))) == "robot point-feet"
    assert change_text(_describe(before, before)) == "reset"
    german = change_text(dropped, language("de"))  # in the teacher page's language: its words, not the symbols
    assert german.startswith("v_d 0.6 → 0.7, mu 0.5 → ") and "default" not in german


def test_the_websocket_path_is_read_from_the_live_connection() -> None:
    class Client:
        client_id = 7

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        assert websocket_path(server, Client()) == "/"  # No such connection: a plain student tab.
    finally:
        server.stop()


def run_log(params: Params, steps: int, push: float = 0.0, push_at: float = 3.0) -> RunLog:
    """A RunLog filled from a real headless run (what the session's frames would give it)."""
    sim, log = Simulation(params, 0), RunLog(params)
    pushed = push == 0.0
    while sim.fall is None and sim.step_count < steps:
        if not pushed and sim.time >= push_at:
            sim.push(push)
            log.step_count = sim.step_count
            log.push(push, total_mass(params))
            pushed = True
        sim.step()
    log.steps.extend(sim.telemetry.steps)
    log.step_count, log.time, log.fall = sim.step_count, sim.time, sim.fall
    return log


def test_walking_at_0_8_passes_only_with_the_right_v_d() -> None:
    base = params_for_variant(Params().variant)
    assert check_speed(run_log(with_overrides(base, {"v_d": 0.83}), 14)).passed
    assert not check_speed(run_log(base, 14)).passed  # The default v_d = 0.6 walks 0.58 m/s.
    assert not check_speed(run_log(with_overrides(base, {"v_d": 0.83}), 4)).passed  # Too few steps to judge.


def test_the_overshoot_and_its_removal() -> None:
    overshoot, removed = (next(e for e in EXERCISES if e.key == key).check for key in ("overshoot", "posture"))
    thesis = params_for_preset("thesis-final")
    assert overshoot(run_log(thesis, 14)).passed
    assert not removed(run_log(thesis, 14)).passed
    fixed = run_log(with_overrides(thesis, {"posture_reset": "exchange"}), 14)
    assert removed(fixed).passed and not overshoot(fixed).passed


def test_a_strong_push_must_be_survived() -> None:
    base = params_for_variant(Params().variant)
    assert check_push(run_log(base, 18, push=0.45)).passed
    assert not check_push(run_log(base, 18, push=0.2)).passed  # Too weak.
    assert not check_push(run_log(base, 18, push=1.5)).passed  # Falls (a push of 1.0 N s, 1.48 m/s, is survived).


@pytest.mark.parametrize(
    "variant, strategy, passed",
    [("point-feet", "thesis", True), ("point-feet", "regression", False), ("feet-ankle-control", "thesis", False)],
)
def test_point_feet_fall_under_the_thesis_law(variant: str, strategy: str, passed: bool) -> None:
    params = resolve({"variant": variant, "strategy": strategy})
    assert check_point_feet(run_log(params, 6)).passed is passed


def test_the_qr_code_is_big_and_black_on_white() -> None:
    image = qr_image("http://192.0.2.2:8080")
    assert image.shape[0] == image.shape[1] >= 300 and image.shape[2] == 3
    assert set(np.unique(image)) == {0, 255}
    assert (image[:40, :40] == 255).all()  # The quiet zone.


def test_the_table_and_chart_take_students_rows() -> None:
    from app.classroom.room import Row, RunPoint

    row = Row("<Ann>", "fallen", 12, 0.7, 0.6, "thesis", "point-feet", "box2d", "v_d 0.6 → 0.7", 0.0, {"speed": True},
              {"speed": "<b>faster</b> than v_d"})  # fmt: skip
    html = table_html([row], 30.0)
    assert "&lt;Ann&gt;" in html and "fallen" in html and "✅1" in html and "30 s ago" in html
    assert "“&lt;b&gt;faster&lt;/b&gt; than v_d”" in html  # the student's prediction, as text
    assert "point-feet on box2d" in html and "on pymunk" not in table_html([replace(row, engine="pymunk")], 30.0)
    figure = class_figure([RunPoint("Ann", 0.6, 0.7, True, "thesis", "point-feet", "box2d", 0.4)])
    assert figure.data[1].marker.symbol == ("x",) and "point-feet on box2d" in figure.data[1].text[0]
