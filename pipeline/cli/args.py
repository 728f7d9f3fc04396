"""The command line's boundary: argparse types that check every number against
:data:`pipeline.core.bounds.CLI_BOUNDS`, and the flags shared by several commands, defined
once so that the same flag means the same thing in every command.

A bad argument is refused by argparse itself (exit 2, ``pdw CMD: error: argument --flag:
...``), before the command reads a file, meshes a part or integrates a step.

- :func:`number`, :func:`integer`: ``type=`` factories for a :class:`Quantity`.
- :func:`assignment`: ``type=`` of ``--set NAME=VALUE`` / ``--sigma NAME=VALUE``;
  :func:`check_names` checks the names once the model (and so the allowed names) is known.
- :func:`existing_dir`, :func:`existing_file`: paths that must exist.
- :class:`SweepAction`: ``--sweep-deg FROM TO STEP`` (finite, STEP leading from FROM to TO,
  a bounded number of inclines).
- ``add_*``: the shared flags (``--bom``, ``--out``, ``--jobs``, ``--json``, ``--no-cache``,
  ``--executor``/``--scheduler``, ``--engine``, ``--steps``).
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
from pathlib import Path
from typing import Callable, Iterable, Iterator, Sequence

from pipeline.core.bounds import CLI_BOUNDS, INTEGER_QUANTITIES, Quantity, check_quantity
from pipeline.core.errors import PdwError
from pipeline.core.executors import Executor, SideProcess, make_executor
from pipeline.core.outputs import check_output_dir
from pipeline.core.validate import unknown_name
from pipeline.design.build import Design

ENGINES = ("fast", "reference")
EXECUTORS = ("local", "dask")


# ----------------------------------------------------------------------------- numbers
def _float(text: str) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None


def number(quantity: Quantity) -> Callable[[str], float]:
    """An argparse ``type`` parsing a finite float inside ``CLI_BOUNDS[quantity]``."""
    def parse(text: str) -> float:
        value = _float(text)
        problem = check_quantity(quantity, value)
        if problem:
            raise argparse.ArgumentTypeError(problem)
        return value
    parse.__name__ = quantity.value
    return parse


def integer(quantity: Quantity) -> Callable[[str], int]:
    """An argparse ``type`` parsing a whole number inside ``CLI_BOUNDS[quantity]``
    (``"1e3"`` is accepted as 1000; ``"2.5"``, ``"nan"`` and a 400-digit number are not)."""
    if quantity not in INTEGER_QUANTITIES:
        raise ValueError(f"{quantity} is not a whole-number quantity")
    bound = CLI_BOUNDS[quantity]

    def parse(text: str) -> int:
        try:
            value = int(text)
        except (TypeError, ValueError):
            f = _float(text)
            if not math.isfinite(f) or f != int(f):
                raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
            value = int(f)
        if not bound.lo <= value <= bound.hi:   # compared as ints: no overflow on huge ones
            shown = str(value) if len(str(value)) <= 20 else f"{str(value)[:12]}... "
            raise argparse.ArgumentTypeError(
                f"{shown} is outside {bound.phrase()} ({bound.why})")
        return value
    parse.__name__ = quantity.value
    return parse


def assignment(flag: str = "--set") -> Callable[[str], str]:
    """An argparse ``type`` for ``NAME=VALUE``: a name and a finite number inside
    ``CLI_BOUNDS[Quantity.PARAMETER]`` (the value's SI unit is the parameter's). Returns
    the text unchanged; the names are checked by :func:`check_names` once known."""
    def parse(text: str) -> str:
        name, sep, raw = str(text).partition("=")
        if not sep or not name.strip():
            raise argparse.ArgumentTypeError(f"expects NAME=VALUE, got {text!r}")
        try:
            value = float(raw)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name.strip()}: {raw!r} is not a number") from None
        problem = check_quantity(Quantity.PARAMETER, value)
        if problem:
            raise argparse.ArgumentTypeError(f"{name.strip()}: {problem}")
        return str(text)
    parse.__name__ = "NAME=VALUE"
    return parse


def check_names(flag: str, assignments: Iterable[str] | None, known: Sequence[str],
                what: str = "parameter") -> None:
    """Raise :class:`PdwError` naming ``flag`` for a ``NAME=VALUE`` whose name is not in
    ``known`` (with the closest known name as a did-you-mean)."""
    for a in assignments or ():
        name = str(a).partition("=")[0].strip()
        if name not in known:
            raise PdwError(f"{flag} {a}: {unknown_name(what, name, known)}")


def check_choices(flag: str, names: Iterable[str] | None, known: Sequence[str],
                  what: str = "parameter") -> None:
    """Raise :class:`PdwError` naming ``flag`` for a name not in ``known`` (did-you-mean)."""
    for name in names or ():
        if name not in known:
            raise PdwError(f"{flag} {name}: {unknown_name(what, name, known)}")


# ----------------------------------------------------------------------------- paths
def _existing(what: str, exists: Callable[[Path], bool], missing: str
              ) -> Callable[[str], Path]:
    def parse(text: str) -> Path:
        path = Path(text)
        if not str(text) or not exists(path):
            raise argparse.ArgumentTypeError(f"{what} {text!r}{missing}")
        return path
    parse.__name__ = what
    return parse


def existing_dir(what: str = "directory") -> Callable[[str], Path]:
    """An argparse ``type``: a path that is an existing directory."""
    return _existing(what, Path.is_dir, " does not exist")


def existing_file(what: str = "file") -> Callable[[str], Path]:
    """An argparse ``type``: a path that is an existing file."""
    return _existing(what, Path.is_file, ": no such file")


# ----------------------------------------------------------------------------- sweeps
class SweepAction(argparse.Action):
    """``FROM TO STEP`` [deg]: finite inclines inside the slope bound, STEP nonzero,
    inside the step bound and leading from FROM to TO, at most
    ``CLI_BOUNDS[Quantity.SWEEP_POINTS].hi`` inclines."""

    def __call__(self, parser, namespace, values, option_string=None):
        a, b, h = values
        flag = option_string or self.dest
        if h == 0 or (b - a) * h < 0:
            parser.error(f"argument {flag}: STEP {h:g} must be nonzero and lead from "
                         f"FROM {a:g} to TO {b:g}")
        problem = check_quantity(Quantity.ANGLE_STEP_DEG, abs(h))
        if problem:
            parser.error(f"argument {flag}: STEP {problem}")
        n = int(math.floor((b - a) / h + 1e-9)) + 1
        limit = CLI_BOUNDS[Quantity.SWEEP_POINTS]
        if n > limit.hi:
            parser.error(f"argument {flag}: {n} inclines; at most {limit.hi:g} ({limit.why})")
        setattr(namespace, self.dest, [a, b, h])


# ----------------------------------------------------------------------------- shared flags
def add_bom(p: argparse.ArgumentParser, default: Path | str = Path("bom"),
            help: str | None = None) -> None:
    """``--bom DIR``: the BOM directory (must exist)."""
    p.add_argument("--bom", type=existing_dir("BOM directory"), default=Path(default),
                   metavar="DIR", help=help or "BOM directory (default: bom/)")


def output_dir(text: str) -> Path:
    """argparse ``type`` of ``--out``: a folder :func:`check_output_dir` accepts (the path
    is returned as given, so messages show it as the user wrote it)."""
    try:
        check_output_dir(text)
    except PdwError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return Path(text)


def add_out(p: argparse.ArgumentParser, default: Path | str = Path("generated"),
            help: str | None = None) -> None:
    """``--out DIR``: where the command writes (refused at once when it is a file, a
    non-empty folder that is not a pdw output folder, or holds a file where pdw writes a
    folder: before any work)."""
    p.add_argument("--out", type=output_dir, default=Path(default), metavar="DIR",
                   help=help or "output directory (default: generated/)")


def add_jobs(p: argparse.ArgumentParser, default: int | None = None,
             help: str | None = None) -> None:
    """``--jobs N``: parallel worker processes (None: all cores)."""
    p.add_argument("--jobs", type=integer(Quantity.JOBS), default=default, metavar="N",
                   help=help or "parallel workers (default: all cores)")


def add_no_check(p: argparse.ArgumentParser, help: str) -> None:
    """``--no-check``: without the gate of ``pdw check`` (``make parts CHECK=0``)."""
    p.add_argument("--no-check", action="store_true", help=help)


def add_json(p: argparse.ArgumentParser, help: str = "print JSON") -> None:
    p.add_argument("--json", action="store_true", help=help)


def add_no_cache(p: argparse.ArgumentParser, help: str = "neither read nor write the cache"
                 ) -> None:
    p.add_argument("--no-cache", action="store_true", help=help)


def add_executor(p: argparse.ArgumentParser) -> None:
    """``--executor local|dask`` and ``--scheduler ADDR``."""
    p.add_argument("--executor", choices=EXECUTORS, default="local")
    p.add_argument("--scheduler", metavar="ADDR",
                   help="Dask scheduler address (default: a LocalCluster)")


def executor_of(args) -> Executor:
    """The executor of ``--executor``, ``--jobs`` and ``--scheduler`` (a :class:`PdwError`
    when it cannot start)."""
    try:
        return make_executor(getattr(args, "executor", "local"), getattr(args, "jobs", None),
                             getattr(args, "scheduler", None))
    except (RuntimeError, ValueError, OSError) as e:
        raise PdwError(f"cannot start the executor: {e}") from None


@contextlib.contextmanager
def side_process(args) -> Iterator[SideProcess | None]:
    """A process of its own for the work of a run that needs none of the executor's
    workers and would hold the main process's interpreter lock while the main process feeds
    them (the assembly checks, the printability, the release's files, the report's gait
    section and figures): with more than one core (``--jobs``) and the local executor; None
    (run it here) otherwise. The run's :class:`~pipeline.design.build.Design` is one object
    there for all its jobs (:class:`~pipeline.core.executors.SideProcess`). Shut down on
    leaving, its queued jobs cancelled."""
    jobs = getattr(args, "jobs", None) or os.cpu_count() or 1
    if jobs < 2 or getattr(args, "executor", "local") != "local":
        yield None
        return
    with SideProcess(resident=(Design,)) as side:
        yield side


def add_engine(p: argparse.ArgumentParser, default: str | None = "fast",
               help: str | None = None) -> None:
    """``--engine fast|reference``: the kneed walker's integration engine."""
    p.add_argument("--engine", choices=ENGINES, default=default,
                   help=help or "kneed: integration engine (default fast)")


def add_steps(p: argparse.ArgumentParser, default: int | None = None, required: bool = False,
              help: str = "number of steps") -> None:
    """``--steps N``: a number of walking steps."""
    p.add_argument("--steps", type=integer(Quantity.STEPS), default=default,
                   required=required, metavar="N", help=help)


__all__ = ["ENGINES", "EXECUTORS", "SweepAction", "add_bom", "add_engine", "add_executor",
           "add_jobs", "add_json", "add_no_cache", "add_no_check", "add_out", "add_steps",
           "assignment", "check_choices", "check_names", "executor_of", "existing_dir",
           "existing_file", "integer", "number", "output_dir", "side_process"]
