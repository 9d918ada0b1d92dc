"""The classroom app on Box2D, the thesis's engine: chosen on the panel, in a link or a teacher's setup."""

from __future__ import annotations

from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor

import pytest
import viser
from helpers import FRAME, Frames, needs_box2d, page_session, scenario_params, shown_status

from app.classroom.ghost import Ghost
from app.classroom.scenario import Scenario, parse_scenario, scenario_query
from app.page import atlas
from app.page.inputs import slider_step
from app.page.session import Session
from app.sim.host import Frame, Reset, Run, SimHost
from biped.engines import BOX2D_MISSING, EngineMissingError, simulation_class
from biped.engines.pymunk import Simulation
from biped.params import BOX2D_SPEED_GAINS, PARAM_SPECS, PRESETS, Params, resolve, thesis_gains


@pytest.fixture
def session(server: viser.ViserServer) -> Iterator[Session]:
    with ThreadPoolExecutor(max_workers=1) as files:
        yield page_session(server, files)


@needs_box2d
def test_the_host_builds_each_reset_on_the_engine_its_parameters_name() -> None:
    host, box2d, box2d_class = SimHost(), resolve({"engine": "box2d"}), simulation_class("box2d")
    for params, kind in ((Params(), Simulation), (box2d, box2d_class), (box2d, box2d_class)):
        result = host.handle({1: (Reset(params), Run(5))})[1]
        assert isinstance(result, Frame) and result.last is not None
        assert type(host.simulation(1)) is kind
        assert result.last.t == pytest.approx(5 * params.sim.control_dt)


@needs_box2d
def test_choosing_box2d_walks_in_real_time_and_versions_and_presets_stay_on_it(session: Session) -> None:
    frames = Frames(session)
    session.choose(engine="box2d")
    frames.run(2.0)
    params = session.mirror.params
    assert (params.sim.engine, params.sim.control_dt) == ("box2d", 0.02)
    assert all(params.get(name) == value for name, value in BOX2D_SPEED_GAINS.items())
    assert session.mirror.time == pytest.approx(2.0, abs=2 * FRAME)  # 50 ticks a wall second, not 100
    assert session.mirror.step_count >= 4 and session.mirror.fall is None
    assert session.page.controls.engine.value == "box2d" and "engine **Box2D**" in shown_status(session)
    (mark,) = session.page.controls.inputs["kp_hip"]._impl.props._marks
    assert (mark.value, mark.label) == (BOX2D_SPEED_GAINS["kp_hip"], "tuned")  # the gain Restore defaults gives
    session.choose(preset="thesis-final")
    frames.run(FRAME)
    assert (session.mirror.params.sim.engine, session.mirror.params.gait.strategy) == ("box2d", "thesis")
    session.choose(variant="point-feet")
    frames.run(FRAME)
    assert (session.mirror.params.sim.engine, session.mirror.params.variant) == ("box2d", "point-feet")
    assert session.setup()[1]["engine"] == "box2d"
    session.choose(engine="pymunk")
    frames.run(1.0)
    assert session.mirror.params == resolve({"variant": "point-feet"})
    assert session.clock.control_dt == 0.01 and "Box2D" not in shown_status(session)


@needs_box2d
def test_switching_engine_keeps_the_runs_values_and_preset_but_not_the_gains(session: Session) -> None:
    frames = Frames(session)
    session.choose(preset="ramp up 5°")
    frames.run(FRAME)
    for name, value in (("v_d", 0.5), ("x0", 0.2), ("theta_d", 0.05), ("kp_hip", 30.0)):
        session.set_param(name, value)
    frames.run(FRAME)
    session.set_param("T_step", 0.45)  # moved in the same frame as the engine
    session.choose(engine="box2d")
    frames.run(FRAME)
    params = session.mirror.params
    moved = {"v_d": 0.5, "x0": 0.2, "theta_d": 0.05, "T_step": 0.45}
    kept = {name: params.get(name) for name in ("engine", "terrain", "slope_deg", *moved)}
    assert kept == {"engine": "box2d", "terrain": "slope", "slope_deg": 5.0, **moved}
    assert params.gains.kp_hip == BOX2D_SPEED_GAINS["kp_hip"]  # the gains go with the motor
    assert session.page.controls.preset.value == "ramp up 5°"
    session.choose(engine="pymunk")
    frames.run(FRAME)
    assert session.mirror.params == resolve({**PRESETS["ramp up 5°"], **moved})


@needs_box2d
def test_the_atlas_tab_shows_the_atlas_of_the_engine_the_tab_runs_on(session: Session) -> None:
    frames = Frames(session)
    frames.run(FRAME)
    assert (
        session.page.atlas.atlas.engine == "pymunk"
        and "pymunk with the thesis's values" in session.page.atlas.header.content
    )
    session.choose(engine="box2d")
    frames.run(FRAME)
    assert (
        session.page.atlas.atlas == atlas.read_shipped("box2d")
        and "Box2D's defaults" in session.page.atlas.header.content
    )
    session.choose(engine="pymunk")
    frames.run(FRAME)
    assert session.page.atlas.atlas == atlas.read_shipped()


@needs_box2d
def test_a_ghost_runs_on_its_owners_engine_at_its_tick(server: viser.ViserServer, session: Session) -> None:
    frames = Frames(session)
    session.choose(engine="box2d")
    frames.run(FRAME)
    ghost = Ghost(frames.loop.new_key(), session, server.scene, "regression", _Chart())  # type: ignore[arg-type]
    ghost.prepare(frames.now, 0.0)
    assert ghost.mirror.params.sim.engine == "box2d" and ghost.clock.control_dt == 0.02


class _Chart:
    """Stands in for the ghost's speed chart."""

    def clear(self) -> None: ...


def test_without_the_extra_box2d_is_refused_with_the_install_line(
    session: Session, monkeypatch: pytest.MonkeyPatch
) -> None:
    def missing(engine: str) -> type:
        if engine == "box2d":
            raise EngineMissingError(BOX2D_MISSING)
        return Simulation

    monkeypatch.setattr("app.page.choice.simulation_class", missing)
    frames = Frames(session)
    session.choose(preset="thesis-final")
    frames.run(FRAME)
    session.choose(engine="box2d")
    frames.run(0.5)
    assert session.mirror.params.sim.engine == "pymunk" and session.mirror.time == pytest.approx(0.5, abs=2 * FRAME)
    assert BOX2D_MISSING in shown_status(session) and session.page.controls.engine.value == "pymunk"
    assert session.page.controls.preset.value == "thesis-final"  # the run goes on, and the panel still names it
    session.load("feet-ankle-control", {"engine": "box2d", "v_d": 0.5, "kp_hip": 5.0})  # a Box2D link or setup
    frames.run(FRAME)
    assert session.mirror.params == resolve({"v_d": 0.5})  # the rest of it, on pymunk with the thesis's gains
    assert BOX2D_MISSING in shown_status(session)


@needs_box2d
def test_a_link_and_a_teachers_setup_carry_the_engine_with_its_defaults(session: Session) -> None:
    frames = Frames(session)
    session.choose(engine="box2d")
    frames.run(FRAME)
    variant, values = session.setup()
    scenario, notices = parse_scenario(scenario_query(Scenario(variant=variant, values=values)))
    assert not notices and scenario_params(scenario) == session.mirror.params
    linked, _ = parse_scenario("engine=box2d&v_d=0.5")
    assert scenario_params(linked) == resolve({"engine": "box2d", "v_d": 0.5})
    session.set_param("kp_hip", thesis_gains("feet-ankle-control")["kp_hip"])  # a thesis number, kept in a link
    frames.run(FRAME)
    variant, values = session.setup()
    scenario, _ = parse_scenario(scenario_query(Scenario(variant=variant, values=values)))
    assert scenario_params(scenario) == session.mirror.params and scenario_params(scenario).gains.kp_hip == 48.5
    assert next(iter(values)) == "engine"  # first, so the teacher's table names a switch of engine
    session.choose(engine="pymunk")
    frames.run(FRAME)
    session.load(variant, values)  # what a teacher's "send setup" does
    frames.run(FRAME)
    assert session.mirror.params == scenario_params(scenario)


@needs_box2d
def test_on_box2d_the_sliders_show_its_gains_exactly_in_its_motors_units(session: Session) -> None:
    frames = Frames(session)
    session.choose(engine="box2d")
    frames.run(FRAME)
    for name, value in BOX2D_SPEED_GAINS.items():
        handle = session.page.controls.inputs[name]
        assert handle.value == value and round(value / handle.step) * handle.step == pytest.approx(value)
        assert handle.precision >= len(f"{handle.step:.7f}".rstrip("0").split(".")[1])
    assert session.page.controls.inputs["kp_knee"].label == "K_p knee [(rad/s)/rad]"
    assert session.page.controls.inputs["kp_posture"].label == "K_p posture [1/s]"
    session.choose(engine="pymunk")
    frames.run(FRAME)
    assert session.page.controls.inputs["kp_knee"].label == "K_p knee [N m/rad]"
    assert session.page.controls.inputs["kd_hip"].step == slider_step(PARAM_SPECS["kd_hip"])
