"""``pdw maps`` (stability maps), ``pdw check`` (the walking-envelope gate) and ``pdw tune``
(adjustable positions). The work is done by :mod:`pipeline.stability.maps`,
:mod:`pipeline.stability.envelope` and :mod:`pipeline.stability.tune`; :func:`run_gate` is
the gate ``pdw check`` prints and the report's verdict.

    pdw maps  [--only PARAM ...] [--jobs N] [--executor local|dask] [--scheduler ADDR]
              [--method continuation|thesis] [--legs both|outer|inner]
              [--centre design|target|nominal] [--heel-strike unilateral|bilateral]
              [--steps N] [--bom DIR] [--out DIR] [--set NAME=VALUE ...] [--no-cache]
    pdw check [--set NAME=VALUE ...] [--json] [--jobs N] [--bom DIR] [--only PARAM ...]
    pdw tune  [--objective nominal|margin] [--write] [--bom DIR] [--no-margins]
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import json
import math
import sys
from concurrent.futures import Executor, ThreadPoolExecutor
from contextlib import nullcontext
from importlib import metadata
from pathlib import Path

import numpy as np

from pipeline.cli.args import (add_bom, add_engine, add_executor, add_jobs, add_json,
                               add_no_cache, add_out, add_steps, assignment, check_choices,
                               check_names, executor_of, integer, number, side_process)
from pipeline.assembly.clearance import ClearanceReport, clearance_criteria
from pipeline.assembly.results import assembly_results
from pipeline.fabrication.printability import design_printability, not_fitting
from pipeline.core.atomic import dumps_json
from pipeline.core.bounds import Quantity
from pipeline.core.cache import digest, library_versions, sources_sha256
from pipeline.core.errors import PdwError
from pipeline.core.outputs import FolderLock, OutputSet, check_output_dir, output_folder
from pipeline.core.executors import InlineExecutor
from pipeline.core.store import Store
from pipeline.design.bom import load_bom
from pipeline.design.build import Design, compute
from pipeline.design.tolerances import default_tolerances_path, load_tolerances
from pipeline.dynamics.kneed import HeelStrike
from pipeline.model import LEG_NAMES, ParameterError, PlanarWalker, param_names, thesis_nominal
from pipeline.stability import envelope
from pipeline.stability.envelope import CheckReport, FirstHit, StoredMaps, check_design
from pipeline.stability.maps import (MAP_PARAMETERS, Centre, KneedSpec, MapCache, MapOptions,
                                     compute_maps, dumps_maps_json, incline_slopes,
                                     maps_document, requests_from_targets, stable_slopes)
from pipeline.stability.plots import map_figure_bytes
from pipeline.stability.tune import (Objective, Positions, swept_targets, tune_margin,
                                     tune_nominal, write_positions)
from pipeline.stability.disturbance import DISTURB_FILE
from pipeline.stability.disturbance import gate_rows as disturbance_gate_rows
from pipeline.stability.robust import (ROBUST_FILE, robust_criterion, robust_for_check,
                                      tune_robust)
from pipeline.strength import stress

REPO_ROOT = Path(__file__).resolve().parents[2]
MAPS_DIR = REPO_ROOT / "generated" / "maps"   # the released maps (the gate's stored maps)
GATE_STORE = "gate"          # the cache kind of stored gate results
GATE_VERSION = 1             # layout of a stored gate result (CheckReport.to_record)
# The code a gate result depends on (with the BOM, the stored results and the options).
CODE_PATTERNS = ("pipeline/**/*.py", "pipeline/report/templates/*.j2", "parts/*.py")


def design_of(bom_dir: Path) -> Design:
    """The :class:`Design` of ``bom_dir`` (exit 2 when the folder does not exist)."""
    if not Path(bom_dir).is_dir():
        raise PdwError(f"BOM directory {bom_dir} does not exist")
    return compute(Path(bom_dir), progress=False)


def _walker(design: Design, sets) -> PlanarWalker:
    """The design's planar walker with ``--set`` applied."""
    return _overridden(design.walker, sets)


def _overridden(walker: PlanarWalker, sets) -> PlanarWalker:
    """``walker`` with ``--set`` applied (exit 2 on a bad value)."""
    try:
        return walker.with_overrides(sets or [])
    except ParameterError as e:
        raise PdwError(str(e)) from None


def maps_out_dir(centre: str, heel_strike: str) -> Path:
    """The default ``--out`` of ``pdw maps``: ``generated/maps/`` for the design's maps
    (the gate's stored maps), ``generated/maps_nominal/`` for the thesis nominal's
    (``--centre nominal``), with ``_bilateral`` appended for the bilateral heel strike, so
    that a reproduction never replaces the released maps."""
    name = "maps"
    if Centre(centre) is Centre.NOMINAL:
        name += "_nominal"
    if HeelStrike(heel_strike) is HeelStrike.BILATERAL:
        name += "_bilateral"
    return MAPS_DIR.parent / name


def map_spec(args, design: Design) -> KneedSpec:
    """The maps' walker model: the design's walker (``--centre design|target``) or the
    Table 3-2 nominal (``--centre nominal``; its foot arc ±ε, ``pipeline.model``), with
    ``--set`` applied, and the heel-strike convention of ``--heel-strike`` (the
    unilateral default adds no option, so the default maps keep their cache keys)."""
    centre = Centre(getattr(args, "centre", "design"))
    base = thesis_nominal() if centre is Centre.NOMINAL else design.walker
    heel = HeelStrike(getattr(args, "heel_strike", "unilateral"))
    options = None if heel is HeelStrike.UNILATERAL else {"heel_strike": heel.value}
    return KneedSpec(_overridden(base, args.set), engine=args.engine, options=options)


def map_cache(args) -> MapCache:
    """The map cache (``.cache/pdw/maps``; none with ``--no-cache``)."""
    if getattr(args, "no_cache", False):
        return MapCache(None)
    return MapCache()


def _map_sources(args, maps_dir: Path):
    """The committed ``maps_dir/maps.json``, then the map cache, for the gate: the
    committed file first, so that the gate's margins do not depend on the local cache (its
    entries keep every digit, maps.json the written ones; a fresh clone has no cache)."""
    cache = map_cache(args)
    if getattr(args, "no_cache", False):
        return cache
    return FirstHit(StoredMaps(Path(maps_dir) / "maps.json"), cache)


def map_options(args) -> MapOptions:
    """The map options of ``--method``, ``--steps``, ``--legs``, ``--centre``,
    ``--confirm-tol`` (exit 2 when not allowed)."""
    try:
        return MapOptions(method=getattr(args, "method", "continuation"),
                          confirm_steps=args.steps, legs=getattr(args, "legs", "both"),
                          centre=getattr(args, "centre", "design"),
                          confirm_converged_tol=(MapOptions.confirm_converged_tol
                                                 if getattr(args, "confirm_tol", None) is None
                                                 else args.confirm_tol))
    except ValueError as e:
        raise PdwError(str(e)) from None


def stress_criterion(design: Design) -> envelope.Criterion:
    """The gate's stress row: :func:`pipeline.strength.stress.gate_criterion` of the design
    (the fall-load cases of ``bom/loads.yaml``, FEA results from their cache)."""
    value, limit, passed, detail = stress.gate_criterion(design)
    return envelope.stress_row(value, limit, passed, detail)


ASSEMBLY_CRITERION = "assembly interference"


def assembly_criterion(design: Design, cache: bool = True) -> envelope.Criterion:
    """The gate's interference row: no undeclared intersection and every declared fit in
    its band, at the zero pose and, between the segments, at the most bent poses of the
    gait on every required incline (:func:`pipeline.assembly.results.assembly_results`)."""
    res = assembly_results(design, cache)
    r, moving = res.interference, res.gait or ()
    hits = list(r.intersections) + [x for p in moving for x in p.intersections]
    fits = list(r.failed_fits) + [f for p in moving for f in p.fits if not f.passed]
    value = (f"{len(hits)} undeclared intersection(s), {len(fits)} fit(s) out of band "
             f"({len(r.fits)} fits, {len(moving)} gait poses)")
    detail = "; ".join([f"{x.a} x {x.b} ({x.volume_mm3:g} mm^3)" for x in hits[:3]]
                       + [f"fit {f.inner} in {f.outer}" for f in fits[:3]])
    return envelope.Criterion(ASSEMBLY_CRITERION, value, "0", not hits and not fits,
                              detail or "no interference (pdw assembly lists the pairs)",
                              envelope.Gate.ASSEMBLY)


BED_CRITERION = "parts fit the print bed"


def bed_criterion(design: Design, cache: bool = True) -> envelope.Criterion:
    """The gate's print-bed row: every printed part fits the declared printer's bed (turned
    90 deg about z if need be; :func:`pipeline.fabrication.printability.printability`)."""
    results = design_printability(design, cache)
    bad = not_fitting(results)
    bed = design.bom.printer
    limit = " x ".join(f"{1e3 * b:g}" for b in bed.bed_m) + " mm"
    return envelope.Criterion(BED_CRITERION, f"{len(results) - len(bad)}/{len(results)} parts",
                              limit, not bad, ", ".join(bad) if bad else bed.name,
                              envelope.Gate.ASSEMBLY)


def clearance_rows(design: Design, cache: bool = True) -> list[envelope.Criterion]:
    """The gate's leg and swing-foot clearance rows along the design's gait
    (:func:`pipeline.assembly.clearance.clearance_criteria`, thresholds of targets.yaml;
    they fail when the design has no gait to move the parts along)."""
    report = assembly_results(design, cache).clearance or ClearanceReport(rows=())
    return [envelope.Criterion(c.name, c.value, c.limit, c.passed, c.detail,
                               envelope.Gate.ASSEMBLY)
            for c in clearance_criteria(report, design.bom.targets)]


def robust_gate_criterion(design: Design, bom_dir: Path, out_dir: Path, executor
                          ) -> envelope.Criterion:
    """The gate's probability-of-walking row: the default ``pdw robust`` result of the
    design (the committed ``<out_dir>/robust.json`` or the cache when they match the design,
    else computed on the required inclines and cached) against ``min_walk_probability``."""
    try:
        res = robust_for_check(design, bom_dir=bom_dir, out_dir=out_dir, executor=executor)
        value, limit, passed, detail = robust_criterion(design, res, design.bom.targets)
    except ValueError as e:
        raise PdwError(str(e)) from None
    return envelope.Criterion(envelope.ROBUST_CRITERION, value, limit, passed, detail,
                              envelope.Gate.ROBUST)


def _bytes_sha256(path: Path) -> str:
    # read every time: these files change while a process runs (tune, tests), unlike the
    # sources that core.cache.file_digest memoises
    return hashlib.sha256(path.read_bytes()).hexdigest()


def gate_key(args, maps_dir: Path) -> str:
    """The key of a gate result: the bytes of every input file of ``--bom``, of the stored
    maps and robustness result the gate may reuse, the sources of ``pipeline/`` and
    ``parts/``, the numerical libraries' versions and every option that changes a row
    (``--jobs``, the executor and the scheduler do not)."""
    bom_dir, maps_dir = Path(args.bom), Path(maps_dir)
    stored = {"maps.json": maps_dir / "maps.json", ROBUST_FILE: maps_dir.parent / ROBUST_FILE,
              DISTURB_FILE: maps_dir.parent / DISTURB_FILE}
    return digest({
        "version": GATE_VERSION,
        "bom": {p.name: _bytes_sha256(p) for p in sorted(bom_dir.glob("*.yaml"))},
        "stored": {name: _bytes_sha256(p) if p.is_file() else None
                   for name, p in stored.items()},
        "code": sources_sha256(REPO_ROOT, CODE_PATTERNS),
        "versions": {**library_versions(), "numba": metadata.version("numba"),
                     "scipy": metadata.version("scipy")},
        "options": {"steps": args.steps, "confirm_tol": getattr(args, "confirm_tol", None),
                    "engine": args.engine, "incline_step": args.incline_step,
                    "no_robust": bool(getattr(args, "no_robust", False)),
                    "only": getattr(args, "only", None), "set": getattr(args, "set", None)},
    })


def run_gate(design: Design, args, maps_dir: Path, walker: PlanarWalker | None = None,
             side: Executor | None = None) -> CheckReport:
    """The walking-envelope gate, the stress verdict and the probability of walking of
    ``design`` (``walker``: its planar walker with overrides, default the design's; the
    probability belongs to the BOM's design, so it is left out with overrides or
    ``--no-robust``), with the solver options of ``args`` (:func:`add_solver_arguments`,
    :func:`add_gate_arguments`): what ``pdw check`` prints and the report's verdict.

    The result is stored under :func:`gate_key` (the ``gate`` kind of the cache; not with
    ``--no-cache``), so ``pdw parts`` followed by ``pdw report`` runs the gate once; the
    stored wall time is the one of the run that computed it. ``side``: where the work that
    needs no worker runs (:func:`~pipeline.cli.args.side_process`; default a process of
    the gate's own)."""
    def compute() -> CheckReport:
        return _compute_gate(design, args, maps_dir, walker, side)

    if getattr(args, "no_cache", False):
        return compute()
    # an entry of another layout is computed again; a report with a non-finite figure in a
    # row is kept out of the store (computed next time)
    return Store(GATE_STORE).through_json(gate_key(args, maps_dir), compute,
                                          CheckReport.to_record, CheckReport.from_record)


def _compute_gate(design: Design, args, maps_dir: Path, walker: PlanarWalker | None,
                  side: Executor | None = None) -> CheckReport:
    opts = map_options(args)
    # the probability of walking runs in a thread of its own, submitting its samples to the
    # same executor as the margin searches: the two are independent, and together they keep
    # every worker busy through each other's idle phases (the design's own walks, the
    # searches' tails, the group-sequential looks); with one worker (inline) they run one
    # after the other. Leaving the block shuts the workers down first, so a failed search
    # does not wait for the sampling.
    # The assembly (its zero-pose interference, the gait poses and the clearances, about
    # 8 s for an edited design) and the printability need none of the executor's workers
    # either: they run in ``side``, a process of its own (:func:`side_process`), so that
    # they do not hold this process's interpreter lock while its threads find the design's
    # own gaits and feed the workers; in a thread alongside when there is none. The rows
    # are made here from their results. A failed search waits for them to finish.
    only = getattr(args, "only", None)
    cache = not getattr(args, "no_cache", False)
    err = np.geterr()
    with (nullcontext(side) if side is not None else side_process(args)) as side, \
            ThreadPoolExecutor(max_workers=3) as alongside, executor_of(args) as ex:
        elsewhere = side if side is not None else alongside
        assembly = None if only else elsewhere.submit(
            functools.partial(_in_errstate, err, assembly_results), design, cache)
        printability = None if only else elsewhere.submit(
            functools.partial(_in_errstate, err, design_printability), design, cache)
        # the stress verdict (the cached unit-load solutions scaled, a few seconds) needs no
        # worker either: alongside, instead of before the design's walks and the searches
        stress = alongside.submit(functools.partial(_in_errstate, err, stress_criterion),
                                  design)
        robust = None
        if not getattr(args, "set", None) and not getattr(args, "no_robust", False):
            bom_dir, out_dir = Path(args.bom), Path(maps_dir).parent
            if isinstance(ex, InlineExecutor):
                robust = robust_gate_criterion(design, bom_dir, out_dir, ex)
            else:
                robust = alongside.submit(
                    functools.partial(_in_errstate, err, robust_gate_criterion),
                    design, bom_dir, out_dir, ex)
        try:
            report = check_design(walker or design.walker, design.bom.targets, options=opts,
                                  engine=args.engine, cache=_map_sources(args, maps_dir),
                                  executor=ex, check_step_deg=args.incline_step,
                                  only=only, stress=stress, robust=robust)
        except ValueError as e:
            raise PdwError(str(e)) from None
        if not only and not getattr(args, "set", None):
            report.criteria += disturbance_gate_rows(design, Path(maps_dir).parent, ex)
        if assembly is not None:    # kept as this process's, for the rows below
            assembly_results.put(assembly.result(), design, cache)
            design_printability.put(printability.result(), design, cache)
    if not only:
        report.criteria.append(assembly_criterion(design, cache))
        report.criteria += clearance_rows(design, cache)
        report.criteria.append(bed_criterion(design, cache))
    return report


def _in_errstate(err: dict, fn, *a, **k):
    """``fn(*a, **k)`` under numpy's floating-point error handling ``err``
    (``np.geterr()`` of the caller): a new thread starts with numpy's defaults, not with its
    caller's (a module-level function, so a partial of it goes to another process too)."""
    with np.errstate(**err):
        return fn(*a, **k)


def add_solver_arguments(p: argparse.ArgumentParser, jobs_default=None) -> None:
    """``--jobs``, ``--steps``, ``--confirm-tol``, ``--engine``, ``--no-cache``."""
    add_jobs(p, jobs_default)
    add_steps(p, default=30, help="steps of the confirming forward walk (default 30)")
    p.add_argument("--confirm-tol", type=number(Quantity.TOLERANCE), default=None,
                   metavar="TOL",
                   help="the confirming walk stops early once back within TOL of the fixed "
                        "point and contracting (default 1e-4: the 1e-3 relative perturbation, "
                        "up to 5e-3 in the rates, decayed 10- to 50-fold, where the map is "
                        "linear; 0: always walk all steps)")
    add_engine(p)
    add_no_cache(p, help="neither read nor write the caches (.cache/pdw: parts, maps, gate "
                         "results)")


def add_gate_arguments(p: argparse.ArgumentParser) -> None:
    """``--incline-step`` of the gate's margin search."""
    p.add_argument("--incline-step", type=number(Quantity.ANGLE_STEP_DEG), default=0.5,
                   metavar="DEG", help="incline spacing of the margin search (default 0.5 deg)")
    p.add_argument("--no-robust", action="store_true",
                   help="leave out the probability of walking under the BOM's tolerances "
                        "(pdw robust; reused from generated/robust.json when it matches)")


def _common(p: argparse.ArgumentParser) -> None:
    add_bom(p, REPO_ROOT / "bom")
    p.add_argument("--set", action="append", type=assignment(), metavar="NAME=VALUE",
                   help="override a planar parameter of the design (repeatable)")
    add_solver_arguments(p)
    p.add_argument("--only", nargs="+", metavar="PARAM", help="only these parameters")


def check_cheap_arguments(args) -> None:
    """The names of ``--set`` and ``--only`` (did-you-mean), from the BOM's YAML alone:
    before the design is built, the stress is solved or a gait is searched."""
    check_names("--set", getattr(args, "set", None), param_names())
    only = getattr(args, "only", None)
    if only:
        targets = load_bom(Path(args.bom)).targets
        mapped = [n for n in MAP_PARAMETERS if n in targets.parameters
                  and targets.parameters[n].range is not None and targets.parameters[n].step]
        check_choices("--only", only, mapped, "mapped parameter")


def register(sub) -> None:
    p = sub.add_parser("maps", help="stability maps: each swept parameter x the incline",
                       description="One map per swept parameter of bom/targets.yaml: cells "
                                   "walk (green) or fail (red), max|lambda|, step length, "
                                   "speed; writes <out>/<param>.png and <out>/maps.json.")
    _common(p)
    add_executor(p)
    p.add_argument("--method", choices=("continuation", "thesis"), default="continuation",
                   help="continuation (default) or the thesis's walk from Table 3-1")
    p.add_argument("--legs", choices=("both", "outer", "inner"), default="both",
                   help="which legs a leg parameter moves (default both, by the same amount)")
    p.add_argument("--centre", choices=[c.value for c in Centre], default="design",
                   help="design (default): the design's walker, each axis centred on its "
                        "value; target: the design's walker on the Table 3-2 range; nominal: "
                        "the Table 3-2 nominal walker (foot arc +-eps) on the Table 3-2 "
                        "range through its nominal value, as the thesis's figures 3-3 to 3-14")
    p.add_argument("--heel-strike", choices=[h.value for h in HeelStrike],
                   default=HeelStrike.UNILATERAL.value,
                   help="unilateral (default; the ground only pushes) or bilateral (the "
                        "thesis's DAE: the trailing foot's constraint stays through the "
                        "impact); docs/kneed_model.md")
    add_out(p, MAPS_DIR,
            help="output directory (default: generated/maps/; generated/maps_nominal/ with "
                 "--centre nominal; _bilateral appended with --heel-strike bilateral)")
    p.set_defaults(out=None)
    p.set_defaults(func=cmd_maps)

    c = sub.add_parser("check", help="the walking-envelope gate: gaits on the required "
                                     "inclines, parameter margins, stress; exit 1 on failure",
                       description="Design parameters fresh from the BOM; exits 1 naming "
                                   "every failed criterion.")
    _common(c)
    add_json(c)
    c.add_argument("--maps", type=Path, default=REPO_ROOT / "generated" / "maps", metavar="DIR",
                   help="also take margins from DIR/maps.json where its maps match the "
                        "design and engine exactly (default generated/maps)")
    add_gate_arguments(c)
    c.set_defaults(func=cmd_check)

    t = sub.add_parser("tune", help="move the adjustable positions towards the targets",
                       description="Adjust the BOM's adjustable positions within their "
                                   "limits; writes bom/assembly.yaml only with --write.")
    add_bom(t, REPO_ROOT / "bom")
    t.add_argument("--objective", choices=[o.value for o in Objective], default="nominal",
                   help="nominal: towards the Table 3-2 nominal; margin: the largest smallest "
                        "margin; robust: the largest P(walk) under the BOM's tolerances "
                        "(common random numbers, --samples per candidate)")
    t.add_argument("--samples", type=integer(Quantity.SAMPLES), default=64, metavar="N",
                   help="robust objective: samples per candidate (default 64)")
    t.add_argument("--write", action="store_true", help="write the new positions into the BOM")
    t.add_argument("--no-margins", action="store_true",
                   help="do not compute the margins before/after (faster)")
    t.add_argument("--max-evals", type=integer(Quantity.EVALUATIONS), default=20, metavar="N",
                   help="margin and robust objectives: evaluations")
    add_json(t)
    t.set_defaults(func=cmd_tune, jobs=None, steps=30, engine="fast", only=None, set=None,
                   no_cache=False)


# ----------------------------------------------------------------------------- maps
def _heel_strike_of(spec: KneedSpec) -> HeelStrike:
    return HeelStrike(spec.options.get("heel_strike", HeelStrike.UNILATERAL))


def _map_title(result, spec: KneedSpec) -> str | None:
    """The PNG's title of a map that is not the design's (None: the default title)."""
    heel = _heel_strike_of(spec)
    if result.options.centre is not Centre.NOMINAL and heel is HeelStrike.UNILATERAL:
        return None
    who = ("Table 3-2 nominal walker" if result.options.centre is Centre.NOMINAL
           else "design walker")
    n = int(result.walk_mask().sum())
    return (f"stability map: {result.name} ({who}, {heel.value} heel strike, "
            f"{result.options.method.value}; {n}/{result.walk_mask().size} cells walk)")


def _walking_interval_deg(result) -> tuple[float, float] | None:
    """(gentlest, steepest) walking incline [deg] of the map's design column (the thesis
    nominal's own stable range in a nominal-centred map: the band and the marker of its
    PNG), or None when it never walks."""
    walks = result.walk_mask()[result.axis.design_index]
    deg = [math.degrees(s) for s, w in zip(result.slopes, walks) if w]
    return (max(deg), min(deg)) if deg else None


def _walker_note(spec: KneedSpec, opts: MapOptions) -> dict | None:
    """``maps.json``'s ``walker`` entry of a map set that is not the design's (None for the
    design's, whose file stays as it was)."""
    heel = _heel_strike_of(spec)
    if opts.centre is not Centre.NOMINAL and heel is HeelStrike.UNILATERAL:
        return None
    w = spec.walker
    return {"walker": ("thesis Table 3-2 nominal" if opts.centre is Centre.NOMINAL
                       else "design"),
            "heel_strike": heel.value,
            "foot_arc_rad": {l: float(w.leg(l).foot_arc) for l in LEG_NAMES},
            "parameters": w.to_flat()}


def cmd_maps(args) -> int:
    check_cheap_arguments(args)
    opts = map_options(args)
    out = Path(args.out) if args.out is not None else maps_out_dir(opts.centre,
                                                                   args.heel_strike)
    check_output_dir(out)   # the default folder is checked before any work, as --out is
    design = design_of(args.bom)
    targets = design.bom.targets
    spec = map_spec(args, design)
    seeds = None
    if opts.centre is Centre.NOMINAL:
        # the required walking interval is the design's: seed where the nominal walks
        seeds = stable_slopes(spec, incline_slopes(targets)) or None
    try:
        reqs = requests_from_targets(spec, targets, opts, args.only, seed_slopes=seeds)
    except ValueError as e:
        raise PdwError(str(e)) from None
    with executor_of(args) as ex:
        res = compute_maps(spec, reqs, opts, executor=ex, cache=map_cache(args),
                           progress=sys.stderr.isatty())
    outputs = OutputSet(out)
    for name, r in res.items():
        band = (targets.walk_incline_deg if opts.centre is not Centre.NOMINAL
                else _walking_interval_deg(r))
        outputs.put_bytes(f"{name}.png", map_figure_bytes(r, band, title=_map_title(r, spec)))
    doc_path = out / "maps.json"
    doc = maps_document(res, targets)
    walker_note = _walker_note(spec, opts)
    if walker_note is not None:
        doc["walker"] = walker_note
    # the PNGs and maps.json are one transaction; the lock is held from reading the old
    # maps.json (whose maps this run did not recompute are kept) to the commit
    with FolderLock(output_folder(out)[0]):
        if args.only and doc_path.is_file():
            try:
                old = json.loads(doc_path.read_text())
                merged = dict(old.get("maps", {}))
                merged.update(doc["maps"])
                doc["maps"] = merged
            except ValueError:
                pass
        outputs.put_text("maps.json", dumps_maps_json(doc))
        outputs.commit()
    for name, r in res.items():
        n = int(r.walk_mask().sum())
        print(f"{name:5s}: {n:5d}/{r.walk_mask().size} cells walk"
              f"{' (cached)' if r.cached else f' ({r.seconds:.1f} s)'} -> {out / (name + '.png')}")
    print(f"maps.json -> {doc_path}")
    return 0


# ----------------------------------------------------------------------------- check
def cmd_check(args) -> int:
    check_cheap_arguments(args)
    design = design_of(args.bom)
    report = run_gate(design, args, args.maps, _walker(design, args.set))
    if args.json:
        print(dumps_json(report.to_dict()), end="")
    else:
        print(report.table())
        print(f"({report.seconds:.1f} s" + ("; the stored result of that run)" if report.stored
                                            else ")"))
    if report.failed:
        print("pdw check FAILED: " + "; ".join(c.name for c in report.failed), file=sys.stderr)
        return 1
    return 0


# ----------------------------------------------------------------------------- tune
def _param_rows(before, after, targets) -> list[str]:
    rows = [f"{'parameter':12s} {'nominal':>10s} {'before':>10s} {'after':>10s}"]
    for name, nom, _w in swept_targets(targets):
        if name in ("M", "I_H", "g"):
            rows.append(f"{name:12s} {nom:10.5g} {getattr(before, name):10.5g} "
                        f"{getattr(after, name):10.5g}")
            continue
        for leg in LEG_NAMES:
            b, a = getattr(before.leg(leg), name), getattr(after.leg(leg), name)
            rows.append(f"{leg + '.' + name:12s} {nom:10.5g} {b:10.5g} {a:10.5g}")
    return rows


def cmd_tune(args) -> int:
    design = design_of(args.bom)
    targets = design.bom.targets
    if not Positions(design).adj:
        raise PdwError("the BOM declares no adjustable positions")
    opts = map_options(args)

    def margins(w):
        return check_design(w, targets, options=opts, cache=map_cache(args)).margins

    objective = Objective(args.objective)
    if objective is Objective.NOMINAL:
        res = tune_nominal(design)
    elif objective is Objective.ROBUST:
        tolerances = load_tolerances(default_tolerances_path(args.bom), design.bom)
        with executor_of(args) as ex:
            res = tune_robust(design, tolerances, samples=args.samples,
                              max_evals=args.max_evals, executor=ex)
    else:
        def score(w):
            return min((m.share for m in margins(w)), default=0.0)
        res = tune_margin(design, score, max_evals=args.max_evals)
    lines = [f"objective {res.objective.value}: cost {res.cost_before:.6g} -> {res.cost_after:.6g}",
             "", "positions [mm] (coordinate along the adjustable direction):"]
    for a, old, new in res.moves_mm():
        lines.append(f"  {a.segment.value:12s} {a.label:24s} {old:8.1f} -> {new:8.1f} "
                     f"({new - old:+.1f})  [{a.min_m * 1e3:g}, {a.max_m * 1e3:g}]")
    lines += ["", *_param_rows(res.walker_before, res.walker_after, targets)]
    mb = ma = None
    if not args.no_margins:
        mb, ma = margins(res.walker_before), margins(res.walker_after)
        lines += ["", "margins (share of range): before -> after"]
        for b, a in zip(mb, ma):
            lines.append(f"  {b.parameter:5s} {100 * b.share:6.3g}% -> {100 * a.share:6.3g}%")
    if args.write:
        path = write_positions(args.bom, res)
        lines.append(f"\nwrote {path}")
    else:
        lines.append("\n(not written: use --write)")
    if args.json:
        print(dumps_json({
            "objective": res.objective.value, "cost_before": res.cost_before,
            "cost_after": res.cost_after,
            "moves_mm": [{"segment": a.segment.value, "index": a.index, "label": a.label,
                          "before": o, "after": n} for a, o, n in res.moves_mm()],
            "params_before": res.walker_before.to_flat(),
            "params_after": res.walker_after.to_flat(),
            "margins_before": None if mb is None else [m.to_dict() for m in mb],
            "margins_after": None if ma is None else [m.to_dict() for m in ma],
            "written": bool(args.write)}), end="")
    else:
        print("\n".join(lines))
    return 0
