"""Per-step analysis figures and what the report says about v_d."""

import pytest

from biped.analysis import LANDING_TITLE, RETURN_MAP_TITLE, SPEED_TITLE, analysis_figures, fixed_point
from biped.lipm import lipm_state
from biped.params import Params, with_overrides
from biped.report import html_report
from biped.walk import walk


@pytest.fixture(scope="module")
def run():
    params = Params()
    return params, walk(params, steps=25)


def test_three_figures_from_the_step_records(run) -> None:
    params, result = run
    figures = analysis_figures(result.telemetry.steps, params)
    titles = [f.layout.title.text for f in figures]
    assert titles[0].startswith(SPEED_TITLE) and "mean speed" in titles[0]
    assert titles[1:] == [RETURN_MAP_TITLE, LANDING_TITLE]
    assert len(figures[0].data[0].x) == 25
    assert figures[1].data[0].type == "contour"
    assert list(figures[2].data[1].y) == [s.p_act for s in result.telemetry.steps]


def test_fixed_point_is_a_periodic_lipm_touchdown() -> None:
    for strategy in ("thesis", "regression"):
        params = with_overrides(Params(), {"strategy": strategy})
        x, v = fixed_point(params)
        x_end, v_end = lipm_state(x, v, params.gait.T_step, params.Tc)
        assert (x_end, v_end) == pytest.approx((-x, v))
    assert fixed_point(with_overrides(Params(), {"strategy": "thesis"}))[1] == 0.6


def test_report_includes_the_analysis_and_says_what_v_d_means(run) -> None:
    params, result = run
    page = html_report(result.telemetry, params, result.summary)
    assert RETURN_MAP_TITLE in page and LANDING_TITLE in page
    assert "regression law aims v_d at the mean speed" in page
    thesis = with_overrides(params, {"strategy": "thesis"})
    assert "touchdown speed" in html_report(result.telemetry, thesis)
