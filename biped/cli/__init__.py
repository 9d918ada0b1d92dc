"""Command line: `python -m biped walk | bench | track | pushes | sweep | envelope`.

Every bad input exits with status 2 and one line naming the valid choices. `parser` builds
the argument parser, `subcommands` runs what it parsed.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence

from ..engines import EngineMissingError
from .parser import OneLineParser, build_parser, positive_int
from .subcommands import COMMANDS, fail

__all__ = ["OneLineParser", "build_parser", "joined_lists", "main", "positive_int"]

LIST_OPTIONS = ("--speeds", "--dv", "--push")  # options whose value may start with a minus sign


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
        COMMANDS[args.command](args)
        sys.stdout.flush()
    except EngineMissingError as error:  # an engine named only by a sweep axis
        fail(str(error))
    except BrokenPipeError:  # the reader went away (`| head`): say nothing more, as Unix tools do
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except OSError as error:
        fail(f"cannot write the output: {error.strerror or error}")
    return 0
