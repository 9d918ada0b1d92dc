"""Command line: `python -m biped walk | bench | track | pushes | sweep`.

Every bad input exits with status 2 and one line naming the valid choices.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
from collections.abc import Callable, Sequence
from typing import Any, NoReturn, TextIO, TypeVar

from .atlas import atlas_html
from .bench import bench
from .engines import EngineMissingError, simulation_class
from .files import write_atomic
from .parallel import CLUSTER_EXTRA, ClusterError, TaskError
from .params import (
    ENGINES,
    STRATEGIES,
    VARIANTS,
    ParamError,
    Params,
    resolve,
)
from .report import html_report
from .sweep import FROM_STEP, Row, csv_fields, parse_axis, read_rows, sweep
from .telemetry import rows_csv
from .terrain import SPEC_FORMS, parse_terrain
from .track import TRACK_SPEEDS, largest_push, push_recovery, push_summary, track
from .walk import TimedPush, walk

T = TypeVar("T")


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error and exit status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


def _fail(message: str) -> NoReturn:
    sys.stderr.write(f"biped: error: {message}\n")
    raise SystemExit(2)


def _param(text: str) -> tuple[str, str]:
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    return name.strip(), value.strip()


def _push(text: str) -> TimedPush:
    when, sep, impulse = text.partition(":")
    try:
        if not sep:
            raise ValueError
        return TimedPush(time=float(when), impulse=float(impulse))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected TIME:IMPULSE in s and N s, got {text!r}") from None


def positive_int(text: str) -> int:
    """A whole number of at least 1, for argparse (the app's options use it too)."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a whole number, 1 or more, got {text!r}")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = 0.0
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return value


def _speeds(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if not values or not all(abs(v) < 100 for v in values):
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers in m/s, got {text!r}")
    return values


def _scheduler(text: str) -> str:
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise argparse.ArgumentTypeError(CLUSTER_EXTRA) from None
    return text


def _add_robot(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--robot",
        choices=VARIANTS,
        default="feet-ankle-control",
        help="thesis robot version, with its gains, theta_d and start x0 (0.25 for the two earlier versions)",
    )
    parser.add_argument(
        "--engine",
        choices=ENGINES,
        default="pymunk",
        help="physics engine; box2d (the thesis's) also takes its defaults: 50 Hz, one step a tick, Box2D's speed"
        " motor and the gains tuned for it (--param motor=box2d or motor=torque brings the thesis's gains back)",
    )


def _add_terrain(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--terrain", default="flat", metavar="SPEC", help=f"the ground: {SPEC_FORMS} (default flat)")


def _add_params(parser: argparse.ArgumentParser, terrain: bool = True) -> None:
    _add_robot(parser)
    if terrain:
        _add_terrain(parser)
    parser.add_argument(
        "--param", type=_param, action="append", default=[], metavar="NAME=VALUE", help="override a parameter"
    )


def _add_grid(parser: argparse.ArgumentParser, steps: int) -> None:
    parser.add_argument("--steps", type=positive_int, default=steps, help=f"walking steps per walk (default {steps})")
    parser.add_argument(
        "--jobs", type=positive_int, default=os.cpu_count(), help="worker processes (default: every core)"
    )
    _add_scheduler(parser)


def _add_scheduler(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--scheduler",
        type=_scheduler,
        metavar="ADDRESS",
        help="run the walks on this Dask cluster (tcp://HOST:8786) instead of local processes; --jobs is then unused",
    )


def build_parser() -> argparse.ArgumentParser:
    """The `biped` argument parser."""
    parser = _Parser(prog="biped", description="Headless runs of the thesis's LIPM-controlled biped.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    w = sub.add_parser("walk", help="walk headless and report")
    _add_params(w)
    w.add_argument("--steps", type=positive_int, help="stop after N walking steps (default 200)")
    w.add_argument("--seconds", type=_positive_float, help="stop after S simulated seconds")
    w.add_argument("--seed", type=int, default=0, help="random seed")
    w.add_argument(
        "--push", type=_push, action="append", default=[], metavar="TIME:IMPULSE", help="push the torso (N s)"
    )
    w.add_argument("--json", action="store_true", help="print one JSON object")
    w.add_argument("--csv", metavar="FILE", help="write per-tick telemetry as CSV")
    w.add_argument("--steps-csv", metavar="FILE", help="write per-step telemetry as CSV")
    w.add_argument("--report", metavar="FILE.html", help="write a self-contained plotly report")
    b = sub.add_parser("bench", help="physics-only against full-stack speed")
    _add_params(b, terrain=False)
    b.add_argument("--seconds", type=_positive_float, default=20.0, help="simulated seconds to time")
    b.add_argument("--rounds", type=positive_int, default=5, help="timing rounds; each figure is their median")
    b.add_argument("--json", action="store_true", help="print one JSON object")
    t = sub.add_parser("track", help="tracking benchmark: every strategy at several desired speeds")
    _add_params(t)
    _add_grid(t, 200)
    t.add_argument("--strategy", choices=STRATEGIES, action="append", help="strategy to run (repeatable; default all)")
    t.add_argument("--speeds", type=_speeds, default=TRACK_SPEEDS, metavar="V,V,...", help="desired speeds v_d in m/s")
    t.add_argument("--json", action="store_true", help="print one JSON object")
    u = sub.add_parser("pushes", help="push recovery: single pushes at several phases of a step")
    _add_params(u)
    u.add_argument(
        "--dv", type=_speeds, default=(0.5, -0.5), metavar="DV,DV,...", help="velocity changes in m/s (- backward)"
    )
    u.add_argument("--phases", type=positive_int, default=10, help="pushes per step, evenly over its phase")
    u.add_argument(
        "--largest", action="store_true", help="also search the largest push survived at every phase, each direction"
    )
    u.add_argument("--jobs", type=positive_int, default=os.cpu_count(), help="worker processes (default: every core)")
    _add_scheduler(u)
    u.add_argument("--json", action="store_true", help="print one JSON object")
    g = sub.add_parser("sweep", help="stability atlas: a grid of headless walks")
    _add_robot(g)
    _add_terrain(g)
    g.add_argument(
        "--param",
        action="append",
        required=True,
        metavar="NAME=START:STOP:COUNT",
        help="a grid axis (repeatable); also NAME=A,B,... or NAME=VALUE; an engine, variant or motor axis brings"
        " that choice's defaults, as --engine and --robot do",
    )
    _add_grid(g, 200)
    g.add_argument("--html", metavar="FILE.html", required=True, help="write the heatmap page")
    g.add_argument("--csv", metavar="FILE", help="write the results as CSV, one row per walk, as they come in")
    g.add_argument(
        "--resume", metavar="FILE", help="skip the walks already in this sweep's CSV and add the rest to it (or --csv)"
    )
    return parser


def _on_installed_engine(params: Params) -> Params:
    """`params`, or exit 2 with the install line if its engine's extra is missing."""
    try:
        simulation_class(params.sim.engine)
    except EngineMissingError as error:
        _fail(str(error))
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
        _fail(str(error))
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
    result = walk(params, seed=args.seed, steps=args.steps, seconds=args.seconds, pushes=tuple(args.push))
    try:
        if args.csv:
            write_atomic(args.csv, result.telemetry.ticks_csv())
        if args.steps_csv:
            write_atomic(args.steps_csv, result.telemetry.steps_csv())
        if args.report:
            write_atomic(args.report, html_report(result.telemetry, params, result.summary))
    except OSError as error:
        _fail(f"cannot write {error.filename}: {error.strerror}")
    _emit(result.summary, args.json)


def _write(path: str, text: str) -> None:
    try:
        write_atomic(path, text)
    except OSError as error:
        _fail(f"cannot write {path}: {error.strerror}")


def _check_writable(*paths: str | None) -> None:
    """Exit 2 before any work if an output file's folder is missing."""
    for path in filter(None, paths):
        folder = os.path.dirname(os.path.abspath(path))
        if not os.path.isdir(folder):
            _fail(f"cannot write {path}: no folder {folder}")


def _print_table(rows: list[dict[str, Any]], columns: tuple[str, ...]) -> None:
    print("  ".join(f"{c:>18}" for c in columns))
    for row in rows:
        cells = (row[c] for c in columns)
        print("  ".join(f"{v:>18.4g}" if isinstance(v, float) else f"{v!s:>18}" for v in cells))


def _run_bench(args: argparse.Namespace) -> None:
    _emit(bench(params_from_args(args), args.seconds, args.rounds), args.json)


def _run_track(args: argparse.Namespace) -> None:
    strategies = tuple(args.strategy or STRATEGIES)
    params = params_from_args(args)
    rows = _on_cluster(
        lambda: track(params, strategies, args.speeds, args.steps, args.jobs, sys.stderr, args.scheduler)
    )
    if args.json:
        result = {"engine": params.sim.engine, "from_step": FROM_STEP, "steps": args.steps, "results": rows}
        print(json.dumps(result, indent=2, sort_keys=True))
        return
    print(f"mean velocity error from step {FROM_STEP} on; v_d is the touchdown speed for strategy=thesis")
    _print_table(rows, ("strategy", "v_d", "steps", "fell", "velocity_error_pct", "touchdown_speed_mps"))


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
        _fail(str(error))
    except TaskError as error:
        sys.stderr.write(f"biped: a task failed: {error}\n")
        raise SystemExit(1) from None


def _run_sweep(args: argparse.Namespace) -> None:
    table = args.csv or args.resume
    _check_writable(args.html, table)
    try:
        base = base_params(args)
        axes = [parse_axis(text) for text in args.param]
        names = [name for name, _ in axes]
        if len(set(names)) < len(names):
            raise ParamError(f"each --param NAME may appear once; got {', '.join(names)}")
        read = read_rows(_read(args.resume), axes, args.resume) if args.resume else []
        done = [row for row in read if row["error"] is None]  # a failed walk is tried again
        if table:
            _write(table, rows_csv(done, csv_fields(axes)))
        with open(table or os.devnull, "a", newline="", encoding="utf-8") as log:
            rows = _on_cluster(
                lambda: sweep(base, axes, args.steps, args.jobs, sys.stderr, args.scheduler, done, _appender(log, axes))
            )
    except ParamError as error:
        _fail(str(error))
    _write(args.html, atlas_html(rows, axes, args.steps))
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


def _read(path: str) -> str:
    try:
        with open(path, encoding="utf-8") as f:
            return f.read()
    except OSError as error:
        _fail(f"cannot read {path}: {error.strerror}")


def _appender(log: TextIO, axes: list[tuple[str, list[Any]]]) -> Callable[[Row], None]:
    """Appends each finished walk's row to the CSV at once, so an interrupted sweep can be resumed."""
    writer = csv.DictWriter(log, fieldnames=csv_fields(axes))

    def append(row: Row) -> None:
        writer.writerow(row)
        log.flush()

    return append


_COMMANDS = {"walk": _run_walk, "bench": _run_bench, "track": _run_track, "pushes": _run_pushes, "sweep": _run_sweep}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of `python -m biped`."""
    args = build_parser().parse_args(argv)
    try:
        _COMMANDS[args.command](args)
    except EngineMissingError as error:  # an engine named only by a sweep axis
        _fail(str(error))
    return 0
