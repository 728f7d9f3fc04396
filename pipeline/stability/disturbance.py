"""Disturbance robustness of a walker on inclines: the largest step down, step up and push it
survives, its gait sensitivity norm next to max |λ|, a rough-floor survival curve and a
basin-of-attraction slice (``pdw disturb``, ``pdw basin``).

The dynamics are :mod:`pipeline.dynamics.gait_disturb` (walks, survival, bisection),
:mod:`~pipeline.dynamics.gait_sensitivity` (the gait sensitivity norm) and
:mod:`~pipeline.dynamics.gait_basin` (the slice); this module runs them as independent
jobs on an executor (:mod:`pipeline.core.executors`, like the map cells: ``--jobs``,
``--executor dask``), gathers the figures into one JSON document, and draws them.

For the design (``pdw disturb --design``) the document covers the required inclines of
``bom/targets.yaml`` and is written with its figures into ``<out>/robustness/`` as one
transaction (:data:`DISTURB_FILE`, :data:`LIMITS_PNG`, :data:`ROUGH_PNG`,
:data:`BASIN_PNG`); its ``cache_key`` names the walker, the options and the engine, so the
report and the gate can tell whether it is the current design's (:func:`stored_document`).
Targets ``min_step_down_mm`` and ``min_push_ns`` make gate criteria of the smallest limit
over the required inclines (:func:`disturbance_criteria`); without them the figures are
reported only.

Units: the models' (m and N s for the compass and kneed walkers; leg lengths and hip mass ×
√(g l) for the simplest walker); slopes in rad in each model's convention, reported in
degrees too.
"""

from __future__ import annotations

import io
import json
import math
import sys
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

from pipeline.core.cache import digest, jsonable  # noqa: E402
from pipeline.core.executors import Executor, InlineExecutor  # noqa: E402
from pipeline.core.numbers import round_floats  # noqa: E402
from pipeline.core.outputs import OutputSet  # noqa: E402
from pipeline.design.bom.targets import required_inclines_deg  # noqa: E402
from pipeline.dynamics.gait import find_gait, find_slope_range  # noqa: E402
from pipeline.dynamics.gait_basin import (BasinSlice, component_directions,  # noqa: E402
                                          dominant_directions, grid_plane, start_states,
                                          walk_point, walk_row)
from pipeline.dynamics.gait_disturb import (RETURN_TOL, SURVIVAL_STEPS,  # noqa: E402
                                            DisturbanceKind, Reference, disturbance_limit,
                                            rough_floor_walk)
from pipeline.dynamics.gait_map import stances  # noqa: E402
from pipeline.dynamics.gait_sensitivity import gait_sensitivity  # noqa: E402
from pipeline.dynamics.kneed import ENGINE_VERSION, KneedWalker  # noqa: E402
from pipeline.dynamics.outcomes import Outcome  # noqa: E402
from pipeline.stability.envelope import Criterion, Gate  # noqa: E402
from pipeline.stability.maps import dumps_maps_json  # noqa: E402

DOC_VERSION = 2
DISTURB_DIR = "robustness"
DISTURB_FILE = f"{DISTURB_DIR}/disturbance.json"
LIMITS_PNG = f"{DISTURB_DIR}/limits.png"
ROUGH_PNG = f"{DISTURB_DIR}/rough_floor.png"
BASIN_PNG = f"{DISTURB_DIR}/basin.png"
STEP_KINDS = (DisturbanceKind.STEP_DOWN, DisturbanceKind.STEP_UP)
PUSH_KINDS = (DisturbanceKind.PUSH_FORWARD, DisturbanceKind.PUSH_BACKWARD)
# rough-floor roughness as fractions of the smaller step limit (step down or up)
ROUGH_FRACTIONS = (0.05, 0.1, 0.2, 0.3, 0.45, 0.6, 0.8, 1.0)


@dataclass(frozen=True)
class Scales:
    """A model's search scales [its length unit; impulse unit]: the bisection's resolution,
    first guess and cap for floor steps and for pushes (module docstring)."""

    step_resolution: float
    step_first: float
    step_cap: float
    push_resolution: float
    push_first: float
    push_cap: float
    length_unit: str
    impulse_unit: str


SI_SCALES = Scales(1e-4, 2e-3, 0.1, 1e-3, 0.05, 10.0, "m", "N s")
# the simplest walker: 1e-4 leg lengths; pushes in hip mass x sqrt(g l)
DIMENSIONLESS_SCALES = Scales(1e-4, 1e-3, 0.5, 1e-4, 1e-2, 1.0, "l", "m sqrt(g l)")


def scales_of(model) -> Scales:
    return DIMENSIONLESS_SCALES if getattr(model, "length_unit", "m") == "1" else SI_SCALES


@dataclass(frozen=True)
class DisturbOptions:
    """What the figures are computed with (``--survival-steps``, ``--return-tol``,
    ``--push-phase``, the rough floor's ``--trials``, ``--rough-steps``, ``--seed``,
    ``--sigmas`` [model length unit; None: :data:`ROUGH_FRACTIONS` of the smaller step
    limit], the basin's ``--grid`` and ``--extent`` (None: automatic))."""

    survival_steps: int = SURVIVAL_STEPS
    return_tol: float = RETURN_TOL
    push_phase: float = 0.5
    trials: int = 16
    rough_steps: int = 50
    seed: int = 0
    sigmas: tuple[float, ...] | None = None
    grid: int = 41
    extent: tuple[float, float] | None = None
    components: tuple[str, str] | None = None

    def __post_init__(self):
        if not (isinstance(self.survival_steps, int) and self.survival_steps >= 1):
            raise ValueError(f"survival steps must be a whole number >= 1, got {self.survival_steps!r}")
        if not (math.isfinite(self.return_tol) and self.return_tol > 0):
            raise ValueError(f"return tolerance must be a finite number > 0, got {self.return_tol!r}")
        if not (math.isfinite(self.push_phase) and 0 <= self.push_phase < 1):
            raise ValueError(f"push phase must be in [0, 1), got {self.push_phase!r}")
        if not (isinstance(self.grid, int) and self.grid >= 2):
            raise ValueError(f"basin grid must be a whole number >= 2, got {self.grid!r}")
        if not (isinstance(self.trials, int) and self.trials >= 1):
            raise ValueError(f"rough-floor trials must be a whole number >= 1, got {self.trials!r}")
        if not (isinstance(self.rough_steps, int) and self.rough_steps >= 1):
            raise ValueError(f"rough-floor steps must be a whole number >= 1, got {self.rough_steps!r}")
        for s in self.sigmas or ():
            if not (math.isfinite(s) and s >= 0):
                raise ValueError(f"floor roughness sigma must be a finite number >= 0, got {s!r}")
        for e in self.extent or ():
            if not (math.isfinite(e) and e > 0):
                raise ValueError(f"basin extent must be a finite number > 0, got {e!r}")


# --------------------------------------------------------------------------- the jobs
def _limit_job(args) -> dict:
    model, ref, kind, leg, opts, sc = args
    res, first, cap = ((sc.push_resolution, sc.push_first, sc.push_cap) if kind.is_push
                       else (sc.step_resolution, sc.step_first, sc.step_cap))
    lim = disturbance_limit(model, ref, kind, stance=leg, resolution=res, first=first, cap=cap,
                            push_phase=opts.push_phase, n_steps=opts.survival_steps,
                            return_tol=opts.return_tol)
    return lim.to_dict()


def _gsn_job(args) -> dict | None:
    model, ref = args
    g = gait_sensitivity(model, ref)
    if g is None:
        return None
    d = g.to_dict()
    d["response"] = g.response[:40].tolist()
    return d


def map_column(model, inclines_deg: Sequence[float], opts: DisturbOptions,
               executor: Executor | None = None, progress: bool = False,
               seed_deg: float | None = None) -> list[dict]:
    """The largest step down on every incline of the maps' axis [deg]: a per-cell metric
    of the design's column of every map (the design's walker whatever the map's
    parameter). The gaits are continued in slope from ``seed_deg`` (default: the middle
    incline; :func:`pipeline.dynamics.gait.find_slope_range`, as the maps follow their
    column; where that branch is unstable or does not reach, a direct search from the
    walker's guess), then one job per incline and leg for the limits. An incline without
    a stable gait has ``max_step_down`` None and the search's outcome (``not_reached``:
    neither the continuation nor the direct search got a gait there)."""
    slopes = sorted(math.radians(d) for d in inclines_deg)
    order = None
    if seed_deg is not None:
        k = int(np.argmin(np.abs(np.degrees(slopes) - seed_deg)))
        order = sorted(range(len(slopes)), key=lambda i: (abs(i - k), i))
    guess = model.default_guess(slopes[order[0]] if order else slopes[len(slopes) // 2])
    sr = find_slope_range(model, slopes, guess, seed_order=order)
    gaits, source = [], []
    for s, g in zip(slopes, sr.gaits):
        how = "continuation"
        if not _period_one(g):
            # another stable gait where the branch is unstable or ends (the maps' cells
            # also search from the walker's guess)
            direct = find_gait(model, s, model.default_guess(s))
            if _period_one(direct):
                g, how = direct, "direct search"
        gaits.append(InclineGait(float(s), math.degrees(s), g,
                                 Reference.of_gait(model, g) if _period_one(g) else None))
        source.append(how)
    entries = limits_and_sensitivity(model, gaits, opts, executor,
                                     kinds=(DisturbanceKind.STEP_DOWN,), sensitivity=False,
                                     progress=progress)
    out = []
    for ig, e, how in zip(gaits, entries, source):
        if ig.gait is None:
            outcome, lam = "not_reached", None   # the continuation stopped before it
        else:
            outcome, lam = e["outcome"], ig.gait.max_abs_eigenvalue
        out.append({"slope_deg": round(ig.slope_deg, 9), "outcome": outcome,
                    "max_abs_eigenvalue": lam, "max_step_down": e.get("max_step_down"),
                    "gait": how})
    return sorted(out, key=lambda c: -c["slope_deg"])


def _rough_job(args) -> list[int]:
    model, ref, sigma, seeds, max_steps = args
    return [rough_floor_walk(model, ref, sigma, s, max_steps=max_steps).steps for s in seeds]


def _gather(executor: Executor, jobs: list, desc: str, progress: bool) -> list:
    """Run ``jobs`` [(fn, arg)] on ``executor``; results in order."""
    futures = [executor.submit(fn, arg) for fn, arg in jobs]
    index = {f: i for i, f in enumerate(futures)}
    out = [None] * len(futures)
    bar = tqdm(total=len(futures), desc=desc, unit="job", file=sys.stderr, disable=not progress)
    try:
        pending = set(futures)
        while pending:
            done, pending = executor.wait_first(pending)
            for f in done:
                out[index[f]] = f.result()
                bar.update(1)
    finally:
        bar.close()
    return out


# --------------------------------------------------------------------------- the figures
@dataclass
class InclineGait:
    """The gait a figure is computed from at one incline (None: no stable gait, with the
    search's ``outcome`` and ``reason``)."""

    slope: float
    slope_deg: float
    gait: object
    ref: Reference | None


def _period_one(g) -> bool:
    """A stable period-one gait with its cycle's steps: what the figures disturb (a
    period-two gait has no single fixed point per stance leg)."""
    return (g is not None and g.outcome is Outcome.CONVERGED and g.stable
            and g.state is not None and bool(g.steps))


def incline_gaits(model, slopes: Sequence[float], guess) -> list[InclineGait]:
    """The period-one gait at each slope [rad], from ``guess(slope)``."""
    out = []
    for s in slopes:
        g = find_gait(model, s, guess(s))
        ref = Reference.of_gait(model, g) if _period_one(g) else None
        out.append(InclineGait(float(s), math.degrees(s), g, ref))
    return out


def no_gait_entry(ig: InclineGait, opts: DisturbOptions) -> dict:
    """The entry of an incline without a stable gait (its search's outcome)."""
    g = ig.gait
    if g is None:
        return {"slope_rad": ig.slope, "slope_deg": ig.slope_deg, "outcome": "not_reached",
                "reason": "the continuation in slope stopped before this incline",
                "max_abs_eigenvalue": None, "survival_steps": opts.survival_steps,
                "max_step_down": None, "max_step_up": None, "max_push_forward": None,
                "max_push_backward": None, "gait_sensitivity_norm": None}
    unstable = g.outcome is Outcome.CONVERGED and not g.stable
    return {"slope_rad": ig.slope, "slope_deg": ig.slope_deg,
            "outcome": (Outcome.UNSTABLE.value if unstable else g.outcome.value),
            "reason": g.reason or ("max |lambda| >= 1: no stable gait to disturb" if unstable
                                   else "no stable period-one gait"),
            "max_abs_eigenvalue": g.max_abs_eigenvalue, "survival_steps": opts.survival_steps,
            "max_step_down": None, "max_step_up": None, "max_push_forward": None,
            "max_push_backward": None, "gait_sensitivity_norm": None}


def limits_and_sensitivity(model, gaits: Sequence[InclineGait], opts: DisturbOptions,
                           executor: Executor | None = None, *,
                           kinds: Sequence[DisturbanceKind] = STEP_KINDS + PUSH_KINDS,
                           sensitivity: bool = True, progress: bool = False) -> list[dict]:
    """Per incline: the largest disturbance of each kind survived (the smaller over the
    legs a model with unequal legs can meet it on) and the gait sensitivity norm: one job
    per (incline, kind, leg) and per incline's norm."""
    executor = executor or InlineExecutor()
    sc = scales_of(model)
    legs = stances(model)
    jobs, where = [], []
    for i, ig in enumerate(gaits):
        if ig.ref is None:
            continue
        for kind in kinds:
            for leg in legs:
                jobs.append((_limit_job, (model, ig.ref, kind, leg, opts, sc)))
                where.append((i, "limit", kind))
        if sensitivity:
            jobs.append((_gsn_job, (model, ig.ref)))
            where.append((i, "gsn", None))
    results = _gather(executor, jobs, "disturb", progress)
    out = []
    for i, ig in enumerate(gaits):
        if ig.ref is None:
            out.append(no_gait_entry(ig, opts))
            continue
        e = {"slope_rad": ig.slope, "slope_deg": ig.slope_deg, "outcome": Outcome.WALKS.value,
             "max_abs_eigenvalue": ig.gait.max_abs_eigenvalue,
             "step_period": ig.gait.step_period, "survival_steps": opts.survival_steps,
             "limits": []}
        for (j, what, kind), r in zip(where, results):
            if j != i:
                continue
            if what == "limit":
                e["limits"].append(r)
            else:
                e.update({k: v for k, v in (r or {}).items() if k != "response"})
                e["gsn_response"] = None if r is None else r["response"]
        for kind in kinds:
            vals = [lim["survived"] for lim in e["limits"] if lim["kind"] == kind.value]
            e[f"max_{kind.value}"] = min(vals) if vals else None
        e.setdefault("gait_sensitivity_norm", None)
        out.append(e)
    return out


def rough_floor_curve(model, ig: InclineGait, sigmas: Sequence[float], opts: DisturbOptions,
                      executor: Executor | None = None, progress: bool = False) -> dict:
    """Mean steps before a fall (capped at ``opts.rough_steps``) against the floor
    roughness σ [model length unit]: ``opts.trials`` walks per σ, walk t of σ index i
    seeded with ``[opts.seed, i, t]`` (the same curve whatever the executor)."""
    executor = executor or InlineExecutor()
    jobs = [(_rough_job, (model, ig.ref, float(s), [[opts.seed, i, t] for t in range(opts.trials)],
                          opts.rough_steps)) for i, s in enumerate(sigmas)]
    steps = _gather(executor, jobs, "rough floor", progress)
    return {"slope_deg": ig.slope_deg, "sigmas": [float(s) for s in sigmas],
            "trials": opts.trials, "max_steps": opts.rough_steps, "seed": opts.seed,
            "mean_steps": [float(np.mean(s)) for s in steps],
            "survived_fraction": [float(np.mean([k >= opts.rough_steps for k in s]))
                                  for s in steps],
            "steps": steps}


def auto_sigmas(entry: Mapping) -> list[float]:
    """:data:`ROUGH_FRACTIONS` of the smaller of an incline's step-down and step-up
    limits."""
    lim = min(v for v in (entry.get("max_step_down"), entry.get("max_step_up")) if v)
    return [round(f * lim, 12) for f in ROUGH_FRACTIONS]


def basin_plane(model, ig: InclineGait, opts: DisturbOptions):
    """The slice's plane: ``opts.components`` (two named state components) or the dominant
    eigen-directions; the extent ``opts.extent`` or automatic: 3× the largest start offset
    along each direction that a 1-D bisection finds walking back (at least 1e-3)."""
    names = tuple(model.state_names)
    if opts.components:
        u, v, un, vn = component_directions(names, *opts.components)
    else:
        u, v, un, vn = dominant_directions(ig.gait.jacobian, names,
                                           getattr(model, "n_trivial_multipliers", 0))
    if opts.extent:
        eu, ev = opts.extent
    else:
        eu, ev = (_reach(model, ig.ref, w, opts) for w in (u, v))
    return grid_plane(u, v, un, vn, eu, ev, opts.grid)


def _reach(model, ref: Reference, w: np.ndarray, opts: DisturbOptions) -> float:
    """3 × the largest offset s (±) along ``w`` from which the walk returns (bisection to
    2 %), at least 1e-3."""
    x = np.asarray(ref.fixed_points["outer"], dtype=float)
    best = 0.0
    for sign in (1.0, -1.0):
        lo, hi = 0.0, 1e-3
        while hi < 10.0 and walk_point(model, ref, x + sign * hi * w,
                                       n_steps=opts.survival_steps,
                                       return_tol=opts.return_tol) is Outcome.WALKS:
            lo, hi = hi, hi * 2.0
        while hi - lo > 0.02 * hi:
            m = 0.5 * (lo + hi)
            if walk_point(model, ref, x + sign * m * w, n_steps=opts.survival_steps,
                          return_tol=opts.return_tol) is Outcome.WALKS:
                lo = m
            else:
                hi = m
        best = max(best, lo)
    return max(3.0 * best, 1e-3)


def basin_slice(model, ig: InclineGait, opts: DisturbOptions, executor: Executor | None = None,
                progress: bool = False, plane=None) -> BasinSlice:
    """The basin slice of the gait ``ig`` (one job per grid row)."""
    executor = executor or InlineExecutor()
    plane = plane or basin_plane(model, ig, opts)
    X = start_states(ig.ref, plane)
    jobs = [(walk_row, (model, ig.ref, X[j], opts.survival_steps, opts.return_tol))
            for j in range(X.shape[0])]
    rows = _gather(executor, jobs, "basin", progress)
    return BasinSlice(plane, rows)


def basin_document(b: BasinSlice, ig: InclineGait) -> dict:
    """JSON of a slice: the outcomes as codes into ``legend`` (rows along b)."""
    legend = sorted({o for row in b.outcomes for o in row})
    code = {o: i for i, o in enumerate(legend)}
    p = b.plane
    return {"slope_rad": ig.slope, "slope_deg": ig.slope_deg, "grid": len(p.a),
            "u": p.u.tolist(), "v": p.v.tolist(), "u_name": p.u_name, "v_name": p.v_name,
            "extent": [float(p.a[-1]), float(p.b[-1])],
            "fixed_point": np.asarray(ig.ref.fixed_points["outer"]).tolist(),
            "returning_fraction": b.fraction, "counts": b.counts(),
            "shape": b.shape_of_basin(), "legend": legend,
            "outcomes": [[code[o] for o in row] for row in b.outcomes]}


# --------------------------------------------------------------------------- the design
def design_key(walker, options, engine_version: int, opts: DisturbOptions, inclines,
               column=()) -> str:
    """What a design document's figures depend on (``column``: the map column's
    inclines [deg])."""
    return digest({"version": DOC_VERSION, "walker": jsonable(asdict(walker)),
                   "options": jsonable(asdict(options)), "engine": engine_version,
                   "settings": jsonable(asdict(opts)), "inclines_deg": list(inclines),
                   "column_deg": [float(round(d, 9)) for d in column]})


def design_document(model, inclines_deg: Sequence[float], opts: DisturbOptions, *,
                    key: str, source: str, executor: Executor | None = None,
                    progress: bool = False, extras: bool = True,
                    column_deg: Sequence[float] = ()) -> dict:
    """The design's figures on ``inclines_deg`` (the kneed model's convention: negative
    downhill): limits and the norm on each, the rough-floor curve and the basin slice on
    the middle one (``extras``; else only the limits and the norm), and the largest step
    down on each incline of ``column_deg`` (the maps' axis: :func:`map_column`)."""
    slopes = [math.radians(d) for d in inclines_deg]
    gaits = incline_gaits(model, slopes, model.default_guess)
    entries = limits_and_sensitivity(model, gaits, opts, executor, progress=progress)
    sc = scales_of(model)
    doc = {"version": DOC_VERSION, "cache_key": key, "model": "kneed", "source": source,
           "survival_steps": opts.survival_steps, "return_tol": opts.return_tol,
           "push_phase": opts.push_phase,
           "units": {"step": sc.length_unit, "push": sc.impulse_unit},
           "resolution": {"step": sc.step_resolution, "push": sc.push_resolution},
           "inclines": entries, "rough_floor": None, "basin": None,
           "map_column": (map_column(model, column_deg, opts, executor, progress,
                                     seed_deg=inclines_deg[len(inclines_deg) // 2])
                          if column_deg else None)}
    mid = len(gaits) // 2
    if extras and gaits[mid].ref is not None:
        sig = list(opts.sigmas) if opts.sigmas else auto_sigmas(entries[mid])
        doc["rough_floor"] = rough_floor_curve(model, gaits[mid], sig, opts, executor, progress)
        b = basin_slice(model, gaits[mid], opts, executor, progress)
        doc["basin"] = basin_document(b, gaits[mid])
    return doc


def design_inclines_deg(targets) -> tuple[float, ...]:
    """The required inclines [deg] of the targets
    (:func:`pipeline.design.bom.targets.required_inclines_deg`)."""
    return required_inclines_deg(targets)


def design_model(design):
    """The design's planar walker with the default options (as ``pdw gait --bom``)."""
    return KneedWalker(design.walker)


def design_key_of(design, opts: DisturbOptions | None = None) -> str:
    """The ``cache_key`` of ``pdw disturb --design``'s document for ``design``."""
    model = design_model(design)
    targets = design.bom.targets
    return design_key(design.walker, model.options, ENGINE_VERSION, opts or DisturbOptions(),
                      design_inclines_deg(targets), targets.map_incline.values_deg())


def compute_design_document(design, opts: DisturbOptions | None = None, *, source: str,
                            executor: Executor | None = None, progress: bool = False,
                            extras: bool = True) -> dict:
    """:func:`design_document` of ``design`` on its required inclines (``extras``: with
    the rough floor and the basin slice)."""
    opts = opts or DisturbOptions()
    targets = design.bom.targets
    column = [float(round(d, 9)) for d in targets.map_incline.values_deg()] if extras else ()
    return design_document(design_model(design), design_inclines_deg(targets),
                           opts, key=design_key_of(design, opts), source=source,
                           executor=executor, progress=progress, extras=extras,
                           column_deg=column)


def stored_document(design, out_dir: Path | str) -> tuple[dict | None, bool]:
    """``(<out_dir>/robustness/disturbance.json or None, fresh)``: fresh when it is the
    document of ``design`` (never computed here)."""
    doc = read_document(out_dir)
    return doc, doc is not None and doc.get("cache_key") == design_key_of(design)


def gate_rows(design, out_dir: Path | str, executor: Executor | None = None):
    """The gate's disturbance rows (:func:`disturbance_criteria`): from the stored
    document when it is the design's; else, when a target asks for them, from the limits
    computed now (the rough floor and the basin left out); else reported as not
    available."""
    targets = design.bom.targets
    doc, fresh = stored_document(design, out_dir)
    wanted = (getattr(targets, "min_step_down_mm", None) is not None
              or getattr(targets, "min_push_ns", None) is not None)
    if not fresh and wanted:
        doc = compute_design_document(design, source="the gate", executor=executor,
                                      extras=False)
        fresh = True
    return disturbance_criteria(doc, targets, fresh)


def smallest(doc: Mapping, key: str) -> float | None:
    """The smallest ``key`` over the document's inclines (None when one has none)."""
    vals = [e.get(key) for e in doc.get("inclines", [])]
    if not vals or any(v is None for v in vals):
        return None
    return float(min(vals))


def disturbance_criteria(doc: Mapping | None, targets, fresh: bool):
    """The gate's rows of the step and push limits: criteria when ``min_step_down_mm`` /
    ``min_push_ns`` are set in the targets, reported only otherwise (``passed`` None)."""
    rows = []
    specs = (("largest step down survived", "max_step_down", "min_step_down_mm", 1e3, "mm"),
             ("largest push survived", None, "min_push_ns", 1.0, "N s"))
    for name, key, target, scale, unit in specs:
        limit = getattr(targets, target, None)
        gate = Gate.EFFICIENCY if limit is None else Gate.ENVELOPE
        if doc is None or not fresh:
            why = ("not computed for this design: run `pdw disturb --design`" if doc is None
                   else "robustness/disturbance.json is of another design: run "
                        "`pdw disturb --design`")
            rows.append(Criterion(name, "not available", "-" if limit is None else
                                  f">= {limit:g} {unit}", None if limit is None else False,
                                  why, gate))
            continue
        if key is None:
            vals = [smallest(doc, "max_push_forward"), smallest(doc, "max_push_backward")]
            v = None if None in vals else min(vals)
        else:
            v = smallest(doc, key)
        text = "none (no stable gait)" if v is None else f"{v * scale:.3g} {unit}"
        if limit is None:
            rows.append(Criterion(name, text, "-", None, "reported only: set "
                                  f"{target} in bom/targets.yaml to require it", gate))
        else:
            ok = v is not None and v * scale >= limit
            rows.append(Criterion(name, text, f">= {limit:g} {unit}", ok,
                                  "" if ok else f"the smallest over the required inclines is "
                                  f"below {limit:g} {unit}", gate))
    return rows


# --------------------------------------------------------------------------- figures
def limits_figure(doc: Mapping) -> bytes:
    """PNG: max |λ|, the gait sensitivity norm and the largest step down and push across
    the inclines (the report's comparison)."""
    inc = [e for e in doc["inclines"]]
    x = [e["slope_deg"] for e in inc]
    u = doc["units"]
    step_scale, step_unit = (1e3, "mm") if u["step"] == "m" else (1.0, u["step"])
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.4), constrained_layout=True)
    ax = axes[0]
    ax.plot(x, [e.get("max_abs_eigenvalue") or np.nan for e in inc], "o-", label="max |lambda|")
    ax.set_ylabel("max |lambda|")
    ax2 = ax.twinx()
    ax2.plot(x, [e.get("gait_sensitivity_norm") or np.nan for e in inc], "s--", color="C3",
             label="GSN")
    ax2.set_ylabel("gait sensitivity norm", color="C3")
    ax.set_title("local stability")
    col = doc.get("map_column") or []
    if col:
        axes[1].plot([c["slope_deg"] for c in col],
                     [(c["max_step_down"] or np.nan) * step_scale for c in col], "-",
                     color="0.6", lw=1, label="step down, maps' incline axis")
    for k, lab in (("max_step_down", "step down"), ("max_step_up", "step up")):
        axes[1].plot(x, [(e.get(k) or np.nan) * step_scale for e in inc], "o-", label=lab)
    axes[1].set_ylabel(f"largest survived [{step_unit}]")
    axes[1].set_title("floor steps")
    axes[1].legend()
    for k, lab in (("max_push_forward", "forward"), ("max_push_backward", "backward")):
        axes[2].plot(x, [e.get(k) or np.nan for e in inc], "o-", label=lab)
    axes[2].set_ylabel(f"largest survived push [{u['push']}]")
    axes[2].set_title(f"hip push at {doc.get('push_phase', 0.5):g} of the step")
    axes[2].legend()
    for a in axes:
        a.set_xlabel("incline [deg]")
        a.grid(alpha=0.3)
    return _png(fig)


def rough_figure(curve: Mapping, units: Mapping) -> bytes:
    """PNG: the rough-floor survival curve."""
    scale, unit = (1e3, "mm") if units["step"] == "m" else (1.0, units["step"])
    fig, ax = plt.subplots(figsize=(5.5, 3.4), constrained_layout=True)
    s = np.array(curve["sigmas"]) * scale
    ax.plot(s, curve["mean_steps"], "o-")
    ax.axhline(curve["max_steps"], color="0.6", lw=0.8, ls=":")
    ax.set_xlabel(f"floor roughness sigma_h [{unit}] (per footstep)")
    ax.set_ylabel("mean steps before a fall")
    ax.set_title(f"rough floor at {curve['slope_deg']:.3g} deg: {curve['trials']} walks per "
                 f"sigma, at most {curve['max_steps']} steps")
    ax.grid(alpha=0.3)
    return _png(fig)


def basin_figure(b: Mapping, title: str = "") -> bytes:
    """PNG: the basin slice coloured by outcome."""
    legend = b["legend"]
    codes = np.array(b["outcomes"])
    eu, ev = b["extent"]
    cmap = plt.get_cmap("tab10")
    colours = {o: ("#2ca02c" if o == Outcome.WALKS.value else cmap((i + 3) % 10))
               for i, o in enumerate(legend)}
    rgb = np.array([[matplotlib.colors.to_rgb(colours[legend[c]]) for c in row]
                    for row in codes])
    fig, ax = plt.subplots(figsize=(5.8, 4.8), constrained_layout=True)
    ax.imshow(rgb, origin="lower", extent=(-eu, eu, -ev, ev), aspect="auto",
              interpolation="nearest")
    ax.plot([0], [0], "k+", ms=12, mew=2)
    ax.set_xlabel(f"along {b['u_name']}")
    ax.set_ylabel(f"along {b['v_name']}")
    handles = [matplotlib.patches.Patch(color=colours[o], label=o) for o in legend]
    ax.legend(handles=handles, fontsize=8, loc="upper right")
    ax.set_title(title or f"basin slice at {b['slope_deg']:.3g} deg: "
                          f"{100 * b['returning_fraction']:.1f} % returns")
    return _png(fig)


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def write_design_document(out_dir: Path | str, doc: Mapping) -> list[Path]:
    """Write the document and its figures into ``<out_dir>/robustness/`` together."""
    outputs = OutputSet(out_dir)
    outputs.put_text(DISTURB_FILE, dumps_maps_json(round_floats(doc)))
    outputs.put_bytes(LIMITS_PNG, limits_figure(doc))
    if doc.get("rough_floor"):
        outputs.put_bytes(ROUGH_PNG, rough_figure(doc["rough_floor"], doc["units"]))
    if doc.get("basin"):
        outputs.put_bytes(BASIN_PNG, basin_figure(doc["basin"]))
    return outputs.commit().changed_paths


def read_document(out_dir: Path | str) -> dict | None:
    """``<out_dir>/robustness/disturbance.json`` (None when missing, unreadable or of
    another layout)."""
    try:
        doc = json.loads((Path(out_dir) / DISTURB_FILE).read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(doc, dict) or doc.get("version") != DOC_VERSION \
            or not isinstance(doc.get("inclines"), list):
        return None
    return doc


__all__ = ["BASIN_PNG", "DISTURB_DIR", "DISTURB_FILE", "DisturbOptions", "InclineGait",
           "LIMITS_PNG", "ROUGH_PNG", "Scales", "auto_sigmas", "basin_document",
           "basin_figure", "basin_plane", "basin_slice", "compute_design_document",
           "design_document", "design_inclines_deg", "design_key", "design_key_of",
           "design_model", "disturbance_criteria", "gate_rows", "stored_document", "incline_gaits", "limits_and_sensitivity",
           "limits_figure", "map_column", "no_gait_entry", "read_document", "rough_figure", "rough_floor_curve",
           "scales_of", "smallest", "write_design_document"]
