"""What each `biped` subcommand does with its parsed arguments (`COMMANDS`), and the one-line exit on bad input."""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
from collections.abc import Callable
from typing import Any, NoReturn, TextIO, TypeVar

from ..atlas import atlas_html
from ..bench import bench
from ..engines import EngineMissingError, simulation_class
from ..envelope import QUICK, Grids, envelope, envelope_html, text_table
from ..files import write_atomic
from ..parallel import ClusterError, TaskError
from ..params import STRATEGIES, ParamError, Params, parse_value, resolve
from ..pushes import largest_push, push_recovery, push_summary
from ..report import html_report
from ..sweep import FROM_STEP, Row, check_grid_size, csv_fields, parse_axis, read_rows, sweep
from ..telemetry import rows_csv
from ..terrain import parse_terrain
from ..track import track
from ..walk import walk

T = TypeVar("T")


def fail(message: str) -> NoReturn:
    sys.stderr.write(f"biped: error: {message}\n")
    raise SystemExit(2)


def _on_installed_engine(params: Params) -> Params:
    """`params`, or exit 2 with the install line if its engine's extra is missing."""
    try:
        simulation_class(params.sim.engine)
    except EngineMissingError as error:
        fail(str(error))
    return params


def base_params(args: argparse.Namespace) -> Params:
    """The parameters named by --robot and --engine on the --terrain ground (flat without the option)."""
    terrain = parse_terrain(getattr(args, "terrain", "flat"))
    return _on_installed_engine(resolve({"variant": args.robot, "engine": args.engine, **terrain}))


def params_from_args(args: argparse.Namespace) -> Params:
    """The parameters named by --robot, --engine, --terrain and --param; exits 2 on a bad one or a missing engine."""
    try:
        params = resolve(dict(args.param), base_params(args))
    except ParamError as error:
        fail(str(error))
    return _on_installed_engine(params)


def _emit(result: dict[str, Any], as_json: bool) -> None:
    if as_json:
        print(json.dumps(result, indent=2, sort_keys=True))
        return
    for key, value in result.items():
        if key != "params":
            print(f"{key:>28}: {value:.4g}" if isinstance(value, float) else f"{key:>28}: {value}")


def _run_walk(args: argparse.Namespace) -> None:
    params = params_from_args(args)
    _check_writable(args.csv, args.steps_csv, args.report)
    result = walk(params, seed=args.seed, steps=args.steps, seconds=args.seconds, pushes=tuple(args.push))
    if args.csv:
        _write(args.csv, result.telemetry.ticks_csv())
    if args.steps_csv:
        _write(args.steps_csv, result.telemetry.steps_csv())
    if args.report:
        _write(args.report, html_report(result.telemetry, params, result.summary))
    _emit(result.summary, args.json)


def _write(path: str, text: str) -> None:
    try:
        write_atomic(path, text)
    except OSError as error:
        fail(f"cannot write {path}: {error.strerror}")


def _check_writable(*paths: str | None) -> None:
    """Exit 2 before any work if an output file's folder is missing, it is a folder, or two outputs are one file."""
    named = [path for path in paths if path]
    for path in named:
        folder = os.path.dirname(os.path.abspath(path))
        if not os.path.isdir(folder):
            fail(f"cannot write {path}: no folder {folder}")
        if os.path.isdir(path):
            fail(f"cannot write {path}: it is a folder")
    files = [os.path.realpath(path) for path in named]
    if len(set(files)) < len(files):
        fail(f"each output needs its own file; got {', '.join(named)}")


def _print_table(rows: list[dict[str, Any]], columns: tuple[str, ...]) -> None:
    print("  ".join(f"{c:>18}" for c in columns))
    for row in rows:
        cells = (row[c] for c in columns)
        print("  ".join(f"{v:>18.4g}" if isinstance(v, float) else f"{v!s:>18}" for v in cells))


def _run_bench(args: argparse.Namespace) -> None:
    params = params_from_args(args)
    if args.seconds < params.sim.control_dt:
        fail(f"--seconds must be at least one control tick, {params.sim.control_dt:g} s; got {args.seconds:g}")
    _emit(bench(params, args.seconds, args.rounds), args.json)


def _run_track(args: argparse.Namespace) -> None:
    strategies = tuple(args.strategy or STRATEGIES)
    params = params_from_args(args)
    try:
        for v_d in args.speeds:
            parse_value("v_d", v_d)
    except ParamError as error:
        fail(f"--speeds: {error}")
    rows = _on_cluster(
        lambda: track(params, strategies, args.speeds, args.steps, args.jobs, sys.stderr, args.scheduler)
    )
    if args.json:
        result = {"engine": params.sim.engine, "from_step": FROM_STEP, "steps": args.steps, "results": rows}
        print(json.dumps(result, indent=2, sort_keys=True))
        return
    print(f"mean velocity error from step {FROM_STEP} on; v_d is the touchdown speed for strategy=thesis")
    columns = ("strategy", "v_d", "steps", "fell", "velocity_error_pct", "touchdown_speed_mps")
    _print_table(rows, columns + (("error",) if any(row.get("error") for row in rows) else ()))


def _run_pushes(args: argparse.Namespace) -> None:
    params = params_from_args(args)
    rows = _on_cluster(lambda: push_recovery(params, args.dv, args.phases, args.jobs, sys.stderr, args.scheduler))
    result: dict[str, Any] = {"engine": params.sim.engine, "summary": push_summary(rows), "trials": rows}
    if args.largest:
        result["largest"] = _on_cluster(
            lambda: [largest_push(params, d, args.phases, args.jobs, scheduler=args.scheduler) for d in (1, -1)]
        )
    if args.json:
        print(json.dumps(result, indent=2, sort_keys=True))
        return
    print("steps after the push (the pushed step is 0) until the mean speed of a step is within 5 % of v_d:")
    print("first_in_band: the first such step; recovery: from it on, every step watched (15) stays within")
    _print_table(
        result["summary"],
        ("dv_mps", "impulse_Ns", "falls", "worst_first_in_band_steps", "worst_recovery_steps", "mean_recovery_steps"),
    )
    if args.largest:
        print(f"largest push survived at all {args.phases} phases:")
        columns = ("direction", "dv_mps", "impulse_Ns", "felled_at_dv_mps", "worst_recovery_steps")
        _print_table(result["largest"], columns)


def _on_cluster(run: Callable[[], T]) -> T:
    """run(), with an unusable cluster (exit 2) or a raised task (exit 1) as one line."""
    try:
        return run()
    except ClusterError as error:
        fail(str(error))
    except TaskError as error:
        sys.stderr.write(f"biped: a task failed: {error}\n")
        raise SystemExit(1) from None


def _run_sweep(args: argparse.Namespace) -> None:
    table = args.csv or args.resume
    if args.csv and args.resume and os.path.realpath(args.csv) != os.path.realpath(args.resume):
        fail("--resume adds to its own CSV; give --csv the same file or leave it out")
    _check_writable(args.html, table)
    try:
        base = base_params(args)
        axes = [parse_axis(text) for text in args.param]
        names = [name for name, _ in axes]
        if len(set(names)) < len(names):
            raise ParamError(f"each --param NAME may appear once; got {', '.join(names)}")
        check_grid_size(axes)
        read = read_rows(_read(args.resume), axes, args.resume) if args.resume else []
        done = [row for row in read if row["error"] is None]  # a failed walk is tried again
        if table:
            _write(table, rows_csv(done, csv_fields(axes)))
        with open(table or os.devnull, "a", newline="", encoding="utf-8") as log:
            rows = _on_cluster(
                lambda: sweep(base, axes, args.steps, args.jobs, sys.stderr, args.scheduler, done, _appender(log, axes))
            )
    except ParamError as error:
        fail(str(error))
    _write(args.html, atlas_html(rows, axes, args.steps, base))
    if table:
        _write(table, rows_csv(rows, csv_fields(axes)))  # the same rows, now in grid order
    walked = sum(row["fell"] is False for row in rows)
    failed = sum(row["error"] is not None for row in rows)
    resumed = f", {len(done)} read from {args.resume}" if args.resume else ""
    wrote = f"{args.html} and {table}" if table else args.html
    engines = ", ".join(dict.fromkeys(str(row.get("engine", base.sim.engine)) for row in rows))
    print(f"{len(rows)} walks on {engines}, {walked} without a fall, {failed} failed{resumed}; wrote {wrote}")
    for row in rows:
        if row["error"] is not None:
            sys.stderr.write(f"failed: {', '.join(f'{n}={row[n]}' for n in names)}: {row['error']}\n")


def _run_envelope(args: argparse.Namespace) -> None:
    params = params_from_args(args)
    _check_writable(args.html)
    grids = QUICK if args.quick else Grids()
    try:
        result = _on_cluster(lambda: envelope(params, grids, args.only, args.jobs, sys.stderr, args.scheduler))
    except ParamError as error:
        fail(str(error))
    if args.html:
        _write(args.html, envelope_html(result))
    if args.json:
        print(json.dumps(result, indent=2, sort_keys=True))
        return
    print(text_table(result))
    if args.html:
        print(f"wrote {args.html}")


def _read(path: str) -> str:
    try:
        with open(path, encoding="utf-8") as f:
            return f.read()
    except OSError as error:
        fail(f"cannot read {path}: {error.strerror}")
    except UnicodeDecodeError:
        fail(f"cannot read {path}: it is not a UTF-8 text file (a sweep's CSV is)")


def _appender(log: TextIO, axes: list[tuple[str, list[Any]]]) -> Callable[[Row], None]:
    """Appends each finished walk's row to the CSV at once, so an interrupted sweep can be resumed."""
    writer = csv.DictWriter(log, fieldnames=csv_fields(axes))

    def append(row: Row) -> None:
        writer.writerow(row)
        log.flush()

    return append


COMMANDS: dict[str, Callable[[argparse.Namespace], None]] = {
    "walk": _run_walk,
    "bench": _run_bench,
    "track": _run_track,
    "pushes": _run_pushes,
    "sweep": _run_sweep,
    "envelope": _run_envelope,
}
