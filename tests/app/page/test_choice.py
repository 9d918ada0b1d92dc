"""A switch on the panel keeps and brings what a link to the same setup would (app.page.choice)."""

from concurrent.futures import ThreadPoolExecutor

import pytest
import viser
from helpers import FRAME, Frames, needs_box2d, page_session

from app.page.choice import changed
from app.page.folders import PARAMS
from biped.params import STRATEGIES, VARIANTS, ParamError, resolve, with_overrides


def _panel(base):
    return {name: base.get(name) for name in PARAMS}


@pytest.mark.parametrize("engine", ["pymunk", pytest.param("box2d", marks=needs_box2d)])
@pytest.mark.parametrize("variant", VARIANTS)
def test_a_new_law_on_the_panel_runs_what_a_link_to_it_runs(variant: str, engine: str) -> None:
    base = resolve({"variant": variant, "engine": engine})
    for law in STRATEGIES:
        to_law = changed(base, _panel(base), {"strategy": law})
        assert with_overrides(base, to_law) == resolve({"variant": variant, "engine": engine, "strategy": law})
        back = changed(base, to_law, {"strategy": base.gait.strategy})
        assert with_overrides(base, back) == base  # and back again: the first law's gains return


def test_point_feet_under_the_thesis_law_bring_their_own_tuned_gains() -> None:
    base = resolve({"variant": "point-feet"})
    to_thesis = changed(base, _panel(base), {"strategy": "thesis"})
    assert to_thesis["kp_hip"] != base.gains.kp_hip
    assert to_thesis["kp_hip"] == resolve({"variant": "point-feet", "strategy": "thesis"}).gains.kp_hip


def test_a_gain_moved_with_the_law_in_the_same_frame_is_kept_and_other_changes_bring_nothing() -> None:
    base = resolve({"variant": "point-feet"})
    both = changed(base, _panel(base), {"strategy": "thesis", "kp_hip": 12.0})
    assert both["kp_hip"] == 12.0 and both["strategy"] == "thesis"
    assert changed(base, _panel(base), {"v_d": 0.8}) == {**_panel(base), "v_d": 0.8}


def test_a_law_no_dropdown_offers_is_refused() -> None:
    base = resolve({})
    with pytest.raises(ParamError):
        changed(base, _panel(base), {"strategy": "no such law"})


def test_the_foot_placement_switch_brings_the_laws_gains_onto_the_panel(server: viser.ViserServer) -> None:
    with ThreadPoolExecutor(max_workers=1) as files:
        session = page_session(server, files)
        frames = Frames(session)
        session.choose(variant="point-feet")
        frames.run(FRAME)
        session.set_param("strategy", "thesis")
        frames.run(FRAME)
        wanted = resolve({"variant": "point-feet", "strategy": "thesis"})
        assert session.mirror.params == wanted
        assert session.page.controls.inputs["kp_hip"].value == wanted.gains.kp_hip
