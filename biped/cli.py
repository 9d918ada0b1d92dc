"""Command line: `python -m biped walk | bench`.

Every bad input exits with status 2 and one line naming the valid choices.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import Any, NoReturn

from .bench import bench
from .files import write_atomic
from .params import VARIANTS, ParamError, Params, params_for_variant, with_overrides
from .report import html_report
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


def _add_params(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--robot", choices=VARIANTS, default="feet-ankle-control", help="thesis robot version")
    parser.add_argument(
        "--param", type=_param, action="append", default=[], metavar="NAME=VALUE", help="override a parameter"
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
    _add_params(b)
    b.add_argument("--seconds", type=_positive_float, default=20.0, help="simulated seconds to time")
    b.add_argument("--json", action="store_true", help="print one JSON object")
    return parser


def params_from_args(args: argparse.Namespace) -> Params:
    """The parameters named by --robot and --param; exits 2 on a bad one."""
    try:
        return with_overrides(params_for_variant(args.robot), dict(args.param))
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


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of `python -m biped`."""
    args = build_parser().parse_args(argv)
    if args.command == "walk":
        _run_walk(args)
    else:
        _emit(bench(params_from_args(args), args.seconds), args.json)
    return 0
