"""Fixed points of the stride map: damped Newton with Broyden updates
(:func:`newton_fixed_point`), on the replayed map where the model can replay its steps."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np

from pipeline.dynamics.gait_map import (REPLAY_REL_STEP, REPLAY_STALL_TOL, LocalMap, MapResult,
                                        can_replay, fd_rel_step, local_stride_map,
                                        map_jacobian, near_recording, stride_map)
from pipeline.dynamics.outcomes import Outcome, StepModel


class NewtonStop(str, enum.Enum):
    """Why Newton's iterations stopped."""

    CONVERGED = "converged"                # ‖F‖∞ ≤ tol
    STEP_FAILED = "step_failed"            # the map failed at the current iterate
    LINE_SEARCH = "line_search_failed"     # no damped step reduced ‖F‖
    SINGULAR = "singular_jacobian"         # DF not invertible
    MAX_ITERATIONS = "max_iterations"


@dataclass
class NewtonResult:
    x: np.ndarray
    stop: NewtonStop
    iterations: int
    residual: float                        # ‖P(x) − x‖∞ at the returned x
    step_outcome: Outcome | None = None    # the map's failure when stop is STEP_FAILED
    history: list[float] = field(default_factory=list)
    jacobian: np.ndarray | None = None     # last estimate of ∂Pⁿ/∂x (n, n), Broyden-updated
    local_map: LocalMap | None = field(default=None, repr=False, compare=False)
    local_origin: np.ndarray | None = field(default=None, repr=False, compare=False)
    value: MapResult | None = field(default=None, repr=False, compare=False)  # P at x

    def local_at(self, x: np.ndarray) -> LocalMap | None:
        """The replayed map Newton ended on, if it stands in for the map at ``x``."""
        return self.local_map if near_recording(x, self.local_origin) else None

    @property
    def converged(self) -> bool:
        return self.stop is NewtonStop.CONVERGED


NOISE_STALL_FACTOR = 10.0   # default stall_tol: this × the model's map_noise


def newton_fixed_point(model: StepModel, x0: np.ndarray, slope: float, *, n_strides: int = 1,
                       tol: float = 1e-10, max_iter: int = 40, rel_step: float | None = None,
                       max_halvings: int = 10, max_step: float = 0.5,
                       broyden: bool = True, J0: np.ndarray | None = None,
                       stall_tol: float | None = None, replay: bool = True) -> NewtonResult:
    """Damped Newton on F(x) = Pⁿ(x) − x from ``x0`` (n,).

    Each iteration solves DF·dx = −F, limits ‖dx‖∞ to ``max_step``, and halves dx (up to
    ``max_halvings`` times) until the map succeeds and ‖F‖∞ decreases. DF = J − I with a
    forward-difference J (:func:`map_jacobian`; relative step ``rel_step``, default its
    own); with ``broyden`` (default) J is computed once and then updated by
    Broyden's rank-one formula (one map evaluation per iteration instead of n + 1); it is
    recomputed by finite differences when two iterations in a row fail to halve ‖F‖∞ or
    the line search fails with it. ``J0`` (n, n): an estimate of ∂Pⁿ/∂x to start from
    (e.g. a neighbouring fixed point's multiplier Jacobian in a continuation) instead of
    finite differences; it is replaced by them as soon as it misleads.
    The returned ``jacobian`` is the last estimate of ∂Pⁿ/∂x (Broyden-updated).

    With ``replay`` (default) and a model that can replay its steps, P is evaluated by
    the replayed map (:func:`local_stride_map`) recorded at the latest state farther than
    :data:`REPLAY_RADIUS` from the previous recording (or where a replay fails): smooth,
    so Newton converges to ``tol`` without a noise floor (``stall_tol`` defaults to
    :data:`REPLAY_STALL_TOL`), and cheaper than the map. The result carries that map
    (``local_map``, recorded at ``local_origin``) for the multipliers.
    Without: ``stall_tol`` is the map's noise floor (an integrated map is smooth only to
    about its integration tolerance; default: 10 × the model's ``map_noise``, 0 if it
    declares none): once ‖F‖∞ ≤ ``stall_tol``, the line search halves at most twice
    and, if ‖F‖∞ still does not decrease, Newton stops CONVERGED there.
    Stops: CONVERGED when ‖F‖∞ ≤ ``tol``; STEP_FAILED if the map fails at ``x0``;
    SINGULAR; LINE_SEARCH; MAX_ITERATIONS.
    """
    replay = replay and can_replay(model)
    if stall_tol is None:
        stall_tol = REPLAY_STALL_TOL if replay else \
            NOISE_STALL_FACTOR * float(getattr(model, "map_noise", 0.0))
    if rel_step is None and not replay:
        rel_step = fd_rel_step(model, default=1e-7)
    local: list = [None, None]      # the replayed map and the state it was recorded at

    def evaluate(xt: np.ndarray) -> MapResult:
        if local[0] is not None and near_recording(xt, local[1]):
            rr = local[0](xt)
            if rr is not None:
                return rr
        if not replay:
            return stride_map(model, xt, slope, n_strides=n_strides)
        rr, loc = local_stride_map(model, xt, slope, n_strides=n_strides)
        if loc is not None:
            local[:] = [loc, xt.copy()]
        return rr

    x = np.asarray(x0, dtype=float).copy()
    r = evaluate(x)
    if r.x is None:
        return NewtonResult(x, NewtonStop.STEP_FAILED, 0, math.inf, r.outcome)
    F = r.x - x
    res = float(np.max(np.abs(F)))
    hist = [res]
    eye = np.eye(x.size)
    DF: np.ndarray | None = None if J0 is None else np.asarray(J0, dtype=float) - eye
    from_fd = False    # DF is a finite-difference Jacobian, possibly Broyden-updated
    slow = 0           # iterations in a row that did not halve ‖F‖∞

    def done(stop, it):
        jac = None if DF is None else DF + eye
        return NewtonResult(x, stop, it, res, history=hist, jacobian=jac,
                            local_map=local[0], local_origin=local[1], value=r)

    for it in range(1, max_iter + 1):
        if res <= tol:
            return done(NewtonStop.CONVERGED, it - 1)
        fresh = DF is None
        if fresh:
            kw = dict(n_strides=n_strides, central=False, px=r.x, replay=replay,
                      local=local[0] if near_recording(x, local[1]) else None)
            J = map_jacobian(model, x, slope, rel_step=rel_step, **kw)
            if J is None:
                J = map_jacobian(model, x, slope,
                                 rel_step=(rel_step or REPLAY_REL_STEP) * 1e-2, **kw)
            if J is None:
                return NewtonResult(x, NewtonStop.STEP_FAILED, it, res, None, hist)
            DF = J - eye
            from_fd, slow = True, 0
        try:
            dx = np.linalg.solve(DF, -F)
        except np.linalg.LinAlgError:
            dx = None
        if dx is None or not np.all(np.isfinite(dx)):
            if not fresh:
                DF = None
                continue
            return done(NewtonStop.SINGULAR, it)
        big = float(np.max(np.abs(dx)))
        if big > max_step:
            dx *= max_step / big
        noisy = res <= stall_tol
        for _ in range((min(max_halvings, 2) if noisy else max_halvings) + 1):
            xt = x + dx
            rt = evaluate(xt)
            if rt.x is not None:
                Ft = rt.x - xt
                rest = float(np.max(np.abs(Ft)))
                if rest < res:
                    break
            dx *= 0.5
        else:
            if noisy:
                return done(NewtonStop.CONVERGED, it)
            if not fresh:
                DF = None          # the secant model misled the search: start afresh
                continue
            return done(NewtonStop.LINE_SEARCH, it)
        if broyden:
            good = rest <= 0.5 * res
            slow = 0 if good else slow + 1
            DF = DF + np.outer(Ft - F - DF @ dx, dx) / float(dx @ dx)
            # a slow iteration: the estimate is poor; from a given J0 drop it at once, from
            # finite differences after a second one in a row
            if slow and (not from_fd or slow >= 2):
                DF = None
        else:
            DF = None
        x, r, F, res = xt, rt, Ft, rest
        hist.append(res)
    return done(NewtonStop.CONVERGED if res <= max(tol, stall_tol) else
                NewtonStop.MAX_ITERATIONS, max_iter)
