"""The ``pdw`` command: a thin dispatcher. Each module of this package registers its
subcommands; the work is done by library functions those modules call."""

from __future__ import annotations

import argparse
import sys

from pipeline.cli import gait, maps, parts, report, robust, sim3d, stress
from pipeline.core.errors import PdwError, ValidationError

# The modules that define ``register(subparsers)``, in the order of ``pdw --help``.
COMMAND_MODULES = (parts, gait, stress, maps, robust, report, sim3d)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pdw", description="Design pipeline of a 3D-printed passive dynamic walker with knees.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module in COMMAND_MODULES:
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        rc = args.func(args)
    except ValidationError as e:
        for problem in e.problems:
            print(f"error: {problem}", file=sys.stderr)
        print(f"pdw {args.command}: {len(e.problems)} problem(s); nothing was written.",
              file=sys.stderr)
        return 2
    except PdwError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return int(rc or 0)


if __name__ == "__main__":
    sys.exit(main())
