"""The envelope's page: a chart per section and the summary table, self-contained (`envelope_html`)."""

from __future__ import annotations

import html
from collections.abc import Callable
from typing import Any

import plotly.graph_objects as go
from plotly.offline import get_plotlyjs
from plotly.subplots import make_subplots

from ..sweep import Row
from .grids import STATUSES
from .sections import row_labels

COLOURS = {
    "pass": "#2ca02c",
    "slow-or-fast": "#ff7f0e",
    "stalled": "#bcbd22",
    "fall": "#d62728",
    "error": "#7f7f7f",
    "impossible": "#d9d9d9",
    "skipped": "#aec7e8",
}


def _hover(row: Row) -> str:
    parts = [f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in row_labels(row).items()]
    parts.append(f"status: {row['status']}")
    if row["steps"] is not None:
        parts.append(f"steps: {row['steps']}")
    if row["velocity_error_pct"] is not None:
        parts.append(f"velocity error: {row['velocity_error_pct']:+.2f} %")
    if row["reason"]:
        parts.append(html.escape(row["reason"]))
    return "<br>".join(parts)


def _fmt(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def atlas_figure(section: dict[str, Any]) -> go.Figure:
    """A status map per h_c: T_step across, v_d up, each cell coloured by its status."""
    grid = section["grid"]
    cells = {(row["v_d"], row["T_step"], row["h_c"]): row for row in section["rows"]}
    codes = {status: i for i, status in enumerate(STATUSES)}
    n = len(STATUSES)
    scale = [[edge, COLOURS[s]] for i, s in enumerate(STATUSES) for edge in (i / n, (i + 1) / n)]
    fig = make_subplots(rows=1, cols=len(grid["h_c"]), subplot_titles=[f"h_c = {h:g} m" for h in grid["h_c"]])
    for col, h_c in enumerate(grid["h_c"], start=1):
        rows = [[cells.get((v, t, h_c)) for t in grid["T_step"]] for v in grid["v_d"]]
        fig.add_heatmap(
            x=[_fmt(t) for t in grid["T_step"]],
            y=[_fmt(v) for v in grid["v_d"]],
            z=[[None if r is None else codes[r["status"]] for r in line] for line in rows],
            text=[["" if r is None else _hover(r) for r in line] for line in rows],
            hovertemplate="%{text}<extra></extra>",
            colorscale=scale,
            zmin=-0.5,
            zmax=n - 0.5,
            showscale=col == 1,
            colorbar={"tickvals": list(range(n)), "ticktext": list(STATUSES)},
            xgap=2,
            ygap=2,
            row=1,
            col=col,
        )
        fig.update_xaxes(title_text="T_step (s)", row=1, col=col)
    fig.update_yaxes(title_text="v_d (m/s)", row=1, col=1)
    return fig.update_layout(height=420)


def rough_figure(section: dict[str, Any]) -> go.Figure:
    """Steps walked on each profile seed, a bar group per seed, one colour per amplitude."""
    fig = go.Figure()
    for amp in section["amplitudes"]:
        mine = [row for row in section["rows"] if row["rough_amp"] == amp["rough_amp"]]
        fig.add_bar(
            x=[row["rough_seed"] for row in mine],
            y=[row["steps"] for row in mine],
            name=f"{100 * amp['rough_amp']:g} cm",
            hovertext=[_hover(row) for row in mine],
            hoverinfo="text",
        )
    fig.add_hline(y=section["steps"], line_dash="dot", annotation_text="budget")
    return fig.update_layout(
        barmode="group", xaxis_title="profile seed", xaxis_type="category", yaxis_title="steps walked", height=380
    )


def stairs_figure(section: dict[str, Any]) -> go.Figure:
    """Steps walked at each stair rise (up) and run (across)."""
    cells = {(row["stair_rise"], row["stair_run"]): row for row in section["rows"]}
    rows = [[cells.get((rise, run)) for run in section["runs"]] for rise in section["rises"]]
    fig = go.Figure(
        go.Heatmap(
            x=[_fmt(run) for run in section["runs"]],
            y=[_fmt(rise) for rise in section["rises"]],
            z=[[None if r is None else r["steps"] for r in line] for line in rows],
            text=[["" if r is None else _hover(r) for r in line] for line in rows],
            hovertemplate="%{text}<extra></extra>",
            colorscale="Viridis",
            zmin=0,
            zmax=section["steps"],
            colorbar={"title": {"text": "steps"}},
            xgap=2,
            ygap=2,
        )
    )
    return fig.update_layout(xaxis_title="stair_run (m)", yaxis_title="stair_rise (m)", height=420)


def _error_figure(section: dict[str, Any], x_key: str, x_title: str, band: float) -> go.Figure:
    """Velocity error of each row against its band, each bar coloured by its status."""
    rows = section["rows"]
    fig = go.Figure(
        go.Bar(
            x=[_fmt(row[x_key]) for row in rows],
            y=[row["velocity_error_pct"] for row in rows],
            marker_color=[COLOURS[row["status"]] for row in rows],
            hovertext=[_hover(row) for row in rows],
            hoverinfo="text",
        )
    )
    for y in (-band, band):
        fig.add_hline(y=y, line_dash="dot")
    return fig.update_layout(xaxis_title=x_title, yaxis_title="velocity error (%)", height=360)


def pushes_figure(section: dict[str, Any]) -> go.Figure:
    """The largest |dv| survived each way against the target."""
    ways = ("forward", "backward")
    fig = go.Figure(
        go.Bar(
            x=list(ways),
            y=[abs(section[w]["dv_mps"]) for w in ways],
            marker_color=[COLOURS["pass" if section[w]["pass"] else "fall"] for w in ways],
        )
    )
    fig.add_hline(y=section["target_dv_mps"], line_dash="dot", annotation_text="target")
    return fig.update_layout(yaxis_title="largest |dv| survived (m/s)", height=340)


def versions_figure(section: dict[str, Any]) -> go.Figure:
    """Steps walked by each robot version, one bar per engine."""
    fig = go.Figure()
    for engine in dict.fromkeys(row["engine"] for row in section["rows"]):
        mine = [row for row in section["rows"] if row["engine"] == engine]
        fig.add_bar(
            x=[row["variant"] for row in mine],
            y=[row["steps"] for row in mine],
            name=engine,
            hovertext=[_hover(row) for row in mine],
            hoverinfo="text",
        )
    fig.add_hline(y=section["steps"], line_dash="dot", annotation_text="budget")
    return fig.update_layout(barmode="group", yaxis_title="steps walked", height=360)


def real_time_figure(section: dict[str, Any]) -> go.Figure:
    """The full stack's speed over physics alone, against the target."""
    ratio = section["full_over_physics_ratio"]
    fig = go.Figure(
        go.Bar(x=["full / physics"], y=[ratio], marker_color=COLOURS["pass" if section["pass"] else "fall"])
    )
    fig.add_hline(y=section["target_full_over_physics_ratio"], line_dash="dot", annotation_text="target")
    return fig.update_layout(yaxis_title="speed ratio", height=320, width=420)


FIGURES: dict[str, Callable[[dict[str, Any]], go.Figure]] = {
    "atlas": atlas_figure,
    "rough": rough_figure,
    "stairs": stairs_figure,
    "slopes": lambda s: _error_figure(s, "slope_deg", "slope (deg, uphill positive)", s["target_velocity_error_pct"]),
    "pushes": pushes_figure,
    "versions": versions_figure,
    "track": lambda s: _error_figure(s, "v_d", "v_d (m/s)", s["target_velocity_error_pct"]),
    "real_time": real_time_figure,
}


def envelope_html(result: dict[str, Any]) -> str:
    """A self-contained HTML page of an `envelope` result: the summary table, then a chart per section
    (plotly.js inlined, from plotly's own bundle)."""
    summary = result["summary"]
    rows = "".join(
        f"<tr><td>{name}</td><td class={'pass' if s['pass'] else 'fail'}>{'PASS' if s['pass'] else 'FAIL'}</td>"
        f"<td>{html.escape(s['result'])}</td><td>{html.escape(s['target'])}</td></tr>"
        for name, s in summary["sections"].items()
    )
    base = summary["base"]
    changed = ", ".join(f"{k}={v}" for k, v in base["changed"].items()) or "none"
    parts = [
        "<!DOCTYPE html><html><head><meta charset='utf-8'><title>Walking envelope</title>",
        f"<script type='text/javascript'>{get_plotlyjs()}</script>",
        "<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}"
        "td,th{border:1px solid #ccc;padding:4px 8px;text-align:left}.pass{color:#2ca02c}.fail{color:#d62728}"
        "</style></head><body>",
        "<h1>Walking envelope</h1>",
        f"<p>{html.escape(base['robot'])} on {html.escape(base['engine'])}, law {html.escape(base['strategy'])};"
        f" changed parameters: {html.escape(changed)}; grids: {html.escape(summary['grids']['name'])};"
        f" {'every section passes' if summary['pass'] else 'not every section passes'};"
        f" {summary['wall_s']:.0f} s wall.</p>",
        f"<table><tr><th>section</th><th></th><th>result</th><th>target</th></tr>{rows}</table>",
    ]
    for name, section in result.items():
        if name in FIGURES:
            figure = FIGURES[name](section).update_layout(margin={"t": 40})
            parts.append(f"<h2>{name}</h2><p>{html.escape(section['result'])}</p>")
            parts.append(figure.to_html(full_html=False, include_plotlyjs=False, div_id=f"envelope-{name}"))
    parts.append("</body></html>")
    return "\n".join(parts)
