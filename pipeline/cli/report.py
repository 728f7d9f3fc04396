"""``pdw report``: the design report (generated/report.html, report.md, report_data.json).

    pdw report [--bom DIR] [--out DIR] [--maps DIR] [--build] [--no-gait] [--no-thumbnails]
               [--gait-step DEG] [--jobs N] [--steps N] [--engine fast|reference]
               [--incline-step DEG] [--no-cache]

Computes the design, the gate (the same :func:`pipeline.cli.maps.run_gate` as ``pdw check``,
so both give the same verdict) and the design's gait against incline; reads the stored
results of ``pdw maps``, ``pdw compare3d`` and ``pdw stress`` (saying when they are stale
or missing); hands them to :mod:`pipeline.report.render`.
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import Future
from pathlib import Path

from pipeline.assembly.clearance import ClearanceReport
from pipeline.assembly.interference import INTERFERENCE_VOLUME_MM3, InterferenceReport
from pipeline.assembly.motion import required_inclines_deg
from pipeline.assembly.results import assembly_results
from pipeline.assembly.scene import MID_SWING_PHASE, SCENE_STANCE
from pipeline.fabrication.printability import design_printability
from pipeline.cli.args import add_bom, add_no_check, add_out, number
from pipeline.cli.maps import (add_gate_arguments, add_solver_arguments, design_of, map_cache,
                               map_options, run_gate)
from pipeline.core.atomic import dumps_json
from pipeline.core.bounds import Quantity
from pipeline.core.errors import PdwError
from pipeline.core.executors import SideProcess
from pipeline.core.outputs import reading
from pipeline.design.build import Design, build
from pipeline.report.figures import FigureCache
from pipeline.report.inputs import (AssemblyInputs, NotAvailable, RenderedGait, ReportInputs,
                                    ReportTable, provenance, read_disturbance, read_previous,
                                    read_robust, read_stress, release_of, stale_generated)
from pipeline.report.render import Report, write_report
from pipeline.report.sections import assembly as assembly_section
from pipeline.report.sections import gait as gait_section
from pipeline.sim3d import compare3d
from pipeline.stability.envelope import GATE_NOT_RUN, CheckReport, stored_maps
from pipeline.stability.sweep import SWEEP_CONFIRM_STEPS, GaitSweep, gait_sweep

REPO_ROOT = Path(__file__).resolve().parents[2]
WALK_STEPS = 8   # steps of each recorded walk of the gait section
# the options of `pdw report` that another command writing the report hands on to it
SHARED_OPTIONS = ("bom", "out", "no_check", "jobs", "steps", "confirm_tol", "engine",
                  "no_cache", "incline_step", "no_robust")


def register(sub) -> None:
    p = sub.add_parser("report", help="write the design report (generated/report.html, .md)",
                       description="Verdict (the gate of `pdw check`), what changed since the "
                                   "previous report, BOM, segments and parameters, stability "
                                   "(stored maps, margins, design gait), the stored 3D and "
                                   "stress results, parts and provenance, as one self-contained "
                                   "HTML file and a Markdown file.")
    add_bom(p, REPO_ROOT / "bom")
    add_out(p, REPO_ROOT / "generated",
            help="generated/ directory to report on and write into")
    p.add_argument("--maps", type=Path, default=None, metavar="DIR",
                   help="maps directory (default: OUT/maps)")
    p.add_argument("--build", action="store_true",
                   help="build and release the parts first, without the gate "
                        "(`pdw parts --no-check`)")
    add_no_check(p, help="do not run the gate: the verdict says the design was not checked "
                         "(what `make parts CHECK=0` writes)")
    p.add_argument("--no-gait", action="store_true", help="skip the gait sweep and walk plots")
    p.add_argument("--no-thumbnails", action="store_true", help="skip rendering part thumbnails")
    p.add_argument("--gait-step", type=number(Quantity.ANGLE_STEP_DEG), default=1.0,
                   metavar="DEG",
                   help="incline spacing of the design-gait sweep (default 1 deg; at most "
                        "0.5 deg on the required inclines)")
    add_solver_arguments(p)
    add_gate_arguments(p)
    p.set_defaults(func=cmd_report)


def design_gait(walker, targets, gait_step: float, no_gait: bool = False
                ) -> GaitSweep | NotAvailable:
    """The report's gait sweep of ``walker`` (``--gait-step``; NotAvailable with
    ``--no-gait`` or when it fails)."""
    if no_gait:
        return NotAvailable("gait section disabled (--no-gait)")
    try:
        return gait_sweep(walker, targets, gait_step, walk_steps=WALK_STEPS)
    except (ArithmeticError, ValueError) as e:
        return NotAvailable(f"gait computation failed: {e}")


def rendered_gait(walker, targets, gait_step: float, no_gait: bool = False) -> RenderedGait:
    """The gait section of :func:`design_gait` rendered (plain data and PNG bytes: what a
    process of its own hands back, :func:`gait_ahead`)."""
    return gait_section.rendered(design_gait(walker, targets, gait_step, no_gait))


def gait_ahead(design: Design, args, side: SideProcess | None) -> Future:
    """The report's gait section of ``design`` with the options of ``args``, rendered in
    ``side`` (a process of its own: it needs nothing of the gate, and the gate leaves a core
    idle while it finds its own first gaits), or here when ``side`` is None."""
    inputs = (design.walker, design.bom.targets, args.gait_step, args.no_gait)
    if side is not None:
        return side.submit(rendered_gait, *inputs)
    done: Future = Future()
    done.set_result(rendered_gait(*inputs))
    return done


def draw_assembly_figure(design: Design, cache: bool = True) -> None:
    """Draw the report's picture of the assembled robot into the figure cache (the
    assembly section reads it back; nothing without a gait)."""
    glb = assembly_results(design, cache).glb
    if glb is not None:
        assembly_section.figure(glb, FigureCache(True))


def figures_ahead(design: Design, args, side: SideProcess | None) -> Future | None:
    """The report's figures that need nothing of the gate (the assembled robot), drawn into
    the figure cache in ``side`` while the gate runs; None (drawn by the report as it
    renders) without a side process or a cache."""
    if side is None or args.no_cache:
        return None
    return side.submit(draw_assembly_figure, design, True)


def inputs_of(design: Design, args, out_dir: Path, maps_dir: Path,
              check: CheckReport | None = None,
              gait: RenderedGait | None = None) -> ReportInputs:
    """The report's inputs: the gate (``check``, else :func:`run_gate`), the gait sweep
    (``gait`` when it was rendered ahead, else computed unless ``--no-gait``), the stored
    maps, 3D comparison and stress results of ``out_dir``, the previous report."""
    if args.no_check:
        check = CheckReport([GATE_NOT_RUN])
    elif check is None:
        check = run_gate(design, args, maps_dir)
    targets = design.bom.targets
    try:
        maps = stored_maps(design.walker, targets, map_options(args), map_cache(args),
                           maps_dir, args.engine)
    except ValueError as e:
        raise PdwError(str(e)) from None
    sweep = gait if gait is not None else \
        design_gait(design.walker, targets, args.gait_step, args.no_gait)
    comparison = compare3d.load(out_dir, design)
    if isinstance(comparison, str):
        comparison = NotAvailable(comparison)
    settings = {"gait sweep": "off" if args.no_gait else
                f"{args.gait_step:g} deg apart, {SWEEP_CONFIRM_STEPS}-step confirming walks, "
                f"{WALK_STEPS}-step recorded walks",
                "gate": f"engine {args.engine}, {args.steps}-step confirming walks, margins "
                        f"searched {args.incline_step:g} deg apart"}
    return ReportInputs(design=design, check=check, maps=maps, sweep=sweep,
                        comparison=comparison, stress=read_stress(out_dir),
                        robust=read_robust(design, out_dir, Path(args.bom)),
                        disturbance=read_disturbance(design, out_dir),
                        previous=read_previous(out_dir),
                        provenance=provenance(design, out_dir, maps_dir, settings),
                        stale_generated=stale_generated(design, out_dir),
                        thumbnails=not args.no_thumbnails,
                        release=release_of(design, out_dir), checked=not args.no_check,
                        figures=FigureCache(None if args.no_cache else True),
                        assembly=assembly_inputs(design, not args.no_cache))


def assembly_inputs(design: Design, cache: bool = True) -> AssemblyInputs:
    """The assembly section: the assembled robot at its gait (the release's
    ``assembly.glb``) and its check tables (:func:`assembly_results`)."""
    res = assembly_results(design, cache)
    incline = required_inclines_deg(design.bom.targets)[0]
    tables = interference_tables(res.interference)
    if res.glb is None:
        glb = NotAvailable(res.no_gait or "no gait")
    else:
        glb = res.glb
        tables += clearance_tables(res.clearance)
    return AssemblyInputs(glb=glb, pose=f"{incline:g} deg incline, {SCENE_STANCE} leg in "
                                        f"stance, phase {MID_SWING_PHASE:g} of the step",
                          tables=tables + printability_tables(design, cache))


def interference_tables(r: InterferenceReport) -> tuple[ReportTable, ...]:
    """The report's interference and fit tables (zero pose)."""
    fits = ReportTable(
        "fits", "Declared fits (diametral clearance, mm; negative: an interference)",
        ("inner", "outer", "kind", "clearance mm", "band mm", "ok"),
        tuple({"inner": f.inner, "outer": f.outer, "kind": f.kind.value,
               "clearance mm": "no contact" if f.clearance_mm is None else f.clearance_mm,
               "band mm": f"{f.band_mm[0]:+.2f} ... {f.band_mm[1]:+.2f}", "ok": f.passed}
              for f in r.fits),
        "bearings in their printed seats, shafts pressed, slipping or in bought bores "
        "(bom/assembly.yaml fits:)")
    pairs = ReportTable(
        "interference", f"Undeclared intersections at the zero pose ({r.solids} solids, "
                        f"{r.pairs_checked} pairs with overlapping bounds)",
        ("part A", "part B", "volume mm^3"),
        tuple({"part A": x.a, "part B": x.b, "volume mm^3": x.volume_mm3}
              for x in r.intersections),
        f"more than {INTERFERENCE_VOLUME_MM3:g} mm^3 in common")
    return fits, pairs


def printability_tables(design: Design, cache: bool = True) -> tuple[ReportTable, ...]:
    """The report's printability table (:func:`design_printability`, ``pdw print``)."""
    rows = []
    for name, r in sorted(design_printability(design, cache).items()):
        w = r.walls
        rows.append({"part": name, "profile": r.profile, "copies": r.quantity,
                     "fits bed": r.fits, "overhang mm^2": round(r.overhang_mm2, 1),
                     "thinnest wall mm": None if w.thinnest_mm is None else
                     round(w.thinnest_mm, 2),
                     "thin walls": len(w.thin),
                     "filament g": round(1e3 * r.total.mass_kg, 1),
                     "filament m": round(r.total.length_m, 2),
                     "rough time h": round(r.total.rough_time_s / 3600.0, 2)})
    p = design.bom.printer
    note = (f"{p.name}; overhang: area steeper than 45 deg from vertical, off the bed (needs "
            "support); thin: below two line widths (sides) or one layer (skins); time: rough "
            "(extruded volume / line width x layer height x speed; a slicer's estimate is "
            "longer); the slicer projects are generated/print/*.3mf")
    return (ReportTable("printability", "Printability of the printed parts",
                        ("part", "profile", "copies", "fits bed", "overhang mm^2",
                         "thinnest wall mm", "thin walls", "filament g", "filament m",
                         "rough time h"), tuple(rows), note),)


def clearance_tables(r: ClearanceReport) -> tuple[ReportTable, ...]:
    """The report's gait-clearance table."""
    rows = tuple({"incline deg": row.incline_deg,
                  "legs mm": row.leg.distance_mm,
                  "closest parts": f"{row.leg.inner_part} / {row.leg.outer_part}",
                  "at phase": f"{row.leg.stance} stance, {row.leg.phase:.3f}",
                  "swing foot mm": row.foot.clearance_mm,
                  "planar foot circle mm": row.foot.planar_mm,
                  "foot at phase": f"{row.foot.swing} swing, {row.foot.phase:.3f}"}
                 for row in r.rows)
    return (ReportTable("clearance", "Clearance along the gait (3D, the parts as placed)",
                        ("incline deg", "legs mm", "closest parts", "at phase",
                         "swing foot mm", "planar foot circle mm", "foot at phase"), rows,
                        f"legs: the least distance between an inner-leg and an outer-leg "
                        f"part, {r.leg_samples} samples per step refined; swing foot: the "
                        f"lowest point of the swing shank's solids above the slope, "
                        f"{r.foot_samples} samples per step refined"),)


def cmd_report(args) -> int:
    out_dir = Path(args.out)
    if args.build:
        design = build(args.bom, out_dir, progress=False).design
    else:
        design = design_of(args.bom)
    return report_design(design, args)


def report_design(design: Design, args, check: CheckReport | None = None,
                  gait: RenderedGait | None = None) -> int:
    """Write the report of ``design`` into ``args.out`` and print its summary (what
    ``pdw report`` does once it has the design); ``check``: the gate result already
    computed for ``design`` with ``args``'s options (:func:`stored_form` of it gives the
    bytes ``pdw report`` writes from the stored result), else :func:`run_gate`; ``gait``:
    the gait section already rendered with ``args``'s options (:func:`gait_ahead`)."""
    out_dir = Path(args.out)
    maps_dir = Path(args.maps) if args.maps else out_dir / "maps"
    with reading(out_dir, maps_dir):  # no commit lands between the reads of stored results
        inputs = inputs_of(design, args, out_dir, maps_dir, check, gait)
    rep: Report = write_report(inputs, out_dir)
    check = rep.data["verdict"]
    print(f"walking envelope {check['envelope']}, stress {check['stress']}, "
          f"P(walk) {check['robust']}; "
          f"{len(check['failed'])} failed criteria")
    for c in check["failed"]:
        print(f"  FAIL {c['criterion']}: {c['value']}", file=sys.stderr)
    print(f"maps: {rep.data['maps']['status']}")
    if rep.data["maps"]["n_stale"] or rep.data["maps"]["n_missing"]:
        print("note: some maps are stale or missing; run `pdw maps` to refresh them",
              file=sys.stderr)
    print(f"changes: {rep.data['changes']['status']}")
    for p in rep.paths:
        print(f"wrote {p}")
    return 0


def report_arguments(args) -> argparse.Namespace:
    """The ``pdw report`` options of a report written by another command: the defaults of
    ``pdw report`` with ``args``'s BOM, output folder, gate and solver options."""
    parser = argparse.ArgumentParser(add_help=False)
    register(parser.add_subparsers())
    defaults = vars(parser.parse_args(["report"]))
    shared = {k: v for k, v in vars(args).items() if k in SHARED_OPTIONS}
    return argparse.Namespace(**{**defaults, **shared})


def stored_form(check: CheckReport) -> CheckReport:
    """``check`` as :func:`run_gate` gives it back from the store (its record through
    JSON); ``check`` itself when its record cannot be stored (a non-finite figure)."""
    try:
        return CheckReport.from_record(json.loads(dumps_json(check.to_record())))
    except ValueError:
        return check


__all__ = ["SHARED_OPTIONS", "WALK_STEPS", "cmd_report", "design_gait", "gait_ahead",
           "inputs_of", "register", "rendered_gait", "report_arguments", "report_design",
           "stored_form"]
