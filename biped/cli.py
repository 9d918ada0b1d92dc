"""Command line: `python -m biped walk | bench | track | pushes | sweep`.

Every bad input exits with status 2 and one line naming the valid choices.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from typing import Any, NoReturn

from .bench import bench
from .files import write_atomic
from .params import STRATEGIES, VARIANTS, ParamError, Params, params_for_variant, with_overrides
from .report import html_report
from .sweep import FROM_STEP, atlas_html, parse_axis, rows_csv, sweep
from .terrain import SPEC_FORMS, parse_terrain
from .track import TRACK_SPEEDS, largest_push, push_recovery, push_summary, track
from .walk import Push, walk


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


def _push(text: str) -> Push:
    when, sep, impulse = text.partition(":")
    try:
        if not sep:
            raise ValueError
        return Push(time=float(when), impulse=float(impulse))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected TIME:IMPULSE in s and N s, got {text!r}") from None


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a whole number > 0, got {text!r}")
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


def _add_robot(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--robot", choices=VARIANTS, default="feet-ankle-control", help="thesis robot version")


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
    parser.add_argument("--steps", type=_positive_int, default=steps, help=f"walking steps per walk (default {steps})")
    parser.add_argument(
        "--jobs", type=_positive_int, default=os.cpu_count(), help="worker processes (default: every core)"
    )


def build_parser() -> argparse.ArgumentParser:
    """The `biped` argument parser."""
    parser = _Parser(prog="biped", description="Headless runs of the thesis's LIPM-controlled biped.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    w = sub.add_parser("walk", help="walk headless and report")
    _add_params(w)
    w.add_argument("--steps", type=_positive_int, help="stop after N walking steps (default 200)")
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
    u.add_argument("--phases", type=_positive_int, default=10, help="pushes per step, evenly over its phase")
    u.add_argument(
        "--largest", action="store_true", help="also search the largest push survived at every phase, each direction"
    )
    u.add_argument("--jobs", type=_positive_int, default=os.cpu_count(), help="worker processes (default: every core)")
    u.add_argument("--json", action="store_true", help="print one JSON object")
    g = sub.add_parser("sweep", help="stability atlas: a grid of headless walks")
    _add_robot(g)
    _add_terrain(g)
    g.add_argument(
        "--param",
        action="append",
        required=True,
        metavar="NAME=START:STOP:COUNT",
        help="a grid axis (repeatable); also NAME=A,B,... or NAME=VALUE",
    )
    _add_grid(g, 200)
    g.add_argument("--html", metavar="FILE.html", required=True, help="write the heatmap page")
    g.add_argument("--csv", metavar="FILE", help="write the raw results as CSV")
    return parser


def _base_params(args: argparse.Namespace) -> Params:
    """The --robot version's parameters on the --terrain ground (flat without the option)."""
    terrain = parse_terrain(getattr(args, "terrain", "flat"))
    return with_overrides(params_for_variant(args.robot), terrain)


def params_from_args(args: argparse.Namespace) -> Params:
    """The parameters named by --robot, --terrain and --param; exits 2 on a bad one."""
    try:
        return with_overrides(_base_params(args), dict(args.param))
    except ParamError as error:
        _fail(str(error))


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
    _emit(bench(params_from_args(args), args.seconds), args.json)


def _run_track(args: argparse.Namespace) -> None:
    strategies = tuple(args.strategy or STRATEGIES)
    rows = track(params_from_args(args), strategies, args.speeds, args.steps, args.jobs, sys.stderr)
    if args.json:
        print(json.dumps({"from_step": FROM_STEP, "steps": args.steps, "results": rows}, indent=2, sort_keys=True))
        return
    print(f"mean velocity error from step {FROM_STEP} on; v_d is the touchdown speed for strategy=thesis")
    _print_table(rows, ("strategy", "v_d", "steps", "fell", "velocity_error_pct", "touchdown_speed_mps"))


def _run_pushes(args: argparse.Namespace) -> None:
    params = params_from_args(args)
    rows = push_recovery(params, args.dv, args.phases, args.jobs, sys.stderr)
    result: dict[str, Any] = {"summary": push_summary(rows), "trials": rows}
    if args.largest:
        result["largest"] = [largest_push(params, direction, args.phases, args.jobs) for direction in (1, -1)]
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


def _run_sweep(args: argparse.Namespace) -> None:
    _check_writable(args.html, args.csv)
    try:
        base = _base_params(args)
        axes = [parse_axis(text) for text in args.param]
        names = [name for name, _ in axes]
        if len(set(names)) < len(names):
            raise ParamError(f"each --param NAME may appear once; got {', '.join(names)}")
        rows = sweep(base, axes, args.steps, args.jobs, sys.stderr)
    except ParamError as error:
        _fail(str(error))
    _write(args.html, atlas_html(rows, axes, args.steps))
    if args.csv:
        _write(args.csv, rows_csv(rows))
    walked = sum(not row["fell"] for row in rows)
    print(f"{len(rows)} walks, {walked} without a fall; wrote {args.html}" + (f" and {args.csv}" if args.csv else ""))


_COMMANDS = {"walk": _run_walk, "bench": _run_bench, "track": _run_track, "pushes": _run_pushes, "sweep": _run_sweep}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of `python -m biped`."""
    args = build_parser().parse_args(argv)
    _COMMANDS[args.command](args)
    return 0
