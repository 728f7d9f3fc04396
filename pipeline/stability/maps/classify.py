"""Classification of a map's cells: a period-one gait by Newton (:func:`fixed_point`,
:func:`solve_gait`), its confirmation (:func:`confirm_gait`), and the continuation method
on one column of slopes (:func:`classify_slopes`, steps 3-4 of
:mod:`pipeline.stability.maps`) or the thesis's walk (:func:`thesis_cell`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Iterable, Mapping, Sequence

import numpy as np

from pipeline.dynamics.gait import (NOISE_STALL_FACTOR, Gait, can_replay, continuation, gait_at,
                                    newton_fixed_point, walks)
from pipeline.dynamics.outcomes import Outcome
from pipeline.stability.maps.options import MapOptions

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
# A failed continuation step along a column is bisected this many times (gait.continuation
# bisects 3 times by default). Where a branch ends at a fold each bisection is one more
# failing Newton; the cells past the last converged one are classified by the walk
# fallback either way (the k map: identical cells; a failing Newton costs ~13 strides).
COLUMN_HALVINGS = 1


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


def confirm_gait(model, g: Gait, options: MapOptions) -> CellResult:
    """Label of a converged period-one gait: stable and the perturbed walk survives → WALKS."""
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


def solve_gait(model, slope: float, guess: np.ndarray) -> Gait:
    """Period-one gait near ``guess``: Newton, then (converged) the multipliers and
    metrics, as ``find_gait(..., settle_steps=0, try_period_two=False, central=False)``
    (without its repeated identical Newton from the same guess when the first fails; both
    use the noise-aware finite-difference step ``gait.fd_rel_step``)."""
    g = fixed_point(model, slope, guess)
    if g.outcome is not Outcome.CONVERGED:
        return g
    return _with_multipliers(model, g)


def _with_multipliers(model, g: Gait) -> Gait:
    """A converged gait of ``fixed_point`` completed with multipliers (forward
    differences from the converged map value: n map evaluations, not 2n) and metrics."""
    try:
        return gait_at(model, g.state, g.slope, 1, Outcome.CONVERGED, g.newton,
                       central=False)
    except ArithmeticError as e:  # e.g. a degenerate zero-time "gait" (standing still)
        return Gait(Outcome.NO_FIXED_POINT, g.slope, tuple(model.state_names),
                    reason=f"gait search failed: {type(e).__name__}: {e}")


def jacobian_of(g: Gait | None) -> np.ndarray | None:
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


def fixed_point(model, slope: float, guess: np.ndarray, J0: np.ndarray | None = None) -> Gait:
    """A period-one fixed point by Newton only (outcome CONVERGED with ``state`` and
    ``newton``, no multipliers: for continuation steps whose result is not reported).
    ``J0``: a neighbouring fixed point's ∂P/∂x to start Newton from (see
    :func:`pipeline.dynamics.gait.newton_fixed_point`)."""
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


def thesis_cell(model, spec, slope: float, options: MapOptions) -> CellResult:
    """The thesis method's cell: ``confirm_steps`` steps (at least one) from
    ``spec.thesis_state(slope)``; walks when all succeed, with the step length [m] and
    speed [m/s] as the means of the last two steps; no multipliers."""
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
    """Continuation method on one column of ``slopes`` (see :mod:`pipeline.stability.maps`).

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
            last_J = [jacobian_of(g)]   # Newton starts from the latest neighbour's ∂P/∂x
            cell_J = [] if g.jacobian is None else [(slopes[i], g.jacobian)]

            def solve(s, x, _i=i, _g=g, _last=last_J, _cell=cell_J):
                if s == slopes[_i]:
                    return _g
                gg = fixed_point(model, s, x, predict_jacobian(_cell, s, _last[0]))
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
                    _last[0] = jacobian_of(gg)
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
            g = solve_gait(model, slopes[i], np.asarray(x, dtype=float))
            if g.outcome is Outcome.CONVERGED and g.stable:
                gaits[i] = g
            continue
        g = solve_gait(model, slopes[i], np.asarray(x, dtype=float))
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
        g = solve_gait(model, slopes[j], end)
        if g.outcome is Outcome.CONVERGED:
            branch(j, g)
        else:
            cells[j] = CellResult(Outcome.NO_GAIT, None, None, None, w.n_steps,
                                  f"walked {w.n_steps} steps; no period-one gait ({g.reason})")
    for j in range(n):
        if gaits[j] is not None:
            cells[j] = confirm_gait(model, gaits[j], options)
        elif j in skipped or cells[j] is None:
            cells[j] = None
    return gaits, cells


__all__ = ["COLUMN_HALVINGS", "CellResult", "NEWTON", "NEWTON_TOL", "NEWTON_TOL_REPLAY",
           "classify_slopes", "confirm_gait", "fixed_point", "jacobian_of", "predict_jacobian",
           "solve_gait", "thesis_cell"]
