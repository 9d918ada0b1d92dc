"""The stability atlas page: heatmaps of a sweep's rows, a slider over any axes beyond the first two."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import plotly.graph_objects as go
from plotly.subplots import make_subplots

from . import reach
from .params import PARAM_SPECS, Params, resolve
from .sweep import FROM_STEP, Axes, Row, grid_points

PANELS = (("steps", "Viridis", None), ("velocity_error_pct", "RdBu_r", (-30.0, 30.0)))
"""Each heatmap: the column shown, its colour scale and its fixed limits (None: 0 to the step budget)."""


def plane_axes(axes: Axes) -> tuple[tuple[str, list[Any]], tuple[str, list[Any]] | None, list[tuple[str, list[Any]]]]:
    """(x axis, y axis or None, the rest): x and y are the first two axes with more than one value."""
    varying = [(name, values) for name, values in axes if len(values) > 1] or list(axes[:1])
    return varying[0], (varying[1] if len(varying) > 1 else None), varying[2:]


class Cells:
    """A sweep's rows by grid point: `get(point, key)` reads one column of one walk, `impossible(point)`
    says why the robot cannot do a cell (`biped.reach`) with the values of `base` (default: the defaults)
    beyond the grid's."""

    def __init__(self, rows: Sequence[Row], axes: Axes, base: Params | None = None) -> None:
        self.names = [name for name, _ in axes]
        self.fixed = {name: values[0] for name, values in axes}  # fills in the axes a point leaves out
        self.rows = {tuple(row[name] for name in self.names): row for row in rows}
        self.base = base or Params()

    def impossible(self, point: dict[str, Any]) -> str | None:
        """Why the robot cannot walk the cell at `point` (`reach.limits`, joined), or None if it can."""
        values = {name: value for name, value in {**self.fixed, **point}.items() if name in PARAM_SPECS}
        return "; ".join(reach.limits(resolve(values, self.base))) or None

    def row(self, point: dict[str, Any]) -> Row | None:
        """The row at `point` (axes it leaves out at their first value), or None."""
        full = {**self.fixed, **point}
        return self.rows.get(tuple(full[name] for name in self.names))

    def get(self, point: dict[str, Any], key: str) -> float | None:
        """The `key` column of the row at `point` (None if missing, empty or not finite)."""
        row = self.row(point)
        value = None if row is None else row[key]
        return None if value is None or (isinstance(value, float) and not math.isfinite(value)) else value


def fmt(value: Any) -> str:
    """A grid value as an axis label."""
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def slice_label(point: dict[str, Any]) -> str:
    """`h_c=1.11, strategy=thesis`: the values of the axes beyond the heatmap's two."""
    return ", ".join(f"{name}={fmt(value)}" for name, value in point.items())


def atlas_figure(rows: list[Row], axes: Axes, steps: int, base: Params | None = None) -> go.Figure:
    """Heatmaps of steps walked and velocity error over the first two varying axes.

    A single varying axis gives line charts. Further varying axes (a third
    parameter, the law) get a slider: one pair of heatmaps per combination of their values.
    Cells the robot cannot do (`Cells.impossible`) are crossed, the reason in their hover.
    """
    (x_name, x_values), y_axis, rest = plane_axes(axes)
    slices = grid_points(rest) or [{}]
    cells = Cells(rows, axes, base)
    titles = (f"steps walked (of {steps})", f"velocity error from step {FROM_STEP} (%)")
    fig = make_subplots(rows=1, cols=2, subplot_titles=titles, horizontal_spacing=0.16)
    for number, fixed in enumerate(slices):
        crossed = [] if y_axis is None else _crossed(cells, fixed, x_name, x_values, *y_axis)
        for col, (key, scale, limits) in enumerate(PANELS, start=1):
            lo, hi = limits or (0, steps)
            if y_axis is None:
                z = [cells.get({**fixed, x_name: x}, key) for x in x_values]
                fig.add_scatter(x=x_values, y=z, mode="lines+markers", name=key, row=1, col=col)
            else:
                y_name, y_values = y_axis
                z = [[cells.get({**fixed, x_name: x, y_name: y}, key) for x in x_values] for y in y_values]
                fig.add_heatmap(
                    x=[fmt(v) for v in x_values],
                    y=[fmt(v) for v in y_values],
                    z=z,
                    colorscale=scale,
                    zmin=lo,
                    zmax=hi,
                    colorbar={"x": 0.43 + 0.57 * (col - 1)},
                    hovertemplate=f"{x_name}=%{{x}}<br>{y_name}=%{{y}}<br>{key}=%{{z}}<extra></extra>",
                    visible=number == 0,
                    name=slice_label(fixed),
                    row=1,
                    col=col,
                )
                fig.add_scatter(
                    x=[c[0] for c in crossed],
                    y=[c[1] for c in crossed],
                    customdata=[c[2] for c in crossed],
                    mode="markers",
                    marker={"symbol": "x-thin", "size": 18, "line": {"width": 2, "color": "white"}},
                    hovertemplate="impossible for the robot: %{customdata}<extra></extra>",
                    visible=number == 0,
                    name=f"impossible {slice_label(fixed)}",
                    row=1,
                    col=col,
                )
                fig.update_yaxes(title_text=y_name, row=1, col=col)
            fig.update_xaxes(title_text=x_name, row=1, col=col)
    if len(slices) > 1:
        per_slice = len(PANELS) * (1 if y_axis is None else 2)
        fig.update_layout(sliders=[_slider(slices, per_slice)], margin={"b": 140})
    title = f"Stability atlas: {len(rows)} walks of up to {steps} steps"
    if y_axis is not None:
        title += " (x: impossible for the robot, hover for why)"
    fig.update_layout(title=title, height=520, showlegend=False)
    return fig


def _crossed(
    cells: Cells, fixed: dict[str, Any], x_name: str, x_values: list[Any], y_name: str, y_values: list[Any]
) -> list[tuple[str, str, str]]:
    """(x label, y label, reason) of every cell of one slice that the robot cannot do (`Cells.impossible`)."""
    return [
        (fmt(x), fmt(y), reason)
        for y in y_values
        for x in x_values
        if (reason := cells.impossible({**fixed, x_name: x, y_name: y}))
    ]


def _slider(slices: list[dict[str, Any]], per_slice: int) -> dict[str, Any]:
    """A plotly slider showing one slice's traces at a time."""
    steps = []
    for number, fixed in enumerate(slices):
        visible = [n == number for n in range(len(slices)) for _ in range(per_slice)]
        steps.append({"label": slice_label(fixed), "method": "restyle", "args": [{"visible": visible}]})
    return {"active": 0, "currentvalue": {"prefix": "showing "}, "pad": {"t": 60}, "steps": steps}


def atlas_html(rows: list[Row], axes: Axes, steps: int, base: Params | None = None) -> str:
    """A self-contained HTML page with the atlas figure (plotly.js inlined); `base`: the sweep's own values."""
    return atlas_figure(rows, axes, steps, base).to_html(full_html=True, include_plotlyjs=True, div_id="atlas")
