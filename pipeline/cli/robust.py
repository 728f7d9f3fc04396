"""``pdw robust``: will the robot as printed walk? The BOM's tolerances through the real
pipeline (:mod:`pipeline.design.tolerances`, :mod:`pipeline.stability.robust`).

    pdw robust [--samples N] [--seed S] [--inclines-deg D ...] [--sigma NAME=VALUE ...]
               [--no-bom-tolerances] [--tolerances FILE] [--jobs N] [--executor local|dask]
               [--scheduler ADDR] [--steps N] [--engine fast|reference] [--no-cache]
               [--bom DIR] [--out DIR] [--json]
"""

from __future__ import annotations

import sys
from pathlib import Path

from pipeline.cli.args import (add_bom, add_engine, add_executor, add_jobs, add_json,
                               add_no_cache, add_out, add_steps, assignment, executor_of,
                               existing_file, integer, number)
from pipeline.core.atomic import dumps_json
from pipeline.core.bounds import Quantity
from pipeline.core.errors import PdwError
from pipeline.core.store import Store
from pipeline.design.bom import load_bom
from pipeline.design.build import compute
from pipeline.design.tolerances import (default_tolerances_path, load_tolerances, parse_sigma,
                                        tolerance_model)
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
    add_bom(p, REPO_ROOT / "bom")
    add_out(p, REPO_ROOT / "generated",
            help="where robust.json and robust.png go (default: generated/)")
    p.add_argument("--tolerances", type=existing_file("tolerances file"), default=None,
                   metavar="FILE", help="tolerances file (default: <bom>/tolerances.yaml)")
    p.add_argument("--samples", type=integer(Quantity.SAMPLES), default=DEFAULT_SAMPLES,
                   metavar="N", help=f"number of sampled robots (default {DEFAULT_SAMPLES})")
    p.add_argument("--seed", type=integer(Quantity.SEED), default=DEFAULT_SEED, metavar="S",
                   help=f"seed of the Latin hypercube (default {DEFAULT_SEED})")
    p.add_argument("--inclines-deg", type=number(Quantity.SLOPE_DEG), nargs="+", metavar="D",
                   help="inclines to report [deg, downhill negative] (default: the required "
                        "interval of targets.yaml widened by 1.5 deg each side, every 0.5 "
                        "deg); the required inclines are always added")
    p.add_argument("--sigma", action="append", type=assignment("--sigma"), metavar="NAME=VALUE",
                   help="also a normal perturbation of standard deviation VALUE (SI) on a "
                        "planar parameter by its --set name (m_U: both legs with one draw, "
                        "outer.m_U: one leg); repeatable")
    p.add_argument("--no-bom-tolerances", action="store_true",
                   help="sample only the --sigma perturbations, not the BOM's tolerances")
    add_jobs(p)
    add_executor(p)
    add_steps(p, default=MapOptions.confirm_steps,
              help="steps of the confirming forward walk (default 30, as the maps)")
    add_engine(p)
    add_no_cache(p, help="neither read nor write the cache (.cache/pdw/robust) nor reuse "
                         "<out>/robust.json")
    add_json(p, help="print robust.json")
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
    try:
        sigma = parse_sigma(args.sigma or [])
    except ValueError as e:
        raise PdwError(str(e)) from None
    tolerances = None
    if not args.no_bom_tolerances:   # validated before the (slower) build of the design
        path = args.tolerances or default_tolerances_path(args.bom)
        tolerances = load_tolerances(path, load_bom(Path(args.bom)))
    design = compute(Path(args.bom), progress=False)
    model = tolerance_model(design, tolerances, sigma)
    out = Path(args.out)
    store = Store("robust", root=None if args.no_cache else True)
    with executor_of(args) as ex:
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
