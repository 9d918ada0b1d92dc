"""Stability atlas: a grid of headless walks on all cores, as CSV and a plotly heatmap page.

Each grid point is one `walk` of the default parameters with the point's values
overridden; the same grid gives the same results bit for bit, in grid order,
whatever the number of worker processes.
"""

from __future__ import annotations

import csv
import io
import itertools
import math
import multiprocessing
import os
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any, TextIO, TypeVar

import plotly.graph_objects as go
from plotly.subplots import make_subplots

from .engines import simulation_class
from .params import PARAM_SPECS, ParamError, Params, parse_value, with_overrides
from .telemetry import mean_velocity_from
from .walk import walk

FROM_STEP = 20  # tracking is judged on the mean velocity from this step on
RESULT_FIELDS = ("steps", "fell", "fall_reason", "mean_velocity_mps", "velocity_error_pct", "touchdown_speed_mps")

T = TypeVar("T")
R = TypeVar("R")


def parallel_map(
    fn: Callable[[T], R], items: Sequence[T], jobs: int | None = None, progress: TextIO | None = None
) -> list[R]:
    """[fn(item) for item in items] on `jobs` worker processes (default: every core), in order.

    With `progress`, draws a one-line progress bar there as results come in.
    """
    jobs = max(1, min(jobs or os.cpu_count() or 1, len(items)))
    bar = _Progress(len(items), progress)
    if jobs == 1:
        results = []
        for item in items:
            results.append(fn(item))
            bar.advance()
        return results
    with multiprocessing.Pool(jobs) as pool:
        indexed = []
        for pair in pool.imap_unordered(_Indexed(fn), enumerate(items)):
            indexed.append(pair)
            bar.advance()
    return [result for _, result in sorted(indexed, key=lambda pair: pair[0])]


@dataclass(frozen=True)
class _Indexed:
    """fn lifted to (index, item) -> (index, fn(item)), picklable for a process pool."""

    fn: Callable[[Any], Any]

    def __call__(self, pair: tuple[int, Any]) -> tuple[int, Any]:
        return pair[0], self.fn(pair[1])


class _Progress:
    """A text progress bar, `[#####-----] 5/10 walks`: redrawn in place on a terminal, else every tenth."""

    def __init__(self, total: int, out: TextIO | None, width: int = 30) -> None:
        self.total, self.out, self.width, self.done = total, out, width, 0
        self.tty = out is not None and out.isatty()
        self._draw()

    def advance(self) -> None:
        self.done += 1
        if self.tty or self.done == self.total or (10 * self.done) // self.total > (10 * (self.done - 1)) // self.total:
            self._draw()
        if self.out is not None and self.done == self.total:
            self.out.write("\n")
            self.out.flush()

    def _draw(self) -> None:
        if self.out is None:
            return
        filled = self.width * self.done // max(self.total, 1)
        bar = f"[{'#' * filled}{'-' * (self.width - filled)}] {self.done}/{self.total} walks"
        self.out.write(f"\r{bar}" if self.tty else f"{bar}\n" if self.done < self.total else bar)
        self.out.flush()


def parse_axis(text: str) -> tuple[str, list[Any]]:
    """NAME=START:STOP:COUNT (evenly spaced), NAME=A,B,C (a list) or NAME=VALUE; values checked.

    Raises ParamError naming the valid names, choices or range.
    """
    name, sep, spec = text.partition("=")
    name = name.strip()
    if not sep or not name:
        raise ParamError(f"expected NAME=START:STOP:COUNT, NAME=A,B,... or NAME=VALUE, got {text!r}")
    if name not in PARAM_SPECS:
        parse_value(name, 0)  # raises, naming the valid parameters
    parts = spec.split(":")
    if len(parts) == 3:
        values = _linspace(name, *parts)
    elif len(parts) == 1:
        values = [v.strip() for v in spec.split(",")]
    else:
        raise ParamError(f"{name}: expected START:STOP:COUNT, got {spec!r}")
    return name, [parse_value(name, v) for v in values]


def _linspace(name: str, start: str, stop: str, count: str) -> list[float]:
    try:
        lo, hi, n = float(start), float(stop), int(count)
    except ValueError:
        raise ParamError(f"{name}: START and STOP must be numbers and COUNT a whole number >= 1") from None
    if n < 1:
        raise ParamError(f"{name}: COUNT must be a whole number >= 1, got {count!r}")
    return [lo] if n == 1 else [round(lo + (hi - lo) * i / (n - 1), 12) for i in range(n)]


def grid_points(axes: Sequence[tuple[str, list[Any]]]) -> list[dict[str, Any]]:
    """Every combination of the axes' values, the last axis varying fastest."""
    names = [name for name, _ in axes]
    return [dict(zip(names, values)) for values in itertools.product(*(values for _, values in axes))]


@dataclass(frozen=True)
class WalkTask:
    """One headless walk: overrides on a base, a step budget and a seed."""

    base: Params
    overrides: tuple[tuple[str, Any], ...]
    steps: int
    seed: int = 0


def run_walk(task: WalkTask) -> dict[str, Any]:
    """Walk `task.steps` steps (or until a fall) and report steps, fall and tracking from FROM_STEP on.

    A time limit of 1.5 times the planned duration guards against a gait that stalls.
    """
    params = with_overrides(task.base, dict(task.overrides))
    seconds = 1.5 * task.steps * params.gait.T_step + 5.0
    result = walk(params, seed=task.seed, steps=task.steps, seconds=seconds)
    steps, ticks = list(result.telemetry.steps), list(result.telemetry.ticks)
    v_mean = mean_velocity_from(steps, ticks, FROM_STEP)
    v_d = params.gait.v_d
    error = None if v_mean is None or v_d == 0 else 100.0 * (v_mean - v_d) / abs(v_d)
    late = [s.v_touchdown for s in steps if s.index > FROM_STEP]
    summary = result.summary
    return {
        **dict(task.overrides),
        "steps": summary["steps"],
        "fell": summary["fell"],
        "fall_reason": summary["fall_reason"],
        "mean_velocity_mps": v_mean,
        "velocity_error_pct": error,
        "touchdown_speed_mps": sum(late) / len(late) if late else None,
    }


def sweep(
    base: Params,
    axes: Sequence[tuple[str, list[Any]]],
    steps: int,
    jobs: int | None = None,
    progress: TextIO | None = None,
) -> list[dict[str, Any]]:
    """One result row per grid point (parameter values, then RESULT_FIELDS), in grid order."""
    tasks = [WalkTask(base, tuple(point.items()), steps) for point in grid_points(axes)]
    for engine in {with_overrides(base, dict(task.overrides)).sim.engine for task in tasks}:
        simulation_class(engine)  # bad combinations and missing engines fail here, before any worker starts
    return parallel_map(run_walk, tasks, jobs, progress)


def rows_csv(rows: Iterable[dict[str, Any]]) -> str:
    """CSV text of result rows, one column per key of the first row."""
    rows = list(rows)
    out = io.StringIO()
    if rows:
        writer = csv.DictWriter(out, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return out.getvalue()


def atlas_figure(rows: list[dict[str, Any]], axes: Sequence[tuple[str, list[Any]]], steps: int) -> go.Figure:
    """Heatmaps of steps walked and velocity error over the first two varying axes.

    A single varying axis gives line charts; further varying axes give one row of
    heatmaps per combination of their values.
    """
    varying = [(name, values) for name, values in axes if len(values) > 1] or list(axes[:1])
    x_name, x_values = varying[0]
    y_name, y_values = varying[1] if len(varying) > 1 else ("", [None])
    rest = varying[2:]
    panels = grid_points(rest) or [{}]
    titles = []
    for panel in panels:
        label = ", ".join(f"{k}={_fmt(v)}" for k, v in panel.items())
        titles += [f"steps walked (of {steps}) {label}".strip(), f"velocity error from step {FROM_STEP} (%) {label}"]
    fig = make_subplots(rows=len(panels), cols=2, subplot_titles=titles, horizontal_spacing=0.16)
    for r, panel in enumerate(panels, start=1):
        mine = [row for row in rows if all(row[k] == v for k, v in panel.items())]
        for c, (key, scale, limits) in enumerate(
            (("steps", "Viridis", (0, steps)), ("velocity_error_pct", "RdBu_r", (-30, 30))), start=1
        ):
            z = [[_value(mine, x_name, x, y_name, y, key) for x in x_values] for y in y_values]
            if y_name:
                fig.add_heatmap(
                    x=[_fmt(v) for v in x_values],
                    y=[_fmt(v) for v in y_values],
                    z=z,
                    colorscale=scale,
                    zmin=limits[0],
                    zmax=limits[1],
                    colorbar={"len": 1.0 / len(panels), "y": 1 - (r - 0.5) / len(panels), "x": 0.43 + 0.57 * (c - 1)},
                    hovertemplate=f"{x_name}=%{{x}}<br>{y_name}=%{{y}}<br>{key}=%{{z}}<extra></extra>",
                    row=r,
                    col=c,
                )
                fig.update_yaxes(title_text=y_name, row=r, col=c)
            else:
                fig.add_scatter(x=x_values, y=z[0], mode="lines+markers", name=key, row=r, col=c)
            fig.update_xaxes(title_text=x_name, row=r, col=c)
    fig.update_layout(
        title=f"Stability atlas: {len(rows)} walks of up to {steps} steps", height=420 * len(panels), showlegend=False
    )
    return fig


def _value(rows: list[dict[str, Any]], x_name: str, x: Any, y_name: str, y: Any, key: str) -> float | None:
    for row in rows:
        if row[x_name] == x and (not y_name or row[y_name] == y):
            value = row[key]
            return None if value is None or (isinstance(value, float) and not math.isfinite(value)) else value
    return None


def _fmt(value: Any) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def atlas_html(rows: list[dict[str, Any]], axes: Sequence[tuple[str, list[Any]]], steps: int) -> str:
    """A self-contained HTML page with the atlas figure (plotly.js inlined)."""
    return atlas_figure(rows, axes, steps).to_html(full_html=True, include_plotlyjs=True)
