"""Stability maps: one swept parameter × the incline, each cell classified as walking or not.

A map (thesis Figs. 3-x, FACTS section 2) has a *parameter axis* (Table 3-2 range and step,
by default centred on the design's value, see :func:`parameter_axis`) and an *incline axis*
(``bom/targets.yaml`` ``map_incline_deg``; slopes in rad in the model's own convention, for
the kneed walker negative = downhill). Every cell gets a :class:`Outcome`.

Methods (:class:`Method`)
-------------------------
``CONTINUATION`` (default): a cell *walks* when a stable period-one gait (fixed point of the
stride map with max |λ| < 1, :mod:`pipeline.dynamics.gait`) is found by continuation from a
neighbouring cell and a forward walk of ``confirm_steps`` steps from the fixed point scaled
by (1 + ``confirm_perturbation``) survives. Algorithm:

1. *seed*: a period-one gait of the design walker, searched with ``find_gait`` from the
   model's initial guess (Table 3-1 for the kneed walker) at the inclines nearest the middle
   of the required walking interval;
2. *spine*: continuation in the parameter at the seed incline, from the design column to
   both ends of the axis (one sequential job per map);
3. *columns* (in parallel): for each parameter value, continuation in slope from the spine's
   fixed point both ways; a column the spine did not reach is seeded with the converged
   fixed points of a finished neighbour column (waves outwards);
4. inside a column, a cell the continuation did not reach is classified by a forward walk
   of ``confirm_steps`` steps from the nearest fixed point of the column (or, with none,
   the initial guess): its failure outcome labels the cell; if it survives, Newton polishes
   the state reached and, if that converges, a new branch is continued from there.

Unstable period-one gaits are labelled by the failure of the perturbed walk from them (or
``UNSTABLE`` if that walk survives). ``NO_GAIT``: the walk survived but no period-one gait
was found (e.g. period two or chaotic).

``THESIS``: as the thesis did, a cell walks when ``confirm_steps`` steps from the model's
initial state (Table 3-1) at that incline all succeed; step length and speed are the means
of the last two steps; no multipliers.

Cells run in parallel by parameter column (:class:`Executor`: inline, local processes, or a
Dask cluster). Results are cached per map in ``.cache/maps/`` (:class:`MapCache`), keyed by
the sha256 of the parameter, the walker parameters, the grid, the options and the
behaviour versions (``KneedSpec.version``: the engine's and ``MAPS_VERSION``).
"""

from __future__ import annotations

import concurrent.futures as cf
import enum
import math
import os
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from pipeline.core.atomic import dumps_json, write_text
from pipeline.core.cache import digest, jsonable
from pipeline.model import LEG_NAMES, SPECS, PlanarWalker
from pipeline.dynamics.gait import (NOISE_STALL_FACTOR, Gait, can_replay,
                                  continuation, find_gait, gait_at, newton_fixed_point, walks)
from pipeline.dynamics.outcomes import Outcome, StepResult

# Behaviour version of the classification: this module and the Newton, continuation and
# walks of pipeline.dynamics.gait. Bump it when a cell's result changes (guarded by
# tests/test_engine_version.py).
MAPS_VERSION = 6
# Newton in the maps. A model may declare ``map_noise``: the level to which its stride
# map is smooth (an integrated map: about its integration tolerance, through step-size
# decisions); Newton converges at max(NEWTON_TOL, 10 × map_noise), where the residual is
# hardly above the noise, and accepts a stall there (newton_fixed_point's stall_tol).
# The fixed point is then within about 1e-8 (1e-9 noise): 1e-3 of the multipliers' relative
# finite-difference step (gait.fd_rel_step: 1e-5), so their base point is exact enough.
NEWTON_TOL = 1e-10
# On replayed maps (no noise floor): ‖P(x) − x‖∞ ≤ 1e-8 puts x within ~1e-8 of the fixed
# point, which moves max |λ| by ~1e-5 (|∂²P| ~ 1e3); from the continuation's predictor
# (residual ~1e-6, Jacobian extrapolated) that is one Newton iteration.
NEWTON_TOL_REPLAY = 1e-8
NEWTON = dict(max_iter=15, max_halvings=4)

# The kneed walker's options in the maps (``KneedSpec``; given options override them): the
# stiff engaged-stop phase on the BDF after its first 12 decay times of the stop's fast
# mode on DOPRI5 (the knee's deceleration, which the BDF resolves only in ~190 small
# steps), at rtol 1e-7. The multipliers come from replayed steps
# (gait.local_stride_map), whose finite differences are exact for that discretisation,
# so the tolerance need not be tight for them: the fixed points are within ~3e-7 of
# DOPRI5's at rtol 1e-9 and max |λ| within ~2e-5 (docs/kneed_model.md), and a stride
# costs about a quarter. The decays stay below ln(1/rtol) ≈ 16: beyond, DOPRI5's last
# steps reach its stability limit, where its Jacobian no longer damps the fast mode
# (20 decays: max |λ| off by 5.5e-4 at -3°). rtol 1e-6 (10 decays) is 20 % faster with
# the graze check's labels, but its max |λ| is wrong at some shallow cells (m_B = 0.315,
# -1°: 0.574 against 0.282 from DOPRI5 at rtol 1e-9 and 0.272 at 1e-7; k = 1172.5,
# -1.5°: 0.173 against 0.140) and one label moves from walks to no_gait (L_B = 0.3615,
# -0.7°, where DOPRI5 at rtol 1e-9 walks).
MAP_ENGINE_OPTIONS = {"stiff_bdf": True, "stiff_start_decays": 12.0, "rtol": 1e-7,
                      "atol": 1e-9}
# A failed continuation step along a column is bisected this many times (gait.continuation
# bisects 3 times by default). Where a branch ends at a fold each bisection is one more
# failing Newton; the cells past the last converged one are classified by the walk
# fallback either way (the k map: identical cells; a failing Newton costs ~13 strides).
COLUMN_HALVINGS = 1

# Parameters swept by the maps (Table 3-2) and their physical lower bounds (None: signed).
MAP_PARAMETERS = ("I_H", "m_U", "I_U", "L_U", "l_U", "k", "d", "m_B", "I_B", "L_B", "l_B", "l_BX")
_LOWER_BOUND = {"I_H": 0.0, "m_U": 0.0, "I_U": 0.0, "L_U": 0.0, "k": 0.0, "d": 0.0, "m_B": 0.0,
                "I_B": 0.0, "L_B": 0.0, "l_U": None, "l_B": None, "l_BX": None}
HIP_PARAMETERS = ("M", "I_H", "g")


class Method(str, enum.Enum):
    CONTINUATION = "continuation"
    THESIS = "thesis"


class Legs(str, enum.Enum):
    """Which planar legs a leg parameter's map moves."""

    BOTH = "both"
    OUTER = "outer"
    INNER = "inner"


class Centre(str, enum.Enum):
    """Where a parameter axis sits: centred on the design value (width and step of the
    target range), or the target range itself."""

    DESIGN = "design"
    TARGET = "target"


@dataclass(frozen=True)
class MapOptions:
    """Classification options (see the module docstring)."""

    method: Method = Method.CONTINUATION
    confirm_steps: int = 30
    confirm_perturbation: float = 1e-3
    legs: Legs = Legs.BOTH
    centre: Centre = Centre.DESIGN
    seed_tries: int = 7
    confirm_converged_tol: float = 1e-4

    def __post_init__(self):
        object.__setattr__(self, "method", Method(self.method))
        object.__setattr__(self, "legs", Legs(self.legs))
        object.__setattr__(self, "centre", Centre(self.centre))
        if self.confirm_steps < 0:
            raise ValueError(f"confirm_steps must be >= 0, got {self.confirm_steps}")
        if not (0 <= self.confirm_perturbation < 0.5):
            raise ValueError("confirm_perturbation must be in [0, 0.5)")
        if not self.confirm_converged_tol >= 0:
            raise ValueError("confirm_converged_tol must be >= 0")


# ======================================================================= model specs
class KneedSpec:
    """The kneed walker (pipeline/dynamics/kneed.py) at ``walker`` with options.

    ``assign`` maps pass ``pipeline.model`` names (``"m_U"`` both legs, ``"outer.m_U"``).
    Slopes: rad, negative downhill (the kneed model's convention)."""

    kind = "kneed"

    def __init__(self, walker: PlanarWalker, engine: str = "fast",
                 options: Mapping[str, Any] | None = None):
        self.walker = walker
        self.engine = str(getattr(engine, "value", engine))
        self.options = dict(sorted({**MAP_ENGINE_OPTIONS, **(options or {})}.items()))

    def __getstate__(self):
        return {"walker": self.walker, "engine": self.engine, "options": self.options}

    def __setstate__(self, s):
        self.__dict__.update(s)

    def model(self, assign: Mapping[str, float] | None = None):
        from pipeline.dynamics.kneed import KneedWalker

        w = self.walker.with_values(dict(assign)) if assign else self.walker
        return KneedWalker(w, engine=self.engine, **self.options)

    def guess(self, slope: float) -> np.ndarray:
        """The walker's default guess at ``slope`` (nominal fixed points of its heel-strike
        convention; a bilateral state such as Table 3-1 does not start a unilateral gait)."""
        return np.asarray(self.model().default_guess(slope), dtype=float)

    def thesis_state(self, slope: float) -> np.ndarray:
        """Table 3-1 (the thesis's start for its walk-N-steps classification)."""
        from pipeline.dynamics.kneed import table_3_1_state

        return np.asarray(table_3_1_state(), dtype=float)

    def design_value(self, name: str, legs: Legs) -> float:
        """The design's value of ``name``: the hip's, one leg's, or the mean of both legs."""
        if name in HIP_PARAMETERS:
            return float(getattr(self.walker, name))
        if legs is Legs.BOTH:
            return 0.5 * sum(float(getattr(self.walker.leg(l), name)) for l in LEG_NAMES)
        return float(getattr(self.walker.leg(legs.value), name))

    def assignment(self, name: str, value: float, legs: Legs) -> dict[str, float]:
        """Parameter values of the column at axis value ``value``. ``BOTH`` shifts both legs
        by the same amount (value − mean design value), keeping any leg mismatch."""
        if name in HIP_PARAMETERS:
            return {name: float(value)}
        if legs is Legs.BOTH:
            delta = float(value) - self.design_value(name, legs)
            return {f"{l}.{name}": float(getattr(self.walker.leg(l), name)) + delta
                    for l in LEG_NAMES}
        return {f"{legs.value}.{name}": float(value)}

    def leg_values(self, name: str, value: float, legs: Legs) -> list[float]:
        return list(self.assignment(name, value, legs).values())

    def cache_key(self) -> Any:
        return {"kind": self.kind, "walker": self.walker.to_flat(), "engine": self.engine,
                "options": jsonable(self.options)}

    def version(self) -> dict[str, int]:
        """Behaviour versions the maps depend on (not source digests: an edit that keeps
        behaviour keeps the cache; tests/test_engine_version.py guards the versions)."""
        from pipeline.dynamics.kneed import ENGINE_VERSION

        return {"kneed_engine": ENGINE_VERSION}


class _OffsetSimplest:
    """Garcia's simplest walker on slope ``scale·slope + offset`` (a StepModel)."""

    def __init__(self, offset: float, scale: float = 1.0):
        from pipeline.dynamics.simplest import SimplestWalker

        self.base = SimplestWalker()
        self.offset = float(offset)
        self.scale = float(scale)
        self.state_names = self.base.state_names
        self.symmetric = True
        self.n_trivial_multipliers = 0
        self.min_step_length = self.base.min_step_length

    def step(self, x0, slope, *, stance="outer", record=False) -> StepResult:
        return self.base.step(x0, self.scale * slope + self.offset, stance=stance,
                              record=record)

    def default_guess(self, slope):
        return self.base.default_guess(self.scale * slope + self.offset)


class SimplestSpec:
    """The simplest walker (dimensionless, slope γ > 0 downhill) with two map parameters,
    ``slope_offset`` [rad] and ``slope_scale`` [-]: it walks on the effective slope
    scale·γ + offset, so a stable gait exists where 0 < scale·γ + offset < ≈0.0151
    (Garcia et al. 1998), a known region for testing the map machinery."""

    PARAMETERS = {"slope_offset": 0.0, "slope_scale": 1.0}

    kind = "simplest"
    walker = None

    def model(self, assign: Mapping[str, float] | None = None):
        assign = dict(assign or {})
        unknown = set(assign) - set(self.PARAMETERS)
        if unknown:
            raise ValueError(f"the simplest walker maps have only {sorted(self.PARAMETERS)}, "
                             f"got {sorted(unknown)}")
        return _OffsetSimplest(assign.get("slope_offset", 0.0), assign.get("slope_scale", 1.0))

    def guess(self, slope: float) -> np.ndarray:
        from pipeline.dynamics.simplest import SimplestWalker

        return SimplestWalker().default_guess(slope)

    def thesis_state(self, slope: float) -> np.ndarray:
        from pipeline.dynamics.simplest import GARCIA_LONG

        return np.array(GARCIA_LONG)

    def design_value(self, name: str, legs: Legs) -> float:
        return self.PARAMETERS[name]

    def assignment(self, name: str, value: float, legs: Legs) -> dict[str, float]:
        return {name: float(value)}

    def leg_values(self, name, value, legs):
        return [float(value)]

    def cache_key(self) -> Any:
        return {"kind": self.kind}

    def version(self) -> dict[str, int]:
        from pipeline.dynamics.simplest import ENGINE_VERSION

        return {"simplest_engine": ENGINE_VERSION}


# ======================================================================= axes
@dataclass(frozen=True)
class ParameterAxis:
    """A map's parameter axis. ``values`` (n,) in SI ``unit``; ``design`` and ``nominal``
    (thesis Table 3-2) values; ``width`` the target range's width (margins are shares of
    it); ``target_range`` the Table 3-2 range."""

    name: str
    unit: str
    values: tuple[float, ...]
    design: float
    nominal: float
    width: float
    target_range: tuple[float, float]
    step: float

    @property
    def design_index(self) -> int:
        return int(np.argmin(np.abs(np.asarray(self.values) - self.design)))


def axis_values(lo: float, hi: float, step: float, anchor: float) -> tuple[float, ...]:
    """Grid ``anchor + k·step`` inside [lo, hi] (a small tolerance keeps the ends)."""
    if not (step > 0 and hi >= lo):
        raise ValueError(f"bad axis: [{lo}, {hi}] step {step}")
    tol = 1e-9 * step
    k0 = math.ceil((lo - anchor - tol) / step)
    k1 = math.floor((hi - anchor + tol) / step)
    return tuple(float(anchor + k * step) for k in range(k0, k1 + 1))


def parameter_axis(spec, name: str, target_range: tuple[float, float], step: float,
                   nominal: float, options: MapOptions,
                   lower_bound: float | None = None) -> ParameterAxis:
    """The axis of ``name``'s map (see :class:`Centre`).

    DESIGN: the target range's width centred on the design value, shifted up if a leg's
    value would go below ``lower_bound`` (physical limit, e.g. 0 for a mass), on the grid
    design + k·step (so the design value is a column). TARGET: lo + k·step over the range.
    """
    lo, hi = map(float, target_range)
    width = hi - lo
    design = spec.design_value(name, options.legs)
    unit = SPECS[name].unit if name in SPECS else "rad"
    if options.centre is Centre.TARGET:
        vals = axis_values(lo, hi, step, lo)
    else:
        a, b = design - width / 2, design + width / 2
        if lower_bound is not None:
            legs_min = min(spec.leg_values(name, a, options.legs))
            if legs_min < lower_bound:
                shift = lower_bound - legs_min
                a, b = a + shift, b + shift
        vals = axis_values(a, b, step, design)
    if lower_bound is not None:
        vals = tuple(v for v in vals if min(spec.leg_values(name, v, options.legs)) >= lower_bound
                     and (lower_bound != 0.0 or name in ("I_H", "I_U", "I_B", "k", "d")
                          or min(spec.leg_values(name, v, options.legs)) > 0))
    if not vals:
        raise ValueError(f"map axis of {name} is empty")
    return ParameterAxis(name, unit, vals, design, float(nominal), width, (lo, hi), float(step))


@dataclass(frozen=True)
class MapRequest:
    """One map to compute: its parameter axis and the slopes [rad, model convention]."""

    axis: ParameterAxis
    slopes: tuple[float, ...]
    seed_slopes: tuple[float, ...] = ()   # slopes to try for the seed, in order


# ======================================================================= cells
@dataclass(frozen=True)
class CellResult:
    """One cell: label, max |λ| (None when no period-one gait), step length [m] and speed
    [m/s] (model units), steps completed by the classifying walk, and a short detail."""

    label: Outcome
    max_abs_eigenvalue: float | None = None
    step_length: float | None = None
    speed: float | None = None
    walk_steps: int = 0
    detail: str = ""

    @property
    def walks(self) -> bool:
        return self.label.walks

    def to_dict(self) -> dict:
        f = lambda v: None if v is None or not math.isfinite(v) else float(v)  # noqa: E731
        return {"label": self.label.value, "max_abs_eigenvalue": f(self.max_abs_eigenvalue),
                "step_length": f(self.step_length), "speed": f(self.speed),
                "walk_steps": int(self.walk_steps), "detail": self.detail}

    @classmethod
    def from_dict(cls, d: Mapping) -> "CellResult":
        return cls(Outcome(d["label"]), d.get("max_abs_eigenvalue"), d.get("step_length"),
                   d.get("speed"), int(d.get("walk_steps", 0)), d.get("detail", ""))


def _confirm(model, g: Gait, options: MapOptions) -> CellResult:
    """Outcome a converged period-one gait: stable and the perturbed walk survives → WALKS."""
    lam = g.max_abs_eigenvalue
    if lam is None:
        return CellResult(Outcome.NO_GAIT, None, g.step_length, g.speed, 0,
                          g.reason or "no multipliers")
    n = options.confirm_steps
    x = np.asarray(g.state) * (1.0 + options.confirm_perturbation)
    early = options.confirm_converged_tol > 0 and g.stable
    w = walks(model, x, g.slope, n, record=False,
              fixed_point=np.asarray(g.state) if early else None,
              converged_tol=options.confirm_converged_tol) if n else None
    steps = n if w is None else w.n_steps
    if w is not None and not w.survived:
        return CellResult(w.outcome, lam, g.step_length, g.speed, steps,
                          f"{'stable' if g.stable else 'unstable'} gait; perturbed walk: "
                          f"{w.outcome.value} at step {w.n_steps + 1}")
    if not g.stable:
        return CellResult(Outcome.UNSTABLE, lam, g.step_length, g.speed, steps, "max|lambda| >= 1")
    detail = "" if w is None or w.converged_at is None else \
        f"back within {options.confirm_converged_tol:g} of the fixed point after {steps} steps"
    return CellResult(Outcome.WALKS, lam, g.step_length, g.speed, steps, detail)


def _solve(model, slope: float, guess: np.ndarray) -> Gait:
    """Period-one gait near ``guess``: Newton, then (converged) the multipliers and
    metrics, as ``find_gait(..., settle_steps=0, try_period_two=False, central=False)``
    (without its repeated identical Newton from the same guess when the first fails; both
    use the noise-aware finite-difference step ``gait.fd_rel_step``)."""
    g = _fixed_point(model, slope, guess)
    if g.outcome is not Outcome.CONVERGED:
        return g
    return _with_multipliers(model, g)


def _with_multipliers(model, g: Gait) -> Gait:
    """A converged gait of ``_fixed_point`` completed with multipliers (forward
    differences from the converged map value: n map evaluations, not 2n) and metrics."""
    try:
        return gait_at(model, g.state, g.slope, 1, Outcome.CONVERGED, g.newton,
                       central=False)
    except ArithmeticError as e:  # e.g. a degenerate zero-time "gait" (standing still)
        return Gait(Outcome.NO_FIXED_POINT, g.slope, tuple(model.state_names),
                    reason=f"gait search failed: {type(e).__name__}: {e}")


def _jacobian_of(g: Gait | None) -> np.ndarray | None:
    """The best ∂P/∂x estimate a converged gait carries (multipliers', else Newton's)."""
    if g is None or g.outcome is not Outcome.CONVERGED:
        return None
    if g.jacobian is not None:
        return g.jacobian
    return None if g.newton is None else g.newton.jacobian


def predict_jacobian(cells: Sequence[tuple[float, np.ndarray]], s: float,
                     fallback: np.ndarray | None) -> np.ndarray | None:
    """∂P/∂x at slope ``s`` for Newton's start: linear in the slope through the last two
    cells' multiplier Jacobians ``cells`` [(slope, J (n, n))] (the neighbour's own is
    off by O(Δs) and makes Newton converge only linearly, about 30-fold per
    iteration on the kneed maps); ``fallback`` with fewer than two."""
    if len(cells) < 2 or cells[-1][1] is None or cells[-2][1] is None:
        return fallback
    (s0, J0), (s1, J1) = cells[-2], cells[-1]
    if s1 == s0:
        return J1
    return J1 + (J1 - J0) * ((s - s1) / (s1 - s0))


def _fixed_point(model, slope: float, guess: np.ndarray, J0: np.ndarray | None = None) -> Gait:
    """A period-one fixed point by Newton only (outcome CONVERGED with ``state`` and
    ``newton``, no multipliers: for continuation steps whose result is not reported).
    ``J0``: a neighbouring fixed point's ∂P/∂x to start Newton from (see
    :func:`newton_fixed_point`)."""
    names = tuple(model.state_names)
    try:
        if can_replay(model):   # Newton on replays: smooth
            kw = dict(tol=NEWTON_TOL_REPLAY)
        else:
            noise = float(getattr(model, "map_noise", 0.0))
            kw = dict(tol=max(NEWTON_TOL, NOISE_STALL_FACTOR * noise),
                      stall_tol=NOISE_STALL_FACTOR * noise)
        nr = newton_fixed_point(model, np.asarray(guess, dtype=float), slope, J0=J0,
                                **kw, **NEWTON)
    except ArithmeticError as e:
        return Gait(Outcome.NO_FIXED_POINT, slope, names,
                    reason=f"gait search failed: {type(e).__name__}: {e}")
    if not nr.converged:
        return Gait(Outcome.NO_FIXED_POINT, slope, names, newton=nr,
                    reason=f"Newton: {nr.stop.value} (|F| {nr.residual:.3g})")
    return Gait(Outcome.CONVERGED, slope, names, state=nr.x.copy(), newton=nr)


@dataclass
class ColumnJob:
    """One parameter column: the spec, the column's assignment, slopes, seeds
    (index, state) tried in order, and the options."""

    map_name: str
    column: int
    spec: Any
    assign: dict
    slopes: tuple[float, ...]
    seeds: list[tuple[int, np.ndarray]]
    options: MapOptions
    skip: tuple[int, ...] = ()
    fallback: bool = True
    repair: bool = False


@dataclass
class ColumnOut:
    map_name: str
    column: int
    cells: list[CellResult]
    states: list[np.ndarray | None]   # converged period-one fixed points (section states)
    stable: list[bool]
    seconds: float
    repair: bool = False


def run_column(job: ColumnJob) -> ColumnOut:
    """Classify every cell of a column (module docstring, steps 3–4, or the thesis method)."""
    t0 = time.perf_counter()
    model = job.spec.model(job.assign)
    if job.options.method is Method.THESIS:
        cells = [_thesis_cell(model, job.spec, s, job.options) for s in job.slopes]
        return ColumnOut(job.map_name, job.column, cells, [None] * len(cells),
                         [False] * len(cells), time.perf_counter() - t0)
    gaits, cells = classify_slopes(model, job.slopes, job.seeds, job.spec.guess, job.options,
                                   job.skip, job.fallback)
    states = [None if g is None else np.asarray(g.state) for g in gaits]
    stable = [g is not None and g.stable for g in gaits]
    return ColumnOut(job.map_name, job.column, cells, states, stable, time.perf_counter() - t0,
                     job.repair)


def _thesis_cell(model, spec, slope: float, options: MapOptions) -> CellResult:
    n = max(options.confirm_steps, 1)
    w = walks(model, spec.thesis_state(slope), slope, n, record=False)
    if not w.survived:
        return CellResult(w.outcome, None, None, None, w.n_steps,
                          f"{w.outcome.value} at step {w.n_steps + 1}")
    last = w.steps[-2:]
    lengths = [s.metrics.get("step_length") for s in last]
    ttot = sum(s.t_step for s in last)
    sl = sum(lengths) / len(last) if None not in lengths else None
    sp = sum(lengths) / ttot if None not in lengths and ttot > 0 else None
    return CellResult(Outcome.WALKS, None, sl, sp, w.n_steps, "")


def classify_slopes(model, slopes: Sequence[float], seeds: Sequence[tuple[int, np.ndarray]],
                    guess: Callable[[float], np.ndarray], options: MapOptions,
                    skip: Iterable[int] = (), fallback: bool = True
                    ) -> tuple[list[Gait | None], list[CellResult | None]]:
    """Continuation method on one column of ``slopes`` (see the module docstring).

    Cells in ``skip`` are left alone (branches stop there; their result is None); with
    ``fallback`` False, cells no branch reached are not walked (None). Returns the
    converged period-one gaits (None elsewhere) and the cells' results.
    """
    n = len(slopes)
    gaits: list[Gait | None] = [None] * n
    cells: list[CellResult | None] = [None] * n
    skipped = set(skip)
    _SKIP = CellResult(Outcome.NO_GAIT, detail="skipped")
    for j in skipped:
        cells[j] = _SKIP

    def branch(i: int, g: Gait) -> None:
        gaits[i] = g
        for d in (1, -1):
            idx = []
            j = i + d
            while 0 <= j < n and gaits[j] is None and cells[j] is None:
                idx.append(j)
                j += d
            if not idx:
                continue
            vals = [slopes[i]] + [slopes[j] for j in idx]
            cell_of = {v: j for v, j in zip(vals[1:], idx)}
            last_J = [_jacobian_of(g)]   # Newton starts from the latest neighbour's ∂P/∂x
            cell_J = [] if g.jacobian is None else [(slopes[i], g.jacobian)]

            def solve(s, x, _i=i, _g=g, _last=last_J, _cell=cell_J):
                if s == slopes[_i]:
                    return _g
                gg = _fixed_point(model, s, x, predict_jacobian(_cell, s, _last[0]))
                if gg.outcome is Outcome.CONVERGED:
                    j = cell_of.get(s)
                    if j is not None:
                        # multipliers only for the cells (not the halved continuation steps)
                        gm = _with_multipliers(model, gg)
                        if gm.outcome is Outcome.CONVERGED:
                            gaits[j] = gm
                            gg = gm
                            if gm.jacobian is not None:
                                _cell.append((s, gm.jacobian))
                                del _cell[:-2]
                    _last[0] = _jacobian_of(gg)
                return gg
            continuation(solve, vals, g.state, max_halvings=COLUMN_HALVINGS)

    for i, x in seeds:
        if cells[i] is not None:
            continue
        if gaits[i] is not None:
            if gaits[i].stable:
                continue
            # a branch reached this seed's cell with an unstable gait: it may have jumped
            # to another branch; the seed's own (stable) gait wins
            g = _solve(model, slopes[i], np.asarray(x, dtype=float))
            if g.outcome is Outcome.CONVERGED and g.stable:
                gaits[i] = g
            continue
        g = _solve(model, slopes[i], np.asarray(x, dtype=float))
        if g.outcome is Outcome.CONVERGED:
            branch(i, g)
    # cells not reached: walk from the nearest fixed point (or the guess)
    while fallback:
        todo = [j for j in range(n) if gaits[j] is None and cells[j] is None]
        if not todo:
            break
        known = [j for j in range(n) if gaits[j] is not None]
        if known:
            j = min(todo, key=lambda t: (min(abs(t - k) for k in known), t))
            k = min(known, key=lambda k: (abs(j - k), k))
            x0 = gaits[k].state
        else:
            j = todo[0]
            seed_states = [x for i, x in seeds if i == j] or [x for _, x in seeds]
            x0 = seed_states[0] if seed_states else guess(slopes[j])
        x0 = np.asarray(x0, dtype=float)
        nsteps = max(options.confirm_steps, 1)
        w = walks(model, x0, slopes[j], nsteps, record=False)
        if not w.survived:
            cells[j] = CellResult(w.outcome, None, None, None, w.n_steps,
                                  f"walk from a neighbouring gait: {w.outcome.value} at step "
                                  f"{w.n_steps + 1}")
            continue
        end = w.states[-1] if model.symmetric else w.states[-1 - (len(w.states) - 1) % 2]
        g = _solve(model, slopes[j], end)
        if g.outcome is Outcome.CONVERGED:
            branch(j, g)
        else:
            cells[j] = CellResult(Outcome.NO_GAIT, None, None, None, w.n_steps,
                                  f"walked {w.n_steps} steps; no period-one gait ({g.reason})")
    for j in range(n):
        if gaits[j] is not None:
            cells[j] = _confirm(model, gaits[j], options)
        elif j in skipped or cells[j] is None:
            cells[j] = None
    return gaits, cells


# ======================================================================= seed and spine
@dataclass
class SeedJob:
    spec: Any
    slopes: tuple[float, ...]
    order: tuple[int, ...]
    tries: int


def run_seed(job: SeedJob) -> tuple[float, np.ndarray] | None:
    """A period-one gait of the design walker: (slope, state) or None."""
    model = job.spec.model()
    for i in job.order[: job.tries]:
        s = job.slopes[i]
        try:
            g = find_gait(model, s, job.spec.guess(s))
        except ArithmeticError:
            continue
        if g.outcome is Outcome.CONVERGED:
            return float(s), np.asarray(g.state)
    return None


@dataclass
class SpineJob:
    map_name: str
    spec: Any
    assigns: list[dict]
    start: int
    slope: float
    state: np.ndarray


def run_spine(job: SpineJob) -> tuple[str, list[np.ndarray | None]]:
    """Continuation in the parameter at ``job.slope`` from column ``start`` both ways.

    The continuation runs over the (fractional) column index; a halved step uses the
    linearly interpolated assignment."""
    n = len(job.assigns)
    out: list[np.ndarray | None] = [None] * n

    def model_at(v: float):
        lo = min(int(math.floor(v)), n - 1)
        hi = min(lo + 1, n - 1)
        t = v - lo
        a = {k: (1 - t) * job.assigns[lo][k] + t * job.assigns[hi][k] for k in job.assigns[lo]}
        return job.spec.model(a)

    g0 = _fixed_point(model_at(job.start), job.slope, job.state)
    if g0.outcome is not Outcome.CONVERGED:
        return job.map_name, out
    out[job.start] = np.asarray(g0.state)
    last_J: list[np.ndarray | None] = [None]

    def solve(v: float, x: np.ndarray) -> Gait:
        if abs(v - job.start) < 1e-12:
            return g0
        g = _fixed_point(model_at(v), job.slope, x, last_J[0])
        if g.outcome is Outcome.CONVERGED:
            last_J[0] = _jacobian_of(g)
        return g

    for idx in (list(range(job.start, n)), list(range(job.start, -1, -1))):
        if len(idx) < 2:
            continue
        last_J[0] = _jacobian_of(g0)
        c = continuation(solve, [float(k) for k in idx], g0.state)
        for k, g in zip(idx, c.gaits):
            if g is not None and g.outcome is Outcome.CONVERGED:
                out[k] = np.asarray(g.state)
    return job.map_name, out


# ======================================================================= results
@dataclass
class MapResult:
    """A computed map: axes, cells (n_param, n_slope), options and its cache key."""

    axis: ParameterAxis
    slopes: tuple[float, ...]
    cells: list[list[CellResult]]
    options: MapOptions
    key: str
    cached: bool = False
    seconds: float = 0.0

    @property
    def name(self) -> str:
        return self.axis.name

    def walk_mask(self) -> np.ndarray:
        """(n_param, n_slope) bool: the cell walks."""
        return np.array([[c.walks for c in col] for col in self.cells], dtype=bool)

    def metric(self, name: str) -> np.ndarray:
        """(n_param, n_slope) float array of a cell metric (NaN where absent)."""
        return np.array([[np.nan if getattr(c, name) is None else getattr(c, name)
                          for c in col] for col in self.cells], dtype=float)

    def to_dict(self) -> dict:
        a = self.axis
        return {
            "parameter": {"name": a.name, "unit": a.unit, "values": list(a.values),
                          "design": a.design, "nominal": a.nominal, "width": a.width,
                          "target_range": list(a.target_range), "step": a.step},
            "incline": {"slope_rad": list(self.slopes),
                        "incline_deg": [math.degrees(s) for s in self.slopes]},
            "options": jsonable(self.options),
            "cache_key": self.key,
            "labels": [[c.label.value for c in col] for col in self.cells],
            "walks": self.walk_mask().tolist(),
            "max_abs_eigenvalue": [[c.to_dict()["max_abs_eigenvalue"] for c in col]
                                   for col in self.cells],
            "step_length": [[c.to_dict()["step_length"] for c in col] for col in self.cells],
            "speed": [[c.to_dict()["speed"] for c in col] for col in self.cells],
            "walk_steps": [[c.walk_steps for c in col] for col in self.cells],
            "detail": [[c.detail for c in col] for col in self.cells],
        }

    @classmethod
    def from_dict(cls, d: Mapping, options: MapOptions, cached: bool = True) -> "MapResult":
        p = d["parameter"]
        axis = ParameterAxis(p["name"], p["unit"], tuple(p["values"]), p["design"],
                             p["nominal"], p["width"], tuple(p["target_range"]), p["step"])
        cells = []
        for i in range(len(axis.values)):
            col = []
            for j in range(len(d["incline"]["slope_rad"])):
                col.append(CellResult(Outcome(d["labels"][i][j]), d["max_abs_eigenvalue"][i][j],
                                      d["step_length"][i][j], d["speed"][i][j],
                                      int(d["walk_steps"][i][j]), d["detail"][i][j]))
            cells.append(col)
        return cls(axis, tuple(d["incline"]["slope_rad"]), cells, options, d["cache_key"], cached)


def map_key(spec, request: MapRequest, options: MapOptions) -> str:
    """sha256 of everything a map depends on."""
    return digest({"maps_version": MAPS_VERSION, "parameter": request.axis.name,
                   "axis": jsonable(request.axis), "slopes": list(request.slopes),
                   "seed_slopes": list(request.seed_slopes), "walker": spec.cache_key(),
                   "options": jsonable(options), "engine": spec.version()})


class MapCache:
    """JSON entries ``<dir>/<key>.json``; ``None`` directory = no cache."""

    def __init__(self, directory: Path | str | None):
        self.dir = None if directory is None else Path(directory)

    def get(self, key: str) -> dict | None:
        if self.dir is None:
            return None
        p = self.dir / f"{key}.json"
        if not p.is_file():
            return None
        import json
        try:
            return json.loads(p.read_text())
        except (OSError, ValueError):
            return None

    def put(self, key: str, data: dict) -> None:
        if self.dir is not None:
            write_text(self.dir / f"{key}.json", dumps_json(data))


def default_cache_dir(root: Path | str = ".") -> Path:
    """``$PDW_MAPS_CACHE_DIR`` or ``<root>/.cache/maps``."""
    env = os.environ.get("PDW_MAPS_CACHE_DIR")
    return Path(env) if env else Path(root).resolve() / ".cache" / "maps"


# ======================================================================= executors
class Executor:
    """``submit(fn, arg) -> future``; ``wait_first(futures) -> (done, pending)``."""

    def submit(self, fn, arg):  # pragma: no cover - interface
        raise NotImplementedError

    def wait_first(self, futures):  # pragma: no cover - interface
        raise NotImplementedError

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class InlineExecutor(Executor):
    """Runs each job at submission, in this process (jobs = 1)."""

    def submit(self, fn, arg):
        f = cf.Future()
        try:
            f.set_result(fn(arg))
        except BaseException as e:  # noqa: BLE001 - re-raised by result()
            f.set_exception(e)
        return f

    def wait_first(self, futures):
        return set(futures), set()


class LocalExecutor(Executor):
    """A ``concurrent.futures.ProcessPoolExecutor`` with ``jobs`` workers."""

    def __init__(self, jobs: int):
        self.pool = cf.ProcessPoolExecutor(max_workers=jobs)

    def submit(self, fn, arg):
        return self.pool.submit(fn, arg)

    def wait_first(self, futures):
        done, pending = cf.wait(futures, return_when=cf.FIRST_COMPLETED)
        return set(done), set(pending)

    def close(self):
        self.pool.shutdown(wait=True, cancel_futures=True)


class DaskExecutor(Executor):
    """A ``distributed.Client`` on ``address``, or on a new ``LocalCluster`` of ``jobs``
    single-threaded worker processes when no address is given."""

    def __init__(self, address: str | None = None, jobs: int | None = None):
        try:
            from distributed import Client, LocalCluster
        except ImportError as e:  # pragma: no cover
            raise RuntimeError("the dask executor needs `dask[distributed]`") from e
        self.cluster = None
        if address:
            self.client = Client(address)
        else:
            self.cluster = LocalCluster(n_workers=jobs or os.cpu_count() or 1,
                                        threads_per_worker=1, processes=True,
                                        dashboard_address=None)
            self.client = Client(self.cluster)

    def submit(self, fn, arg):
        return self.client.submit(fn, arg, pure=False)

    def wait_first(self, futures):
        from distributed import wait

        r = wait(list(futures), return_when="FIRST_COMPLETED")
        return set(r.done), set(r.not_done)

    def close(self):
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def make_executor(kind: str = "local", jobs: int | None = None,
                  scheduler: str | None = None) -> Executor:
    jobs = jobs or os.cpu_count() or 1
    if kind == "dask":
        return DaskExecutor(scheduler, jobs)
    if kind != "local":
        raise ValueError(f"unknown executor {kind!r}; allowed: local, dask")
    return InlineExecutor() if jobs <= 1 else LocalExecutor(jobs)


# ======================================================================= the scheduler
@dataclass
class _MapState:
    request: MapRequest
    key: str
    assigns: list[dict]
    cols: list[ColumnOut | None]
    spine: list[np.ndarray | None] | None = None
    submitted: set = field(default_factory=set)
    t0: float = field(default_factory=time.perf_counter)
    tried: set = field(default_factory=set)      # (column, slope index, source column)
    repairs_pending: int = 0
    rounds: int = 0


MAX_REPAIR_ROUNDS = 10


def _repair_jobs(st: "_MapState", spec, options: MapOptions) -> list[ColumnJob]:
    """Repair round: a cell that does not walk next to a walking cell of a neighbour column
    (same slope) is retried from that neighbour's stable fixed point (guards against a
    continuation that jumped to another branch, and fills pockets the spine missed)."""
    jobs = []
    n = len(st.cols)
    for c in range(n):
        col = st.cols[c]
        seeds = []
        for j, cell in enumerate(col.cells):
            if cell.walks:
                continue
            for nb in (c - 1, c + 1):
                if not (0 <= nb < n) or (c, j, nb) in st.tried:
                    continue
                other = st.cols[nb]
                if other.cells[j].walks and other.states[j] is not None:
                    st.tried.add((c, j, nb))
                    seeds.append((j, other.states[j]))
                    break
        if seeds:
            skip = tuple(j for j, cell in enumerate(col.cells) if cell.walks)
            jobs.append(ColumnJob(st.request.axis.name, c, spec, st.assigns[c],
                                  st.request.slopes, seeds, options, skip, False, True))
    return jobs


def _merge_repair(st: "_MapState", out: "ColumnOut") -> None:
    col = st.cols[out.column]
    for j, cell in enumerate(out.cells):
        if cell is not None and cell.walks and not col.cells[j].walks:
            col.cells[j] = cell
            col.states[j] = out.states[j]
            col.stable[j] = out.stable[j]


def seed_order(slopes: Sequence[float], preferred: Sequence[float]) -> tuple[int, ...]:
    """Slope indices nearest to the ``preferred`` slopes first (default: the middle)."""
    s = np.asarray(slopes, dtype=float)
    if len(preferred):
        target = float(np.mean(preferred))
    else:
        target = float(s[len(s) // 2])
    return tuple(int(i) for i in sorted(range(len(s)), key=lambda i: (abs(s[i] - target), i)))


def compute_maps(spec, requests: Sequence[MapRequest], options: MapOptions = MapOptions(), *,
                 executor: Executor | None = None, cache: MapCache | None = None,
                 progress: bool = False) -> dict[str, MapResult]:
    """Compute (or read from ``cache``) every requested map; returns name → MapResult."""
    cache = cache or MapCache(None)
    executor = executor or InlineExecutor()
    results: dict[str, MapResult] = {}
    states: dict[str, _MapState] = {}
    for r in requests:
        key = map_key(spec, r, options)
        hit = cache.get(key)
        if hit is not None:
            results[r.axis.name] = MapResult.from_dict(hit, options, cached=True)
            continue
        assigns = [spec.assignment(r.axis.name, v, options.legs) for v in r.axis.values]
        states[r.axis.name] = _MapState(r, key, assigns, [None] * len(assigns))
    if not states:
        return results
    total = sum(len(s.assigns) * len(s.request.slopes) for s in states.values())
    from tqdm import tqdm

    bar = tqdm(total=total, desc="maps", unit="cell", file=sys.stderr, disable=not progress,
               smoothing=0.05)
    pending: dict[Any, tuple[str, Any]] = {}

    def submit(kind, fn, job, tag):
        pending[executor.submit(fn, job)] = (kind, tag)

    def submit_column(st: _MapState, c: int, seeds):
        st.submitted.add(c)
        submit("column", run_column,
               ColumnJob(st.request.axis.name, c, spec, st.assigns[c], st.request.slopes,
                         seeds, options), st.request.axis.name)

    def wave(st: _MapState) -> None:
        """Submit unsubmitted columns next to finished ones, seeded by the neighbour."""
        n = len(st.assigns)
        for c in range(n):
            if c in st.submitted:
                continue
            for nb in (c - 1, c + 1):
                if 0 <= nb < n and st.cols[nb] is not None:
                    col = st.cols[nb]
                    seeds = [(j, x) for j, x in enumerate(col.states) if x is not None]
                    seeds.sort(key=lambda jx: (not col.stable[jx[0]],))
                    submit_column(st, c, seeds)
                    break

    try:
        if options.method is Method.THESIS:
            for st in states.values():
                for c in range(len(st.assigns)):
                    submit_column(st, c, [])
        else:
            r0 = next(iter(states.values())).request
            submit("seed", run_seed, SeedJob(spec, r0.slopes,
                                             seed_order(r0.slopes, r0.seed_slopes),
                                             options.seed_tries), None)
        while pending:
            done, _ = executor.wait_first(set(pending))
            for fut in done:
                kind, tag = pending.pop(fut)
                out = fut.result()
                if kind == "seed":
                    for st in states.values():
                        if out is None:
                            for c in range(len(st.assigns)):
                                submit_column(st, c, [])
                            continue
                        slope, x = out
                        j = int(np.argmin(np.abs(np.asarray(st.request.slopes) - slope)))
                        submit("spine", run_spine, SpineJob(
                            st.request.axis.name, spec, st.assigns,
                            st.request.axis.design_index, float(st.request.slopes[j]), x), j)
                elif kind == "spine":
                    name, spine = out
                    st = states[name]
                    st.spine = spine
                    for c, x in enumerate(spine):
                        if x is not None:
                            submit_column(st, c, [(tag, x)])
                    if not any(x is not None for x in spine):
                        c = st.request.axis.design_index
                        submit_column(st, c, [])
                else:
                    st = states[out.map_name]
                    if out.repair:
                        _merge_repair(st, out)
                        st.repairs_pending -= 1
                    else:
                        st.cols[out.column] = out
                        bar.update(len(out.cells))
                        wave(st)
                    if all(c is not None for c in st.cols) and st.repairs_pending == 0:
                        rep = (_repair_jobs(st, spec, options)
                               if st.rounds < MAX_REPAIR_ROUNDS else [])
                        if rep:
                            st.rounds += 1
                            st.repairs_pending = len(rep)
                            for job in rep:
                                submit("column", run_column, job, job.map_name)
                            continue
                        res = MapResult(st.request.axis, st.request.slopes,
                                        [c.cells for c in st.cols], options, st.key,
                                        seconds=time.perf_counter() - st.t0)
                        cache.put(st.key, res.to_dict())
                        results[out.map_name] = res
    finally:
        bar.close()
    return {r.axis.name: results[r.axis.name] for r in requests}


# ======================================================================= from targets
def incline_slopes(targets) -> tuple[float, ...]:
    """The maps' incline axis from ``Targets.map_incline`` [rad], kneed convention."""
    return tuple(float(s) for s in targets.map_incline.values_rad())


def requests_from_targets(spec, targets, options: MapOptions,
                          only: Iterable[str] | None = None) -> list[MapRequest]:
    """One MapRequest per swept parameter of ``targets`` (or those in ``only``)."""
    names = [n for n in MAP_PARAMETERS if n in targets.parameters
             and targets.parameters[n].range is not None and targets.parameters[n].step]
    if only:
        only = list(only)
        bad = [n for n in only if n not in names]
        if bad:
            raise ValueError(f"no map for {', '.join(bad)}; maps exist for {', '.join(names)}")
        names = [n for n in names if n in only]
    slopes = incline_slopes(targets)
    walk = tuple(sorted(targets.walk_incline_rad))
    out = []
    for n in names:
        t = targets.parameters[n]
        axis = parameter_axis(spec, n, t.range, t.step, t.nominal, options, _LOWER_BOUND.get(n))
        out.append(MapRequest(axis, slopes, walk))
    return out


def maps_document(results: Mapping[str, MapResult], targets=None) -> dict:
    """Content of ``generated/maps/maps.json``."""
    doc = {
        "labels": {l.value: d for l, d in _LABEL_DOC.items()},
        "units": {"slope_rad": "rad, negative downhill", "incline_deg": "deg",
                  "step_length": "m", "speed": "m/s along the slope",
                  "max_abs_eigenvalue": "largest Floquet multiplier modulus of the stride map"},
        "maps": {n: r.to_dict() for n, r in results.items()},
    }
    if targets is not None:
        doc["walk_incline_deg"] = list(targets.walk_incline_deg)
    return doc


def round_floats(obj: Any, digits: int = 9) -> Any:
    """``obj`` with every float rounded to ``digits`` significant digits (deterministic
    output independent of last-bit noise); other values unchanged."""
    if isinstance(obj, float):
        return float(f"{obj:.{digits}g}") if math.isfinite(obj) else obj
    if isinstance(obj, dict):
        return {k: round_floats(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [round_floats(v, digits) for v in obj]
    return obj


def dumps_maps_json(doc: Mapping) -> str:
    """Deterministic JSON of ``maps_document``: floats to 9 significant digits, sorted keys,
    lists of scalars on one line (one map column per line), trailing newline."""
    import json
    import re

    text = json.dumps(round_floats(doc), indent=1, sort_keys=True, allow_nan=False)
    flat = re.compile(r"\[\n\s*([^\[\]{}\n]*(?:,\n\s*[^\[\]{}\n]*)*)\n\s*\]")
    text = flat.sub(lambda m: "[" + re.sub(r",\n\s*", ", ", m.group(1)) + "]", text)
    return text + "\n"


_LABEL_DOC = {
    Outcome.WALKS: "stable period-one gait, confirmed by a forward walk",
    Outcome.UNSTABLE: "period-one gait with max|lambda| >= 1 (the walk from it survived)",
    Outcome.NO_GAIT: "survived the walk but no period-one gait found",
    Outcome.FALL: "fell (hip too low / contact past the foot arc)",
    Outcome.FLIGHT: "stance foot unloaded",
    Outcome.SLIP: "friction ratio above mu",
    Outcome.SCUFF: "swing foot hit the ground early",
    Outcome.KNEE_BUCKLE: "stance knee left its stop / touchdown with the swing knee unlocked",
    Outcome.TIMEOUT: "no heel strike in time",
    Outcome.NONFINITE: "the integration failed",
}


__all__ = ["CellResult", "Centre", "ColumnJob", "DaskExecutor", "Executor", "InlineExecutor",
           "KneedSpec", "Outcome", "Legs", "LocalExecutor", "MAP_PARAMETERS", "MapCache",
           "MapOptions", "MapRequest", "MapResult", "Method", "ParameterAxis", "SimplestSpec",
           "axis_values", "classify_slopes", "compute_maps", "default_cache_dir",
           "dumps_maps_json", "incline_slopes", "make_executor", "map_key", "maps_document",
           "parameter_axis", "predict_jacobian", "requests_from_targets", "round_floats",
           "run_column", "seed_order"]
