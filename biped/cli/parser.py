"""The `biped` argument parser: one-line errors (`OneLineParser`), the argument types and each subcommand's options."""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Callable, Sequence
from typing import Any, NoReturn

from ..envelope import SECTIONS, parse_sections
from ..parallel import CLUSTER_EXTRA
from ..params import ENGINES, STRATEGIES, VARIANTS, ParamError
from ..terrain import SPEC_FORMS
from ..track import TRACK_SPEEDS
from ..walk import TimedPush

MAX_BENCH_SECONDS = 3600.0  # s, the longest simulated time `bench` times


class OneLineParser(argparse.ArgumentParser):
    """argparse with a one-line error, which lists the options when one is unknown, and exit status 2
    (the `biped` command line and the app's).

    The options listed are those given to `add_argument`; `commands` holds the parsers of the
    subcommands by name, so that a subcommand's own parser reports its unknown options.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.options: list[str] = []  # the long name of every option, in the order added (argparse adds --help first)
        self.commands: dict[str, argparse.ArgumentParser] = {}
        super().__init__(*args, **kwargs)

    def add_argument(self, *args: Any, **kwargs: Any) -> argparse.Action:
        action = super().add_argument(*args, **kwargs)
        if action.option_strings:
            self.options.append(action.option_strings[-1])
        return action

    def error(self, message: str) -> NoReturn:
        if message.startswith("unrecognized arguments"):
            message += f"; the options of {self.prog} are {', '.join(self.options)}"
        self.exit(2, f"{self.prog}: error: {message}\n")

    def parse_known_args(self, args: Sequence[str] | None = None, namespace: Any = None) -> Any:
        # An unknown option of a subcommand is reported by the subcommand's parser, naming its options.
        parsed, extra = super().parse_known_args(args, namespace)
        command = self.commands.get(getattr(parsed, "command", None) or "")
        if extra and command is not None:
            command.error(f"unrecognized arguments: {' '.join(extra)}")
        return parsed, extra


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


def _number(text: str, kind: type[float], fits: Callable[[float], bool], expected: str) -> float:
    """``text`` read as ``kind`` (int or float) if the value ``fits``, else an argparse error naming what fits."""
    try:
        value = kind(text)
    except ValueError:
        value = None
    if value is None or not fits(value):
        raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """A whole number of at least 1, for argparse (the app's options use it too)."""
    return int(_number(text, int, lambda value: value > 0, "a whole number, 1 or more"))


def _seed(text: str) -> int:
    return int(_number(text, int, lambda value: value >= 0, "a whole number, 0 or more"))


def _positive_float(text: str) -> float:
    return _number(text, float, lambda value: 0 < value < math.inf, "a number > 0")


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

    def command(name: str, text: str) -> argparse.ArgumentParser:
        parser.commands[name] = sub.add_parser(name, help=text)
        return parser.commands[name]

    w = command("walk", "walk headless and report")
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
    b = command("bench", "physics-only against full-stack speed")
    _add_params(b, terrain=False)
    b.add_argument(
        "--seconds",
        type=_bench_seconds,
        default=20.0,
        help=f"simulated seconds to time (at least one control tick, at most {MAX_BENCH_SECONDS:g})",
    )
    b.add_argument("--rounds", type=positive_int, default=5, help="timing rounds; each figure is their median")
    b.add_argument("--json", action="store_true", help="print one JSON object")
    t = command("track", "tracking benchmark: every strategy at several desired speeds")
    _add_params(t)
    _add_grid(t, 200)
    t.add_argument("--strategy", choices=STRATEGIES, action="append", help="strategy to run (repeatable; default all)")
    t.add_argument("--speeds", type=_speeds, default=TRACK_SPEEDS, metavar="V,V,...", help="desired speeds v_d in m/s")
    t.add_argument("--json", action="store_true", help="print one JSON object")
    u = command("pushes", "push recovery: single pushes at several phases of a step")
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
    g = command("sweep", "stability atlas: a grid of headless walks")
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
    e = command("envelope", "walking envelope at the base law: every figure against its target")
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
