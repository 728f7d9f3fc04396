"""``pdw disturb`` (the largest step and push a gait survives, its gait sensitivity norm, a
rough-floor survival curve) and ``pdw basin`` (a basin-of-attraction slice). The work is
done by :mod:`pipeline.stability.disturbance`.

    pdw disturb --model simplest|compass|kneed (--slope RAD | --slope-deg D)
                [--kind step|push|rough ...] [--set NAME=VALUE] [--params FILE | --bom DIR]
                [--survival-steps N] [--return-tol X] [--push-phase F] [--sigma S ...]
                [--trials N] [--rough-steps N] [--seed N] [--jobs N] [--executor local|dask]
                [--plot FILE.png] [--json]
    pdw disturb --design [--bom DIR] [--out DIR] [--jobs N] [--executor ...] [--json]
    pdw basin --model ... (--slope RAD | --slope-deg D) [--grid N] [--extent A B]
              [--components NAME NAME] [--survival-steps N] [--return-tol X] [--jobs N]
              [--plot FILE.png] [--json]

``--design`` computes the design of ``--bom`` on its required inclines and writes
``<out>/robustness/`` (the document the report and the gate read).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from pipeline.cli.args import (add_executor, add_jobs, add_json, add_out, executor_of, integer,
                               number)
from pipeline.cli.gait import add_model_arguments, build_model
from pipeline.core.atomic import dumps_json, write_bytes
from pipeline.core.bounds import Quantity
from pipeline.core.errors import PdwError
from pipeline.design.build import compute
from pipeline.dynamics.disturbance import DisturbanceError
from pipeline.dynamics.simplest import SimplestWalker
from pipeline.stability import disturbance as D

KINDS = ("step", "push", "rough")


def _model_arguments(p: argparse.ArgumentParser, *, design: bool) -> None:
    add_model_arguments(p, required=not design, bom_help=(
        "; with --design the design to compute (default bom/)" if design else ""))
    p.add_argument("--survival-steps", type=integer(Quantity.STEPS), default=D.SURVIVAL_STEPS,
                   metavar="N", help="steps a disturbed walk must take after the "
                                     f"disturbance (default {D.SURVIVAL_STEPS})")
    p.add_argument("--return-tol", type=number(Quantity.TOLERANCE), default=D.RETURN_TOL,
                   metavar="X", help="how close to its fixed point (max norm of the section "
                                     f"state) it must end (default {D.RETURN_TOL:g})")
    add_jobs(p)
    add_executor(p)


def register(sub) -> None:
    p = sub.add_parser(
        "disturb", help="the largest floor step and hip push a gait survives, its gait "
                        "sensitivity norm, a rough-floor survival curve",
        description="Disturbance robustness of a period-one gait: the largest step down "
                    "and up (by bisection, to 0.1 mm; 1e-4 leg lengths for the simplest "
                    "walker) and the largest forward and backward hip push (N s) it "
                    "survives (N steps, back within the return tolerance), the gait "
                    "sensitivity norm (Hobbelen and Wisse 2007) next to max |lambda|, and "
                    "on request a rough-floor survival curve. Exit 1 when the incline has "
                    "no stable gait. --design: the design of --bom on its required "
                    "inclines, written into <out>/robustness/.")
    _model_arguments(p, design=True)
    p.add_argument("--design", action="store_true",
                   help="the design of --bom (default bom/) on the required inclines, with "
                        "the rough floor and a basin slice on the middle one; writes "
                        "<out>/robustness/ (the report and the gate read it)")
    add_out(p, help="with --design: output directory (default: generated/)")
    p.add_argument("--kind", action="append", choices=KINDS, metavar="|".join(KINDS),
                   help="what to compute (repeatable; default: step and push)")
    p.add_argument("--push-phase", type=number(Quantity.PHASE), default=0.5, metavar="F",
                   help="the push's time as a fraction of the gait's step (default 0.5)")
    p.add_argument("--sigma", action="append", type=number(Quantity.FLOOR_SIGMA), metavar="S",
                   help="rough floor: a standard deviation of the footsteps' floor heights "
                        "[m; leg lengths for the simplest walker] (repeatable; default: "
                        "fractions of the smaller step limit)")
    p.add_argument("--trials", type=integer(Quantity.SAMPLES), default=16, metavar="N",
                   help="rough floor: walks per sigma (default 16)")
    p.add_argument("--rough-steps", type=integer(Quantity.STEPS), default=50, metavar="N",
                   help="rough floor: steps of each walk (default 50)")
    p.add_argument("--seed", type=integer(Quantity.SEED), default=0, metavar="N",
                   help="rough floor: seed of the floor heights (default 0)")
    p.add_argument("--plot", metavar="FILE.png", help="write the figure to this PNG file")
    add_json(p, help="print JSON")
    p.set_defaults(func=cmd_disturb)

    b = sub.add_parser(
        "basin", help="a slice of a gait's basin of attraction",
        description="A grid over two directions of the Poincare section through the fixed "
                    "point (the dominant eigenvector's plane, or two named state "
                    "components), each point walked N steps and labelled by how it ends; "
                    "prints the fraction that returns. Exit 1 when the incline has no "
                    "stable gait.")
    _model_arguments(b, design=False)
    b.add_argument("--grid", type=integer(Quantity.GRID), default=41, metavar="N",
                   help="points a side (default 41)")
    b.add_argument("--extent", type=number(Quantity.BASIN_EXTENT), nargs=2, metavar=("A", "B"),
                   help="half-widths along the two directions (default: 3x the largest "
                        "offset found to return along each)")
    b.add_argument("--components", nargs=2, metavar=("NAME", "NAME"),
                   help="two named state components as the directions (e.g. theta "
                        "theta_dot for the simplest walker)")
    b.add_argument("--plot", metavar="FILE.png", help="write the slice to this PNG file")
    add_json(b, help="print JSON")
    b.set_defaults(func=cmd_basin)


def _setup(args):
    """(name, model, source, slope [rad])."""
    setup = build_model(args)
    model = setup.model
    if setup.name == "simplest":
        # a floor step leaves the 2-state section: the full state is the section here
        model = SimplestWalker(full_state=True)
    slope = float(args.slope) if args.slope is not None else math.radians(args.slope_deg)
    return setup.name, model, setup.source, slope


def _options(args, **kw) -> D.DisturbOptions:
    try:
        return D.DisturbOptions(survival_steps=args.survival_steps, return_tol=args.return_tol,
                                **kw)
    except ValueError as e:
        raise PdwError(str(e)) from None


def _write_plot(path: str, data: bytes) -> str:
    if not str(path).lower().endswith(".png"):
        raise PdwError(f"--plot {path}: the figure is a PNG file (name it *.png)")
    try:
        write_bytes(path, data)
    except OSError as e:
        raise PdwError(f"--plot {path}: cannot write: {e.strerror}") from None
    return str(path)


def _fmt(v, scale=1.0, unit=""):
    return "none" if v is None else f"{v * scale:.4g} {unit}".rstrip()


def _entry_lines(e: dict, units: dict) -> list[str]:
    sscale, sunit = (1e3, "mm") if units["step"] == "m" else (1.0, units["step"])
    lines = [f"incline {e['slope_deg']:.4g} deg: {e['outcome']}"
             + (f" ({e['reason']})" if e.get("reason") else "")]
    if e.get("max_abs_eigenvalue") is not None:
        lines.append(f"  max |lambda|            {e['max_abs_eigenvalue']:.4g}")
    if e.get("gait_sensitivity_norm") is not None:
        sim = e.get("gait_sensitivity_norm_simulated")
        lines.append(f"  gait sensitivity norm   {e['gait_sensitivity_norm']:.4g}"
                     + (f" (simulated {sim:.4g})" if sim is not None else ""))
    for k, label, sc, u in (("max_step_down", "largest step down", sscale, sunit),
                            ("max_step_up", "largest step up", sscale, sunit),
                            ("max_push_forward", "largest push forward", 1.0, units["push"]),
                            ("max_push_backward", "largest push backward", 1.0, units["push"])):
        if k in e:
            lines.append(f"  {label:<23s} {_fmt(e[k], sc, u)}")
    return lines


def cmd_disturb(args) -> int:
    if args.design:
        return _cmd_design(args)
    if args.model is None or (args.slope is None and args.slope_deg is None):
        raise PdwError("pdw disturb needs --model and one of --slope/--slope-deg (or --design "
                       "for the design on its required inclines)")
    name, model, source, slope = _setup(args)
    kinds = set(args.kind or ("step", "push"))
    try:
        opts = _options(args, push_phase=args.push_phase, trials=args.trials,
                        rough_steps=args.rough_steps, seed=args.seed,
                        sigmas=tuple(args.sigma) if args.sigma else None)
        gaits = D.incline_gaits(model, [slope], model.default_guess)
        ks = (D.STEP_KINDS if "step" in kinds else ()) + (D.PUSH_KINDS if "push" in kinds else ())
        with executor_of(args) as ex:
            if "rough" in kinds and not args.sigma and "step" not in kinds:
                ks = ks + D.STEP_KINDS     # the automatic sigmas come from the step limits
            entry = D.limits_and_sensitivity(model, gaits, opts, ex, kinds=ks,
                                             progress=sys.stderr.isatty())[0]
            rough = None
            if "rough" in kinds and gaits[0].ref is not None:
                sig = list(opts.sigmas) if opts.sigmas else D.auto_sigmas(entry)
                rough = D.rough_floor_curve(model, gaits[0], sig, opts, ex,
                                            progress=sys.stderr.isatty())
    except (DisturbanceError, ValueError) as e:
        raise PdwError(str(e)) from None
    sc = D.scales_of(model)
    units = {"step": sc.length_unit, "push": sc.impulse_unit}
    out = {"model": name, "source": source, "units": units, "push_phase": opts.push_phase,
           "return_tol": opts.return_tol, **entry}
    if rough is not None:
        out["rough_floor"] = rough
    if args.plot:
        doc = {"inclines": [entry], "units": units, "push_phase": opts.push_phase}
        only_rough = rough is not None and kinds == {"rough"}
        data = D.rough_figure(rough, units) if only_rough else D.limits_figure(doc)
        out["plot"] = _write_plot(args.plot, data)
    if args.json:
        print(dumps_json(out), end="")
    else:
        print(f"model {name} ({source})")
        print("\n".join(_entry_lines(entry, units)))
        if rough is not None:
            print("  rough floor: sigma -> mean steps before a fall (of "
                  f"{rough['max_steps']}, {rough['trials']} walks each)")
            for s, m in zip(rough["sigmas"], rough["mean_steps"]):
                print(f"    {_fmt(s, *((1e3, 'mm') if units['step'] == 'm' else (1.0, units['step'])))}"
                      f": {m:.3g}")
        if args.plot:
            print(f"plot: {out['plot']}")
    return 0 if gaits[0].ref is not None else 1


def _cmd_design(args) -> int:
    for flag, v in (("--model", args.model), ("--slope", args.slope),
                    ("--slope-deg", args.slope_deg), ("--set", args.set),
                    ("--params", args.params), ("--plot", args.plot), ("--kind", args.kind),
                    ("--sigma", args.sigma)):
        if v:
            raise PdwError(f"{flag} does not apply with --design (the design of --bom on "
                           "its required inclines)")
    bom = Path(args.bom) if args.bom is not None else Path("bom")
    if not bom.is_dir():
        raise PdwError(f"BOM directory {bom} does not exist")
    design = compute(bom, progress=False)
    opts = _options(args, push_phase=args.push_phase, trials=args.trials,
                    rough_steps=args.rough_steps, seed=args.seed)
    with executor_of(args) as ex:
        doc = D.compute_design_document(design, opts, source=f"the design of {bom}",
                                        executor=ex, progress=sys.stderr.isatty())
    D.write_design_document(args.out, doc)
    if args.json:
        print(dumps_json(doc), end="")
    else:
        for e in doc["inclines"]:
            print("\n".join(_entry_lines(e, doc["units"])))
        if doc.get("basin"):
            print(f"basin slice at {doc['basin']['slope_deg']:.3g} deg: "
                  f"{100 * doc['basin']['returning_fraction']:.1f} % of the grid returns")
        print(f"-> {Path(args.out) / D.DISTURB_DIR}/")
    return 0 if all(e.get("max_step_down") is not None for e in doc["inclines"]) else 1


def cmd_basin(args) -> int:
    name, model, source, slope = _setup(args)
    if name == "simplest":
        # the basin is a slice of its 2-state section (theta, theta_dot), as Schwab and
        # Wisse's: no floor step is met
        model = SimplestWalker()
        if not args.components:
            args.components = ["theta", "theta_dot"]
    try:
        opts = _options(args, grid=args.grid,
                        extent=tuple(args.extent) if args.extent else None,
                        components=tuple(args.components) if args.components else None)
        ig = D.incline_gaits(model, [slope], model.default_guess)[0]
        if ig.ref is None:
            e = D.no_gait_entry(ig, opts)
            if args.json:
                print(dumps_json({"model": name, **e}), end="")
            else:
                print(f"incline {e['slope_deg']:.4g} deg: {e['outcome']} ({e['reason']})")
            return 1
        plane = D.basin_plane(model, ig, opts)
        with executor_of(args) as ex:
            b = D.basin_slice(model, ig, opts, ex, progress=sys.stderr.isatty(), plane=plane)
    except (DisturbanceError, ValueError) as e:
        raise PdwError(str(e)) from None
    doc = {"model": name, "source": source, "survival_steps": opts.survival_steps,
           "return_tol": opts.return_tol, "max_abs_eigenvalue": ig.gait.max_abs_eigenvalue,
           **D.basin_document(b, ig)}
    if args.plot:
        doc["plot"] = _write_plot(args.plot, D.basin_figure(doc))
    if args.json:
        print(dumps_json(doc), end="")
    else:
        print(f"model {name} ({source}), incline {ig.slope_deg:.4g} deg, "
              f"max |lambda| {ig.gait.max_abs_eigenvalue:.4g}")
        print(f"grid {args.grid} x {args.grid} over +-{doc['extent'][0]:.3g} along "
              f"{doc['u_name']}, +-{doc['extent'][1]:.3g} along {doc['v_name']}")
        print(f"returns: {100 * doc['returning_fraction']:.2f} % "
              + ", ".join(f"{k} {v}" for k, v in doc["counts"].items()))
        if args.plot:
            print(f"plot: {doc['plot']}")
    return 0


__all__ = ["cmd_basin", "cmd_disturb", "register"]
