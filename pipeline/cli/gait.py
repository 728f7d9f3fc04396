"""``pdw gait`` (period-one gait, its stability, a slope sweep) and ``pdw simulate`` (a walk
of N steps, with plots). The work is done by ``pipeline.dynamics.gait``."""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Callable

import numpy as np
import yaml

from pipeline.cli.args import (SweepAction, add_engine, add_json, add_steps, assignment,
                               check_choices, check_names, existing_dir, existing_file,
                               integer, number)
from pipeline.core.atomic import dumps_json
from pipeline.core.bounds import Quantity
from pipeline.core.errors import PdwError
from pipeline.design.build import compute
from pipeline.dynamics import kneed
from pipeline.dynamics.compass import CompassParameterError, CompassParams, CompassWalker
from pipeline.dynamics.gait import find_gait, find_slope_range, walks
from pipeline.dynamics.kneed_model import HeelStrike, KneedOptions, StanceKnee, TrailingKnee
from pipeline.dynamics.plots import plot_walk
from pipeline.dynamics.simplest import SimplestWalker
from pipeline.dynamics.walker_file import KneeStrike, is_walker_file, load_walker_file
from pipeline.model import ParameterError, PlanarWalker, param_names, thesis_nominal

MODELS = ("simplest", "compass", "kneed")
DEFAULT_PARAMS = Path("generated/params.yaml")


@dataclass
class ModelSetup:
    """A model and what the commands need to know about it."""

    name: str
    model: object
    guess: Callable[[float], np.ndarray] | None   # slope → initial section state
    table_3_1: np.ndarray | None = None           # kneed only
    source: str = ""


def _param_help() -> str:
    return ("--set names: simplest: none (dimensionless model); compass: "
            + ", ".join(f.name for f in fields(CompassParams))
            + "; kneed: " + ", ".join(param_names())
            + " (a kneed leg parameter without 'outer.'/'inner.' sets both legs).")


def _slope(args) -> float:
    if args.slope is not None:
        return float(args.slope)
    return math.radians(float(args.slope_deg))


def _kneed_setup(args) -> ModelSetup:
    check_names("--set", args.set, param_names())
    bom = getattr(args, "bom", None)
    path = Path(args.params) if args.params else (
        DEFAULT_PARAMS if DEFAULT_PARAMS.exists() and bom is None else None)
    options = KneedOptions()
    try:
        if bom is not None:
            params = compute(Path(bom), progress=False).walker
            source = f"the design of {bom}"
        elif path is not None:
            try:
                data = yaml.safe_load(path.read_text())
            except OSError as e:
                raise PdwError(f"cannot read params file {path}: {e.strerror}") from None
            except yaml.YAMLError as e:
                raise PdwError(f"params file {path} is not valid YAML: {e}") from None
            if is_walker_file(data):
                wf = load_walker_file(path)   # ValidationError: file:line: key: problem
                params, options = wf.walker, wf.options
                source = f"{path}" + (f" ({wf.source})" if wf.source else "")
            else:
                params = PlanarWalker.from_params_dict(data)
                source = str(path)
        else:
            params = thesis_nominal()
            source = "thesis nominal (Table 3-2)"
        params = params.with_overrides(args.set or [])
    except ParameterError as e:
        raise PdwError(str(e)) from None
    kw = _option_overrides(args)
    engine = args.engine or "fast"
    try:
        model = kneed.KneedWalker(params, engine=engine, options=options, **kw)
    except (TypeError, ValueError) as e:
        raise PdwError(f"cannot build the kneed walker: {e}") from None
    t31 = np.asarray(kneed.table_3_1_state(), dtype=float)
    guess = getattr(model, "default_guess", None)
    if guess is None:
        guess = lambda slope: t31  # noqa: E731
    return ModelSetup("kneed", model, guess, t31, source)


# the kneed walker's convention flags: (flag, args attribute, choices)
CONVENTION_FLAGS = (("--heel-strike", "heel_strike", HeelStrike),
                    ("--stance-knee", "stance_knee", StanceKnee),
                    ("--trailing-knee", "trailing_knee", TrailingKnee),
                    ("--knee-strike", "knee_strike", KneeStrike))


def _option_overrides(args) -> dict:
    """KneedOptions overrides from the command line (they win over a walker file's)."""
    kw: dict = {}
    for flag, dest, cls in CONVENTION_FLAGS:
        value = getattr(args, dest, None)
        if value is None:
            continue
        check_choices(flag, [value], [e.value for e in cls], "choice")
        if cls is KneeStrike:
            kw["knee"] = KneeStrike(value).knee_model
        else:
            kw[dest] = cls(value)
    if getattr(args, "ignore_early_scuff", None):
        kw["ignore_early_scuff"] = True
    return kw


def _kneed_only(args) -> None:
    """Refuse the kneed walker's options with another model."""
    flags = CONVENTION_FLAGS + (("--ignore-early-scuff", "ignore_early_scuff", None),)
    for flag, dest, _ in flags:
        if getattr(args, dest, None):
            raise PdwError(f"{flag} applies to --model kneed only")


def build_model(args) -> ModelSetup:
    """The model named by ``--model`` with ``--set``/``--params`` applied."""
    if args.model != "kneed":
        _kneed_only(args)
    if args.model == "simplest":
        if args.set:
            raise PdwError("the simplest walker has no parameters to --set (it is dimensionless)")
        if args.params or getattr(args, "bom", None):
            raise PdwError("--params and --bom apply to --model kneed only")
        m = SimplestWalker()
        return ModelSetup("simplest", m, m.default_guess, source="Garcia et al. 1998")
    if args.model == "compass":
        if args.params or getattr(args, "bom", None):
            raise PdwError("--params and --bom apply to --model kneed only")
        check_names("--set", args.set, [f.name for f in fields(CompassParams)],
                    "compass parameter")
        try:
            p = CompassParams().with_overrides(args.set or [])
        except CompassParameterError as e:
            raise PdwError(str(e)) from None
        m = CompassWalker(p)
        return ModelSetup("compass", m, m.default_guess, source="Goswami et al. 1998")
    return _kneed_setup(args)


def _initial_state(args, setup: ModelSetup, slope: float) -> np.ndarray | None:
    names = tuple(setup.model.state_names)
    if getattr(args, "state", None):
        if len(args.state) != len(names):
            raise PdwError(f"--state needs {len(names)} values ({', '.join(names)}), "
                           f"got {len(args.state)}")
        return np.array(args.state, dtype=float)
    if getattr(args, "from_table_3_1", False):
        if setup.table_3_1 is None:
            raise PdwError("--from-table-3-1 applies to --model kneed only")
        return setup.table_3_1
    return None


def add_model_arguments(p: argparse.ArgumentParser, required: bool = True,
                        bom_help: str = "") -> None:
    """``--model``, ``--slope``/``--slope-deg``, ``--set``, ``--params``/``--bom``: the
    walker a command works on (``required``: the model and the slope must be given)."""
    p.add_argument("--model", choices=MODELS, required=required, help="walker model")
    g = p.add_mutually_exclusive_group(required=required)
    g.add_argument("--slope", type=number(Quantity.SLOPE_RAD), metavar="RAD",
                   help="incline [rad], in the model's sign convention")
    g.add_argument("--slope-deg", type=number(Quantity.SLOPE_DEG), metavar="DEG",
                   help="incline [deg]")
    p.add_argument("--set", action="append", type=assignment(), metavar="NAME=VALUE",
                   help="override a parameter (repeatable); names in pdw gait --help")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--params", type=existing_file("params file"), metavar="FILE",
                     help="kneed: planar parameters YAML (default generated/params.yaml if "
                          "present, else the thesis nominal)")
    src.add_argument("--bom", type=existing_dir("BOM directory"), metavar="DIR",
                     help="kneed: the planar walker of this BOM's design (built from DIR, "
                          "as pdw parts does) instead of a params file" + bom_help)


def _common(p: argparse.ArgumentParser) -> None:
    add_model_arguments(p)
    add_engine(p, default=None)
    p.add_argument("--heel-strike", metavar="|".join(e.value for e in HeelStrike),
                   help="kneed: physical unilateral impact (default) or the thesis's "
                        "bilateral one (reproduces Table 3-1)")
    p.add_argument("--stance-knee", metavar="|".join(e.value for e in StanceKnee),
                   help="kneed: the stance knee held by its stop, which can only push "
                        "(compliant, default: a pulling hold is a knee_buckle) or latched "
                        "rigid for the whole stance (locked)")
    p.add_argument("--trailing-knee", metavar="|".join(e.value for e in TrailingKnee),
                   help="kneed: the trailing knee through the heel strike: free unless it "
                        "would hyperextend (free, default) or rigid, the trailing leg hit "
                        "as one body (locked; McGeer 1990, Hsu Chen 2007)")
    p.add_argument("--knee-strike", metavar="|".join(e.value for e in KneeStrike),
                   help="kneed: the swing knee's stop: spring-damper (compliant, default), "
                        "inelastic impulsive lock (plastic), or both knees locked (none)")
    p.add_argument("--ignore-early-scuff", action="store_const", const=True, default=None,
                   help="kneed: let the swing foot pass through the ground before it "
                        "passes the stance foot (McGeer 1990)")
    p.add_argument("--state", type=number(Quantity.STATE), nargs="+", metavar="X",
                   help="initial section state, in the model's state order")
    p.add_argument("--from-table-3-1", action="store_true",
                   help="kneed: start from the thesis's Table 3-1 state")
    add_json(p, help="print JSON instead of text")


def register(subparsers) -> None:
    epilog = _param_help()
    p = subparsers.add_parser(
        "gait", help="find a period-one gait, its Floquet multipliers and metrics",
        description="Find a period-one gait (fixed point of the step-to-step map just after "
                    "heel strike) and its stability. Exit 1 with a named outcome if none.",
        epilog=epilog)
    _common(p)
    p.add_argument("--sweep-deg", type=number(Quantity.SLOPE_DEG), nargs=3,
                   action=SweepAction, metavar=("FROM", "TO", "STEP"),
                   help="continuation in slope over this range [deg]; reports the range "
                        "that walks")
    p.add_argument("--settle-steps", type=integer(Quantity.SETTLE_STEPS), default=20, metavar="N",
                   help="in a sweep, where Newton fails from the continuation's prediction, "
                        "walk N strides and polish (default 20; 0 disables)")
    p.set_defaults(func=run_gait)

    s = subparsers.add_parser(
        "simulate", help="walk N steps from the gait's fixed point (or a given state)",
        description="Forward walk of N steps; optional plot of angles, rates, limit cycles "
                    "and hip velocity. Exit 1 if the walker fails before N steps.",
        epilog=epilog)
    _common(s)
    add_steps(s, required=True, help="number of steps")
    s.add_argument("--plot", metavar="FILE.png", help="write the plots to this PNG file")
    s.set_defaults(func=run_simulate)


def _gait_text(setup: ModelSetup, d: dict) -> str:
    tu = getattr(setup.model, "time_unit", "s")
    lu = getattr(setup.model, "length_unit", "m")
    lines = [f"model {setup.name} ({setup.source}), slope {d['slope_rad']:.6g} rad "
             f"({d['slope_deg']:.4g} deg)", f"outcome: {d['outcome']}"]
    if d.get("reason"):
        lines.append(f"reason: {d['reason']}")
    if d.get("fixed_point"):
        lines.append("fixed point: " + ", ".join(f"{k} = {v:.10g}" for k, v in d["fixed_point"].items()))
    if d.get("fixed_point_2"):
        lines.append("second state: " + ", ".join(f"{k} = {v:.10g}" for k, v in d["fixed_point_2"].items()))
    if tu == "1":
        tu, lu = "sqrt(l/g)", "l"
    for key, unit in (("step_period", tu), ("step_length", lu), ("speed", f"{lu}/{tu}"),
                      ("heel_strike_foot_distance", lu), ("interleg_angle", "rad"),
                      ("knee_strike_time", tu)):
        if d.get(key) is not None:
            lines.append(f"{key}: {d[key]:.6g} [{unit}]")
    if d.get("eigenvalues") is not None:
        ev = ", ".join(f"{re:.5g}{im:+.5g}j" for re, im in d["eigenvalues"])
        lines.append(f"eigenvalues: {ev}")
        lines.append(f"max |lambda|: {d['max_abs_eigenvalue']:.6g} -> "
                     f"{'stable' if d['stable'] else 'unstable'}")
    for k in ("min_clearance", "peak_knee_torque", "friction_ratio", "double_stance_time"):
        if d.get(k) is not None:
            lines.append(f"{k}: {d[k]:.6g}")
    return "\n".join(lines)


def run_gait(args) -> int:
    setup = build_model(args)
    slope = _slope(args)
    x0 = _initial_state(args, setup, slope)
    if x0 is None and setup.guess is not None:
        x0 = setup.guess(slope)
    if args.sweep_deg:
        a, b, h = args.sweep_deg   # checked by SweepAction: finite, STEP from FROM to TO
        n = int(math.floor((b - a) / h + 1e-9)) + 1
        slopes = sorted(math.radians(a + i * h) for i in range(n))
        seed = min(range(n), key=lambda i: abs(slopes[i] - slope))
        order = sorted(range(n), key=lambda i: (abs(i - seed), i))
        sr = find_slope_range(setup.model, slopes, x0, seed_order=order,
                              progress=sys.stderr.isatty(), settle_steps=args.settle_steps)
        walking, stable = sr.walking(), sr.stable()
        out = {
            "model": setup.name, "source": setup.source,
            "slopes_deg": [math.degrees(s) for s in slopes],
            "outcomes": [None if g is None else g.outcome.value for g in sr.gaits],
            "max_abs_eigenvalue": [None if g is None or g.max_abs_eigenvalue is None
                                   else g.max_abs_eigenvalue for g in sr.gaits],
            "walking_deg": [math.degrees(s) for s in walking],
            "stable_deg": [math.degrees(s) for s in stable],
            "stable_interval_deg": None if sr.interval() is None
            else [math.degrees(v) for v in sr.interval()],
            "outcome": "converged" if walking else "no_fixed_point",
        }
        if args.json:
            print(dumps_json(out), end="")
        else:
            for s, g in zip(out["slopes_deg"], sr.gaits):
                desc = "not reached" if g is None else g.outcome.value
                if g is not None and g.max_abs_eigenvalue is not None:
                    desc += f", max|lambda| {g.max_abs_eigenvalue:.4f}"
                print(f"{s:9.4f} deg: {desc}")
            iv = out["stable_interval_deg"]
            print("stable period-one range: " + ("none" if iv is None else
                                                 f"{iv[0]:.4g} .. {iv[1]:.4g} deg"))
        return 0 if stable else 1
    g = find_gait(setup.model, slope, x0)
    d = g.to_dict()
    d["model"] = setup.name
    if args.json:
        print(dumps_json(d), end="")
    else:
        print(_gait_text(setup, d))
    return 0 if g.walks else 1


def run_simulate(args) -> int:
    setup = build_model(args)
    slope = _slope(args)
    x0 = _initial_state(args, setup, slope)
    start = "given state" if args.state else ("Table 3-1" if args.from_table_3_1 else "fixed point")
    if x0 is None:
        g = find_gait(setup.model, slope, setup.guess(slope) if setup.guess else None)
        if not g.walks:
            msg = f"no gait to start from: {g.outcome.value}" + (f" ({g.reason})" if g.reason else "")
            if args.json:
                print(dumps_json({"outcome": g.outcome.value, "reason": g.reason}), end="")
            else:
                print(msg)
            return 1
        x0 = g.state
    w = walks(setup.model, x0, slope, args.steps, record=bool(args.plot))
    d = w.to_dict(setup.model.state_names)
    d.update(model=setup.name, start=start, slope_deg=math.degrees(slope))
    if args.plot:
        path = plot_walk(setup.model, w, args.plot,
                         title=f"{setup.name}, slope {math.degrees(slope):.3g} deg, from {start}: "
                               f"{w.n_steps} steps, {w.outcome.value}")
        d["plot"] = str(path)
    if args.json:
        print(dumps_json(d), end="")
    else:
        tu = getattr(setup.model, "time_unit", "s")
        for s in d["steps"]:
            print(f"step {s['index']:3d} ({s['stance']}): {s['outcome']}, "
                  f"t_step {s['t_step']:.5g} [{tu}]")
        print(f"outcome: {w.outcome.value} after {w.n_steps} of {args.steps} steps")
        if args.plot:
            print(f"plot: {d['plot']}")
    return 0 if w.survived else 1
