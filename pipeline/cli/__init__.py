"""The ``pdw`` command: a thin dispatcher. Each module of this package registers its
subcommands; the work is done by library functions those modules call.

Exit codes: 0 success, 1 a negative result (the walker fell, the gate failed) or an
internal error, 2 a bad argument or input file (nothing written), 130 interrupted.
``--debug`` (anywhere on the line) shows the traceback of an internal error and lets
warnings through.
"""

from __future__ import annotations

import argparse
import sys
import traceback
import warnings

import numpy as np

from pipeline.cli import (assembly, disturb, fabrication, gait, maps, parts, report, robust,
                          sim3d, stress)
from pipeline.core.errors import PdwError, ValidationError

# The modules that define ``register(subparsers)``, in the order of ``pdw --help``.
COMMAND_MODULES = (parts, assembly, fabrication, gait, disturb, stress, maps, robust, report,
                   sim3d)

DEBUG_FLAG = "--debug"
EXIT_USAGE = 2
EXIT_INTERNAL = 1
EXIT_INTERRUPTED = 130


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pdw", description="Design pipeline of a 3D-printed passive dynamic walker with knees.")
    parser.add_argument(DEBUG_FLAG, action="store_true",
                        help="show the traceback of an internal error, and warnings")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module in COMMAND_MODULES:
        module.register(sub)
    for command in sub.choices.values():   # --debug after the command name as well
        command.add_argument(DEBUG_FLAG, action="store_true", default=argparse.SUPPRESS,
                             help=argparse.SUPPRESS)
    return parser


def _swallowed_value(parser: argparse.ArgumentParser, args) -> str | None:
    """The flag whose single value argparse replaced by an empty list (``--slope=--``: it
    drops the ``--`` and never calls the flag's type), else None."""
    command = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for action in command.choices[args.command]._actions:
        if action.nargs is not None or not action.option_strings:
            continue
        value = getattr(args, action.dest, None)
        values = value if isinstance(action, argparse._AppendAction) and value else [value]
        if any(isinstance(v, list) for v in values):
            return action.option_strings[0]
    return None


def _run(args) -> int:
    """The command's function; the project's own errors become a message and exit 2."""
    try:
        return int(args.func(args) or 0)
    except ValidationError as e:
        for problem in e.problems:
            print(f"error: {problem}", file=sys.stderr)
        print(f"pdw {args.command}: {len(e.problems)} problem(s); nothing was written.",
              file=sys.stderr)
        return EXIT_USAGE
    except PdwError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_USAGE


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:   # argparse: a bad argument (its message is printed) or --help
        if e.code in (0, None):
            raise
        return e.code if isinstance(e.code, int) else EXIT_USAGE
    swallowed = _swallowed_value(parser, args)
    if swallowed:
        print(f"pdw {args.command}: error: argument {swallowed}: expected one value",
              file=sys.stderr)
        return EXIT_USAGE
    debug = bool(getattr(args, "debug", False))
    try:
        if debug:
            return _run(args)
        # numerical warnings (overflow while a walker falls, a 0/0 of a degenerate cell)
        # are outcomes the commands report, not messages for the user
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore", RuntimeWarning)
            return _run(args)
    except KeyboardInterrupt:
        print(f"pdw {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as e:  # noqa: BLE001 - the last guard: no traceback for a user
        if debug:
            traceback.print_exc()
        text = (str(e).strip().splitlines() or [""])[0]
        text = text if len(text) <= 300 else text[:300] + " ..."
        print(f"pdw {args.command}: internal error: {type(e).__name__}: {text}", file=sys.stderr)
        if not debug:
            print(f"(a bug in pdw: please report it with the output of `pdw --debug "
                  f"{args.command} ...`)", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
