"""Stability atlas: a grid of headless walks, locally or on a Dask cluster, as a long CSV table.

Each grid point is one `walk` of the base parameters with the point's values
overridden (`params.resolve`: a swept robot version, engine or motor brings its
own defaults, as on the command line); the same grid gives the same results bit for bit, in grid order,
whatever the number of worker processes or machines. The CSV has one row per
walk: every swept value, then RESULT_FIELDS. A walk that raised keeps its row,
with the message in `error`; a resumed sweep redoes such rows.
"""

from __future__ import annotations

import csv
import io
import itertools
import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any, TextIO

from .engines import simulation_class
from .parallel import parallel_map
from .params import PARAM_SPECS, ParamError, Params, parse_value, resolve
from .telemetry import tracking
from .walk import walk

FROM_STEP = 20  # tracking is judged on the mean velocity from this step on
MAX_WALKS = 100_000  # the most walks one sweep runs
RESULT_FIELDS = (
    "steps",
    "fell",
    "fall_reason",
    "mean_velocity_mps",
    "velocity_error_pct",
    "touchdown_speed_mps",
    "error",
)
Axes = Sequence[tuple[str, list[Any]]]
Row = dict[str, Any]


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
    choices = PARAM_SPECS[name].choices
    if len(parts) == 3 and choices is None:
        values = _linspace(name, *parts)
    elif len(parts) == 1:
        values = [v.strip() for v in spec.split(",")]
    elif choices is not None:
        raise ParamError(f"{name} is a choice: list its values, {name}=A,B,... of {', '.join(choices)}")
    else:
        raise ParamError(f"{name}: expected START:STOP:COUNT, got {spec!r}")
    checked = [parse_value(name, v) for v in values]
    if len(set(checked)) < len(checked):
        raise ParamError(f"{name}: each value may appear once on an axis; got {spec!r}")
    return name, checked


def _linspace(name: str, start: str, stop: str, count: str) -> list[float]:
    try:
        lo, hi, n = float(start), float(stop), int(count)
    except ValueError:
        raise ParamError(f"{name}: START and STOP must be numbers and COUNT a whole number >= 1") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ParamError(f"{name}: START and STOP must be finite numbers, got {start!r} and {stop!r}")
    if not 1 <= n <= MAX_WALKS:
        raise ParamError(f"{name}: COUNT must be a whole number from 1 to {MAX_WALKS}, got {count!r}")
    return [lo] if n == 1 else [round(lo + (hi - lo) * i / (n - 1), 12) for i in range(n)]


def check_grid_size(axes: Sequence[tuple[str, list[Any]]]) -> None:
    """ParamError if the axes make more than MAX_WALKS walks."""
    total = math.prod(len(values) for _, values in axes)
    if total > MAX_WALKS:
        raise ParamError(f"the grid has {total} walks; a sweep walks at most {MAX_WALKS}")


def grid_points(axes: Sequence[tuple[str, list[Any]]]) -> list[dict[str, Any]]:
    """Every combination of the axes' values, the last axis varying fastest."""
    names = [name for name, _ in axes]
    return [dict(zip(names, values)) for values in itertools.product(*(values for _, values in axes))]


@dataclass(frozen=True)
class WalkTask:
    """One headless walk: overrides on a base (`params.resolve`), a step budget and a seed."""

    base: Params
    overrides: tuple[tuple[str, Any], ...]
    steps: int
    seed: int = 0


def run_walk(task: WalkTask) -> Row:
    """Walk `task.steps` steps (or until a fall) and report steps, fall and tracking from FROM_STEP on.

    A time limit of 1.5 times the planned duration and 5 s guards against a gait that stalls.
    """
    params = resolve(dict(task.overrides), task.base)
    seconds = 1.5 * task.steps * params.gait.T_step + 5.0
    result = walk(params, seed=task.seed, steps=task.steps, seconds=seconds)
    steps, ticks = list(result.telemetry.steps), list(result.telemetry.ticks)
    v_mean, error, touchdown = tracking(steps, ticks, params.gait.v_d, FROM_STEP)
    summary = result.summary
    return {
        **dict(task.overrides),
        "steps": summary["steps"],
        "fell": summary["fell"],
        "fall_reason": summary["fall_reason"],
        "mean_velocity_mps": v_mean,
        "velocity_error_pct": error,
        "touchdown_speed_mps": touchdown,
        "error": None,
    }


def error_row(task: WalkTask, message: str) -> Row:
    """The row of a walk that raised: its parameters, no results, and the message."""
    return {**dict(task.overrides), **dict.fromkeys(RESULT_FIELDS), "error": message}


def run_walks(
    tasks: Sequence[WalkTask],
    jobs: int | None = None,
    progress: TextIO | None = None,
    scheduler: str | None = None,
    on_row: Callable[[Row], None] | None = None,
) -> list[Row]:
    """`run_walk` of every task, in order, locally or on the Dask `scheduler`; a raised walk gives its error row."""
    report = None if on_row is None else lambda _, row: on_row(row)
    return parallel_map(run_walk, tasks, jobs, progress, scheduler, error_row, report)


def sweep(
    base: Params,
    axes: Axes,
    steps: int,
    jobs: int | None = None,
    progress: TextIO | None = None,
    scheduler: str | None = None,
    done: Iterable[Row] = (),
    on_row: Callable[[Row], None] | None = None,
) -> list[Row]:
    """One row per grid point (parameter values, then RESULT_FIELDS), in grid order.

    Points with an error-free row in `done` (a resumed sweep) are not walked again.
    """
    names = [name for name, _ in axes]
    kept = {_key(row, names): row for row in done if row["error"] is None}
    tasks = [WalkTask(base, tuple(point.items()), steps) for point in grid_points(axes)]
    engines = {resolve(dict(task.overrides), base).sim.engine for task in tasks}  # bad values fail here
    for engine in engines:
        simulation_class(engine)  # and missing engines, before any worker starts
    todo = [task for task in tasks if _key(dict(task.overrides), names) not in kept]
    walked = iter(run_walks(todo, jobs, progress, scheduler, on_row))
    return [kept.get(_key(dict(task.overrides), names)) or next(walked) for task in tasks]


def _key(row: Row, names: Sequence[str]) -> tuple[Any, ...]:
    return tuple(row[name] for name in names)


def csv_fields(axes: Axes) -> list[str]:
    """The long table's columns: every swept parameter, then RESULT_FIELDS."""
    return [name for name, _ in axes] + list(RESULT_FIELDS)


def _flag(text: str) -> bool:
    if text not in ("True", "False"):
        raise ValueError(text)
    return text == "True"


_READERS: dict[str, Callable[[str], Any]] = {
    "steps": int,
    "fell": _flag,
    "fall_reason": str,
    "mean_velocity_mps": float,
    "velocity_error_pct": float,
    "touchdown_speed_mps": float,
    "error": str,
}


def read_rows(text: str, axes: Axes, source: str = "the CSV") -> list[Row]:
    """Rows of a sweep's CSV (`rows_csv`), typed as `run_walk` made them; ParamError if it is not this sweep's."""
    reader = csv.DictReader(io.StringIO(text))
    fields = csv_fields(axes)
    if reader.fieldnames != fields:
        found = ", ".join(reader.fieldnames or ()) or "nothing"
        raise ParamError(f"{source} has the columns {found}; this sweep writes {', '.join(fields)}")
    rows = []
    for line, raw in enumerate(reader, start=2):
        if None in raw:
            raise ParamError(f"{source} line {line} has more cells than its columns; this sweep writes {len(fields)}")
        if None in raw.values():
            continue  # a line cut short, as an interrupted append leaves it: that walk runs again
        try:
            row = {name: parse_value(name, raw[name]) for name, _ in axes}
            row.update({k: None if raw[k] == "" else _READERS[k](raw[k]) for k in RESULT_FIELDS})
        except (ParamError, ValueError) as error:
            raise ParamError(f"{source} line {line}: {error}") from None
        rows.append(row)
    return rows
