"""Command line: `python -m biped walk | bench | track | pushes | sweep | envelope`.

Every bad input exits with status 2 and one line naming the valid choices.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
from collections.abc import Callable, Sequence
from typing import Any, NoReturn, TextIO, TypeVar

from .atlas import atlas_html
from .bench import bench
from .engines import EngineMissingError, simulation_class
from .envelope import QUICK, SECTIONS, Grids, envelope, envelope_html, parse_sections, text_table
from .files import write_atomic
from .parallel import CLUSTER_EXTRA, ClusterError, TaskError
from .params import (
    ENGINES,
    STRATEGIES,
    VARIANTS,
    ParamError,
    Params,
    parse_value,
    resolve,
)
from .report import html_report
from .sweep import FROM_STEP, Row, check_grid_size, csv_fields, parse_axis, read_rows, sweep
from .telemetry import rows_csv
from .terrain import SPEC_FORMS, parse_terrain
from .pushes import largest_push, push_recovery, push_summary
from .track import TRACK_SPEEDS, track
from .walk import TimedPush, walk

T = TypeVar("T")
MAX_BENCH_SECONDS = 3600.0  # s, the longest simulated time `bench` times
LIST_OPTIONS = ("--speeds", "--dv", "--push")  # options whose value may start with a minus sign


class OneLineParser(argparse.ArgumentParser):
    """argparse with a one-line error, which lists the options when one is unknown, and exit status 2
    (the `biped` command line and the app's)."""

    def error(self, message: str) -> NoReturn:
        if message.startswith("unrecognized arguments"):
            options = ", ".join(a.option_strings[-1] for a in self._actions if a.option_strings)
            message += f"; the options of {self.prog} are {options}"
        self.exit(2, f"{self.prog}: error: {message}\n")

    def parse_known_args(self, args: Sequence[str] | None = None, namespace: Any = None) -> Any:
        # An unknown option of a subcommand is reported by the subcommand's parser, naming its options.
        parsed, extra = super().parse_known_args(args, namespace)
        if extra and self._subparsers is not None and getattr(parsed, "command", None):
            self._subparsers._group_actions[0].choices[parsed.command].error(
                f"unrecognized arguments: {' '.join(extra)}"
            )
        return parsed, extra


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
        push = TimedPush(time=float(when), impulse=float(impulse))
        if not sep or not (math.isfinite(push.time) and math.isfinite(push.impulse)) or push.time < 0:
            raise ValueError
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected TIME:IMPULSE, a time >= 0 in s and an impulse in N s, both finite, got {text!r}"
        ) from None
    return push


def positive_int(text: str) -> int:
    """A whole number of at least 1, for argparse (the app's options use it too)."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a whole number, 1 or more, got {text!r}")
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number, 0 or more, got {text!r}")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = 0.0
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return value


def _bench_seconds(text: str) -> float:
    value = _positive_float(text)
    if value > MAX_BENCH_SECONDS:
        raise argparse.ArgumentTypeError(f"expected at most {MAX_BENCH_SECONDS:g} simulated seconds, got {text!r}")
    return value


def _path(text: str) -> str:
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a file name, got an empty one")
    return text


def _speeds(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if not values or not all(abs(v) < 100 for v in values):
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers in m/s, got {text!r}")
    return values


def _sections(text: str) -> tuple[str, ...]:
    try:
        return parse_sections(text)
    except ParamError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def _scheduler(text: str) -> str:
    try:
        from distributed.comm import parse_address
    except ImportError:
        raise argparse.ArgumentTypeError(CLUSTER_EXTRA) from None
    try:
        location = parse_address(text)[1]
    except (ValueError, TypeError):
        location = ""
    if not location or ":" not in text:
        raise argparse.ArgumentTypeError(f"expected a scheduler address such as tcp://HOST:8786, got {text!r}")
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
    parser = OneLineParser(prog="biped", description="Headless runs of the thesis's LIPM-controlled biped.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    w = sub.add_parser("walk", help="walk headless and report")
    _add_params(w)
    w.add_argument("--steps", type=positive_int, help="stop after N walking steps (default 200)")
    w.add_argument("--seconds", type=_positive_float, help="stop after S simulated seconds")
    w.add_argument("--seed", type=_seed, default=0, help="random seed (0 or more)")
    w.add_argument(
        "--push", type=_push, action="append", default=[], metavar="TIME:IMPULSE", help="push the torso (N s)"
    )
    w.add_argument("--json", action="store_true", help="print one JSON object")
    w.add_argument("--csv", type=_path, metavar="FILE", help="write per-tick telemetry as CSV")
    w.add_argument("--steps-csv", type=_path, metavar="FILE", help="write per-step telemetry as CSV")
    w.add_argument("--report", type=_path, metavar="FILE.html", help="write a self-contained plotly report")
    b = sub.add_parser("bench", help="physics-only against full-stack speed")
    _add_params(b, terrain=False)
    b.add_argument(
        "--seconds",
        type=_bench_seconds,
        default=20.0,
        help=f"simulated seconds to time (at least one control tick, at most {MAX_BENCH_SECONDS:g})",
    )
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
    g.add_argument("--html", type=_path, metavar="FILE.html", required=True, help="write the heatmap page")
    g.add_argument(
        "--csv", type=_path, metavar="FILE", help="write the results as CSV, one row per walk, as they come in"
    )
    g.add_argument(
        "--resume",
        type=_path,
        metavar="FILE",
        help="skip the walks already in this sweep's CSV and add the rest to it (or --csv)",
    )
    e = sub.add_parser("envelope", help="walking envelope at the base law: every figure against its target")
    _add_params(e, terrain=False)
    e.add_argument(
        "--only",
        type=_sections,
        default=SECTIONS,
        metavar="NAME[,NAME]",
        help=f"sections to run, of {', '.join(SECTIONS)} (default all); each sets its own ground",
    )
    e.add_argument("--quick", action="store_true", help="a few cells of every grid and short walks (for tests)")
    e.add_argument("--jobs", type=positive_int, default=os.cpu_count(), help="worker processes (default: every core)")
    _add_scheduler(e)
    e.add_argument("--json", action="store_true", help="print one JSON object")
    e.add_argument("--html", type=_path, metavar="FILE.html", help="write a self-contained plotly page")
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
        _fail(f"cannot write {path}: {error.strerror}")


def _check_writable(*paths: str | None) -> None:
    """Exit 2 before any work if an output file's folder is missing, it is a folder, or two outputs are one file."""
    named = [path for path in paths if path]
    for path in named:
        folder = os.path.dirname(os.path.abspath(path))
        if not os.path.isdir(folder):
            _fail(f"cannot write {path}: no folder {folder}")
        if os.path.isdir(path):
            _fail(f"cannot write {path}: it is a folder")
    files = [os.path.realpath(path) for path in named]
    if len(set(files)) < len(files):
        _fail(f"each output needs its own file; got {', '.join(named)}")


def _print_table(rows: list[dict[str, Any]], columns: tuple[str, ...]) -> None:
    print("  ".join(f"{c:>18}" for c in columns))
    for row in rows:
        cells = (row[c] for c in columns)
        print("  ".join(f"{v:>18.4g}" if isinstance(v, float) else f"{v!s:>18}" for v in cells))


def _run_bench(args: argparse.Namespace) -> None:
    params = params_from_args(args)
    if args.seconds < params.sim.control_dt:
        _fail(f"--seconds must be at least one control tick, {params.sim.control_dt:g} s; got {args.seconds:g}")
    _emit(bench(params, args.seconds, args.rounds), args.json)


def _run_track(args: argparse.Namespace) -> None:
    strategies = tuple(args.strategy or STRATEGIES)
    params = params_from_args(args)
    try:
        for v_d in args.speeds:
            parse_value("v_d", v_d)
    except ParamError as error:
        _fail(f"--speeds: {error}")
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
        _fail(str(error))
    except TaskError as error:
        sys.stderr.write(f"biped: a task failed: {error}\n")
        raise SystemExit(1) from None


def _run_sweep(args: argparse.Namespace) -> None:
    table = args.csv or args.resume
    if args.csv and args.resume and os.path.realpath(args.csv) != os.path.realpath(args.resume):
        _fail("--resume adds to its own CSV; give --csv the same file or leave it out")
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
        _fail(str(error))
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
        _fail(str(error))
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
        _fail(f"cannot read {path}: {error.strerror}")
    except UnicodeDecodeError:
        _fail(f"cannot read {path}: it is not a UTF-8 text file (a sweep's CSV is)")


def _appender(log: TextIO, axes: list[tuple[str, list[Any]]]) -> Callable[[Row], None]:
    """Appends each finished walk's row to the CSV at once, so an interrupted sweep can be resumed."""
    writer = csv.DictWriter(log, fieldnames=csv_fields(axes))

    def append(row: Row) -> None:
        writer.writerow(row)
        log.flush()

    return append


_COMMANDS = {
    "walk": _run_walk,
    "bench": _run_bench,
    "track": _run_track,
    "pushes": _run_pushes,
    "sweep": _run_sweep,
    "envelope": _run_envelope,
}


def joined_lists(argv: Sequence[str]) -> list[str]:
    """`argv` with each list option and a value that starts with a minus sign joined (`--dv=-0.5,0.5`),
    which argparse would otherwise take for an option."""
    out: list[str] = []
    for arg in argv:
        if out and out[-1] in LIST_OPTIONS and arg.startswith("-") and arg[1:2] in tuple("0123456789."):
            out[-1] = f"{out[-1]}={arg}"
        else:
            out.append(arg)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of `python -m biped`."""
    args = build_parser().parse_args(joined_lists(sys.argv[1:] if argv is None else argv))
    try:
        _COMMANDS[args.command](args)
        sys.stdout.flush()
    except EngineMissingError as error:  # an engine named only by a sweep axis
        _fail(str(error))
    except BrokenPipeError:  # the reader went away (`| head`): say nothing more, as Unix tools do
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except OSError as error:
        _fail(f"cannot write the output: {error.strerror or error}")
    return 0
