"""Per-step analysis figures (plotly): speed against v_d, the touchdown return map, landing offsets.

`analysis_figures(steps, params)` is cheap enough to call once a step (the app's
analysis panel) and goes into the run report. All positions are of the hip, the
point the LIPM steers, relative to the new stance ankle at each touchdown.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import plotly.graph_objects as go

from .laws import law_for
from .lipm import orbital_energy, time_constant
from .params import Params
from .placement import thesis, touchdown_speed_for_mean
from .telemetry import StepRecord

SPEED_TITLE = "Speed per step against v_d"
RETURN_MAP_TITLE = "Touchdown return map with orbital-energy contours"
LANDING_TITLE = "Landing offset p per step: commanded vs actual"


def v_d_meaning(params: Params) -> str:
    """What v_d stands for under the run's strategy, in words for a caption."""
    if law_for(params.gait.strategy).v_d_is_touchdown:
        return f"the {params.gait.strategy} law aims v_d at the touchdown speed (the peak of a step)"
    return f"the {params.gait.strategy} law aims v_d at the mean speed of a step"


def speed_figure(steps: list[StepRecord], params: Params) -> go.Figure:
    """Mean CoM speed and hip touchdown speed of each step, with v_d."""
    index = [s.index for s in steps]
    fig = go.Figure()
    fig.add_scatter(x=index, y=[s.v_mean for s in steps], name="mean speed (CoM)", mode="lines+markers")
    fig.add_scatter(x=index, y=[s.v_touchdown for s in steps], name="touchdown speed (hip)", mode="lines")
    fig.add_scatter(x=index, y=[s.v_d for s in steps], name="v_d", line={"dash": "dash"})
    fig.update_layout(title=f"{SPEED_TITLE}: {v_d_meaning(params)}", xaxis_title="step", yaxis_title="speed (m/s)")
    return fig


def fixed_point(params: Params) -> tuple[float, float]:
    """The ideal LIPM's periodic touchdown state (x, xdot) the strategy aims at (hip from the new ankle)."""
    g = params.gait
    Tc = time_constant(g.h_c, params.robot.g)
    if law_for(g.strategy).v_d_is_touchdown:
        return -thesis(g.v_d, g.v_d, g.T_step, Tc), g.v_d
    return -g.v_d * g.T_step / 2.0, touchdown_speed_for_mean(g.v_d, g.T_step, Tc)


def hip_energy(x_hip: float, vx_hip: float, stance_x: float, params: Params) -> float:
    """Orbital energy E (J/kg) of the hip over the stance ankle at stance_x (`lipm.orbital_energy`)."""
    return orbital_energy(x_hip - stance_x, vx_hip, params.gait.h_c, params.robot.g)


def return_map_figure(steps: list[StepRecord], params: Params) -> go.Figure:
    """Each touchdown's (x, xdot) of the hip relative to the new stance ankle, over contours of E.

    E = xdot^2 / 2 - g x^2 / (2 h_c) (J/kg) is constant in an ideal stance, so the
    contours are the LIPM's stance trajectories; a periodic gait returns to one point.
    """
    g, h_c = params.robot.g, params.gait.h_c
    xs = np.array([-s.p_act for s in steps])
    vs = np.array([s.v_touchdown for s in steps])
    x_star, v_star = fixed_point(params)
    x_lo, x_hi = _span(np.append(xs, x_star), 0.05)
    v_lo, v_hi = _span(np.append(vs, v_star), 0.1)
    grid_x, grid_v = np.linspace(x_lo, x_hi, 60), np.linspace(v_lo, v_hi, 60)
    energy = [[orbital_energy(x, v, h_c, g) for x in grid_x] for v in grid_v]
    fig = go.Figure()
    fig.add_contour(
        x=grid_x,
        y=grid_v,
        z=energy,
        colorscale="Greys",
        opacity=0.5,
        contours={"showlabels": True},
        showscale=False,
        name="orbital energy E (J/kg)",
    )
    fig.add_scatter(
        x=xs,
        y=vs,
        mode="markers+lines",
        marker={"color": [s.index for s in steps], "colorscale": "Viridis", "size": 6, "showscale": False},
        line={"width": 0.5, "color": "rgba(0,0,0,0.3)"},
        text=[f"step {s.index}" for s in steps],
        name="touchdowns",
    )
    fig.add_scatter(
        x=[x_star], y=[v_star], mode="markers", marker={"symbol": "x", "size": 12, "color": "red"}, name="LIPM target"
    )
    fig.update_layout(
        title=RETURN_MAP_TITLE,
        xaxis_title="hip x from the new stance ankle at touchdown (m)",
        yaxis_title="hip speed at touchdown (m/s)",
    )
    return fig


def landing_figure(steps: list[StepRecord]) -> go.Figure:
    """Commanded p_cmd and actual p_act (swing ankle ahead of the hip at the exchange) per step."""
    index = [s.index for s in steps]
    fig = go.Figure()
    fig.add_scatter(x=index, y=[s.p_cmd for s in steps], name="commanded p", mode="lines+markers")
    fig.add_scatter(x=index, y=[s.p_act for s in steps], name="actual p", mode="lines+markers")
    fig.add_bar(x=index, y=[s.p_act - s.p_cmd for s in steps], name="actual - commanded", opacity=0.4)
    fig.update_layout(title=LANDING_TITLE, xaxis_title="step", yaxis_title="ankle ahead of hip (m)")
    return fig


def analysis_figures(steps: Iterable[StepRecord], params: Params) -> list[go.Figure]:
    """The three per-step figures, for the app's analysis panel and the report."""
    steps = list(steps)
    return [speed_figure(steps, params), return_map_figure(steps, params), landing_figure(steps)]


def _span(values: np.ndarray, pad: float) -> tuple[float, float]:
    lo, hi = (float(values.min()), float(values.max())) if values.size else (0.0, 0.0)
    return lo - pad, hi + pad
