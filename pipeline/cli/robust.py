"""``pdw robust``: will the robot as printed walk? The BOM's tolerances through the real
pipeline (:mod:`pipeline.design.tolerances`, :mod:`pipeline.stability.robust`).

    pdw robust [--samples N] [--seed S] [--inclines-deg D ...] [--sigma NAME=VALUE ...]
               [--no-bom-tolerances] [--tolerances FILE] [--jobs N] [--executor local|dask]
               [--scheduler ADDR] [--steps N] [--engine fast|reference] [--no-cache]
               [--bom DIR] [--out DIR] [--json]
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from pipeline.core.atomic import dumps_json
from pipeline.core.errors import PdwError
from pipeline.core.outputs import check_output_dir
from pipeline.core.store import Store
from pipeline.design.bom import load_bom
from pipeline.design.build import compute
from pipeline.design.tolerances import (default_tolerances_path, load_tolerances, parse_sigma,
                                        tolerance_model)
from pipeline.core.executors import make_executor
from pipeline.stability.maps import MapOptions
from pipeline.stability.robust import (DEFAULT_SAMPLES, DEFAULT_SEED, ROBUST_FILE, ROBUST_PNG,
                                       RobustOptions, run_robust, summary_lines, write_robust)

REPO_ROOT = Path(__file__).resolve().parents[2]


def register(sub) -> None:
    p = sub.add_parser(
        "robust", help="P(walk) of the robot as printed under the BOM's tolerances, and "
                       "which parts to weigh first",
        description="Samples the tolerances of <bom>/tolerances.yaml (masses, printed walls "
                    "and infill, filament, adjustable positions, segment lengths, feet, knee "
                    "stops) on a seeded Latin hypercube, classifies each sampled robot at "
                    "each incline as a stability-map cell is, and reports P(walk) per incline "
                    "with a 95 % interval, P(walk on every required incline) and the "
                    "weigh-first list (RBD-FAST indices). Writes <out>/robust.json and "
                    "<out>/robust.png.")
    p.add_argument("--bom", type=Path, default=REPO_ROOT / "bom", metavar="DIR",
                   help="BOM directory (default: bom/)")
    p.add_argument("--out", type=Path, default=REPO_ROOT / "generated", metavar="DIR",
                   help="where robust.json and robust.png go (default: generated/)")
    p.add_argument("--tolerances", type=Path, default=None, metavar="FILE",
                   help="tolerances file (default: <bom>/tolerances.yaml)")
    p.add_argument("--samples", type=int, default=DEFAULT_SAMPLES, metavar="N",
                   help=f"number of sampled robots (default {DEFAULT_SAMPLES})")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, metavar="S",
                   help=f"seed of the Latin hypercube (default {DEFAULT_SEED})")
    p.add_argument("--inclines-deg", type=float, nargs="+", metavar="D",
                   help="inclines to report [deg, downhill negative] (default: the required "
                        "interval of targets.yaml widened by 1.5 deg each side, every 0.5 "
                        "deg); the required inclines are always added")
    p.add_argument("--sigma", action="append", metavar="NAME=VALUE",
                   help="also a normal perturbation of standard deviation VALUE (SI) on a "
                        "planar parameter by its --set name (m_U: both legs with one draw, "
                        "outer.m_U: one leg); repeatable")
    p.add_argument("--no-bom-tolerances", action="store_true",
                   help="sample only the --sigma perturbations, not the BOM's tolerances")
    p.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="parallel workers (default: all cores)")
    p.add_argument("--executor", choices=("local", "dask"), default="local")
    p.add_argument("--scheduler", metavar="ADDR",
                   help="Dask scheduler address (default: a LocalCluster)")
    p.add_argument("--steps", type=int, default=MapOptions.confirm_steps, metavar="N",
                   help="steps of the confirming forward walk (default 30, as the maps)")
    p.add_argument("--engine", choices=("fast", "reference"), default="fast")
    p.add_argument("--no-cache", action="store_true",
                   help="neither read nor write the cache (.cache/pdw/robust) nor reuse "
                        "<out>/robust.json")
    p.add_argument("--json", action="store_true", help="print robust.json")
    p.set_defaults(func=cmd_robust)


def _options(args) -> RobustOptions:
    try:
        return RobustOptions(samples=args.samples, seed=args.seed,
                             inclines_deg=None if args.inclines_deg is None
                             else tuple(args.inclines_deg),
                             map_options=MapOptions(confirm_steps=args.steps),
                             engine=args.engine)
    except ValueError as e:
        raise PdwError(str(e)) from None


def cmd_robust(args) -> int:
    opts = _options(args)
    jobs = args.jobs if args.jobs is not None else (os.cpu_count() or 1)
    if jobs < 1:
        raise PdwError(f"--jobs must be >= 1, got {args.jobs}")
    try:
        sigma = parse_sigma(args.sigma or [])
    except ValueError as e:
        raise PdwError(str(e)) from None
    if not Path(args.bom).is_dir():
        raise PdwError(f"BOM directory {args.bom} does not exist")
    check_output_dir(args.out)
    tolerances = None
    if not args.no_bom_tolerances:   # validated before the (slower) build of the design
        path = args.tolerances or default_tolerances_path(args.bom)
        tolerances = load_tolerances(path, load_bom(Path(args.bom)))
    design = compute(Path(args.bom), progress=False)
    model = tolerance_model(design, tolerances, sigma)
    out = Path(args.out)
    store = Store("robust", root=None if args.no_cache else True)
    try:
        executor = make_executor(args.executor, jobs, args.scheduler)
    except (RuntimeError, ValueError, OSError) as e:
        raise PdwError(f"cannot start the executor: {e}") from None
    with executor as ex:
        result = run_robust(model, design.bom.targets, opts, executor=ex, store=store,
                            committed=None if args.no_cache else out / ROBUST_FILE,
                            progress=sys.stderr.isatty())
    write_robust(out, result)
    if args.json:
        print(dumps_json(result.doc), end="")
    else:
        print("\n".join(summary_lines(result.doc)))
        how = "cached" if result.cached else f"{result.seconds:.1f} s"
        print(f"\n({how}) -> {out / ROBUST_FILE}, {out / ROBUST_PNG}")
    return 0


__all__ = ["cmd_robust", "register"]
