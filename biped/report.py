"""The thesis's figures for one run as a self-contained plotly HTML page."""

from __future__ import annotations

import html
from typing import Any

import plotly.graph_objects as go

from .analysis import analysis_figures, v_d_meaning
from .params import Params
from .robot import JOINTS
from .telemetry import Telemetry
from .walk import WALL_CLOCK_FIELDS

VELOCITY_TITLE = "Forward CoM velocity: desired vs actual"


def velocity_figure(telemetry: Telemetry) -> go.Figure:
    """Desired (v_d and the LIPM reference) against actual forward CoM velocity over time."""
    ticks = list(telemetry.ticks)
    t = [k.t for k in ticks]
    fig = go.Figure()
    fig.add_scatter(x=t, y=[k.vx_com for k in ticks], name="actual CoM velocity", line={"width": 1.5})
    fig.add_scatter(x=t, y=[k.v_ref for k in ticks], name="LIPM reference (hip)", line={"dash": "dot"})
    fig.add_scatter(x=t, y=[k.v_d for k in ticks], name="desired v_d", line={"dash": "dash"})
    fig.update_layout(title=VELOCITY_TITLE, xaxis_title="time (s)", yaxis_title="velocity (m/s)")
    return fig


def joint_figure(telemetry: Telemetry, leg: str = "left") -> go.Figure:
    """Desired against actual hip and knee angles of one leg."""
    ticks = list(telemetry.ticks)
    t = [k.t for k in ticks]
    fig = go.Figure()
    for joint in ("hip", "knee"):
        i = JOINTS.index(f"{leg}_{joint}")
        fig.add_scatter(x=t, y=[k.q[i] for k in ticks], name=f"{joint} actual")
        fig.add_scatter(x=t, y=[k.q_des[i] for k in ticks], name=f"{joint} desired", line={"dash": "dash"})
    fig.update_layout(
        title=f"{leg.capitalize()} hip and knee: desired vs actual", xaxis_title="time (s)", yaxis_title="angle (rad)"
    )
    return fig


def torso_figure(telemetry: Telemetry, theta_d: float) -> go.Figure:
    """Torso forward lean over time against theta_d."""
    ticks = list(telemetry.ticks)
    t = [k.t for k in ticks]
    fig = go.Figure()
    fig.add_scatter(x=t, y=[k.torso_pitch for k in ticks], name="torso lean theta")
    fig.add_scatter(x=t, y=[theta_d] * len(t), name="theta_d", line={"dash": "dash"})
    fig.update_layout(title="Torso angle", xaxis_title="time (s)", yaxis_title="forward lean (rad)")
    return fig


def html_report(
    telemetry: Telemetry, params: Params, summary: dict[str, Any] | None = None, extra: list[go.Figure] = ()
) -> str:
    """One HTML page, plotly.js inlined: the run's figures, the per-step analysis, `extra`, the run's figures
    and its parameters; the same run gives the same page, byte for byte (no wall-clock time in it)."""
    figures = [velocity_figure(telemetry), joint_figure(telemetry), torso_figure(telemetry, params.posture.theta_d)]
    figures += analysis_figures(telemetry.steps, params) + list(extra)
    divs = [
        fig.to_html(full_html=False, include_plotlyjs=(i == 0), div_id=f"figure-{i}") for i, fig in enumerate(figures)
    ]
    run = [(k, v) for k, v in (summary or {}).items() if k not in (*WALL_CLOCK_FIELDS, "params")]
    rows = "".join(
        f"<tr><td>{html.escape(str(k))}</td><td>{html.escape(str(v))}</td></tr>"
        for k, v in run + list(params.flat().items())
    )
    return (
        "<!DOCTYPE html><html><head><meta charset='utf-8'><title>Biped Lab run report</title></head>"
        "<body style='font-family:sans-serif;max-width:1100px;margin:auto'>"
        "<h1>Biped Lab run report</h1>"
        f"<p>Foot placement: {html.escape(params.gait.strategy)}; {html.escape(v_d_meaning(params))}. "
        "The thesis's law treats v_d as the speed at touchdown (the peak of each step), so its mean speed "
        "sits below v_d even in the ideal LIPM; every other law treats v_d as the mean speed.</p>"
        + "".join(divs)
        + f"<h2>Run and parameters</h2><table>{rows}</table></body></html>"
    )
