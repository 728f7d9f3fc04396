"""The stride map of a ``StepModel`` and its finite-difference Jacobian.

Poincaré section: just after heel strike (the model's section state). The *stride map*
``P`` is one step for a model with equal legs (``model.symmetric``), otherwise two steps,
``stance="outer"`` then ``stance="inner"``; a period-one gait is a fixed point x* = P(x*).
A model that can replay its steps (:func:`can_replay`, e.g. the kneed walker's fast
engine) also gives a smooth stand-in for P near a state (:func:`local_stride_map`), on
which the finite differences are taken.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from pipeline.dynamics.outcomes import Outcome, StepModel, StepResult


@dataclass
class MapResult:
    """One application of the stride map (or of its ``n``-fold iterate)."""

    outcome: Outcome
    x: np.ndarray | None                  # section state after the stride(s); None on failure
    steps: list[StepResult]

    @property
    def time(self) -> float:
        return float(sum(s.t_step for s in self.steps))


def stances(model: StepModel, n_strides: int = 1) -> list[str]:
    """Stance legs of the steps in ``n_strides`` strides: ['outer'] or ['outer', 'inner']."""
    per = ["outer"] if model.symmetric else ["outer", "inner"]
    return per * n_strides


def _chain(step: Callable, x: np.ndarray, legs: Sequence) -> tuple[MapResult, list]:
    """Steps ``step(x, leg) -> (StepResult, extra)`` one after another along ``legs`` from
    ``x`` (n,), each from the last one's ``x_next``, up to the first failure (a None
    result, a step it refuses, counts as NONFINITE): the :class:`MapResult` and the extras
    of the steps taken."""
    steps: list[StepResult] = []
    extras: list = []
    xc = np.asarray(x, dtype=float)
    for leg in legs:
        r, extra = step(xc, leg)
        if r is None:
            return MapResult(Outcome.NONFINITE, None, steps), extras
        steps.append(r)
        extras.append(extra)
        if r.outcome is not Outcome.STEP:
            return MapResult(r.outcome, None, steps), extras
        if r.x_next is None or not np.all(np.isfinite(r.x_next)):
            return MapResult(Outcome.NONFINITE, None, steps), extras
        xc = np.asarray(r.x_next, dtype=float)
    return MapResult(Outcome.STEP, xc, steps), extras


def stride_map(model: StepModel, x: np.ndarray, slope: float, *, n_strides: int = 1,
               record: bool = False) -> MapResult:
    """Apply the stride map ``n_strides`` times from section state ``x`` (n,)."""
    def step(xc, stance):
        return model.step(xc, slope, stance=stance, record=record), None

    return _chain(step, x, stances(model, n_strides))[0]


LocalMap = Callable[[np.ndarray], "MapResult | None"]

# Relative finite-difference steps on a replayed (smooth) stride map: forward differences
# balance truncation (|∂²P| up to ~1e3 on the kneed walker) against ~1e-14 rounding at
# ~1e-8 (error ~1e-5); central ones at ~1e-6 (error ~1e-7).
REPLAY_REL_STEP = 1e-8
REPLAY_REL_STEP_CENTRAL = 1e-6
# A replay stands in for the map within this distance (‖x − x_recorded‖∞) of the state
# it was recorded at; Newton records afresh beyond it. Its residual floor (~1e-14 on the
# kneed walker) is the stall tolerance of Newton on replays.
REPLAY_RADIUS = 1e-4
REPLAY_STALL_TOL = 1e-12


def near_recording(x: np.ndarray, origin: np.ndarray | None) -> bool:
    """``x`` is within :data:`REPLAY_RADIUS` (∞-norm) of a replay's recorded ``origin``."""
    return origin is not None and \
        float(np.max(np.abs(np.asarray(x) - origin))) <= REPLAY_RADIUS


def can_replay(model: StepModel) -> bool:
    """Whether ``model`` can replay its steps (``model.can_replay`` and a ``replayer``,
    e.g. the kneed walker's fast engine)."""
    return bool(getattr(model, "can_replay", False)) and callable(getattr(model, "replayer", None))


def local_stride_map(model: StepModel, x: np.ndarray, slope: float, *, n_strides: int = 1
                     ) -> tuple[MapResult, LocalMap | None]:
    """The stride map at ``x`` (n,) and a smooth stand-in for it near ``x``: the
    composition of the model's step replays (``model.replayer``, e.g.
    :meth:`pipeline.dynamics.kneed.KneedWalker.replayer`), which re-run each step with the
    decisions (step sizes, orders, …) the step from ``x`` took. None when the model
    cannot replay its steps or the map fails."""
    if not can_replay(model):
        return stride_map(model, x, slope, n_strides=n_strides), None

    def record(xc, stance):
        return model.replayer(xc, slope, stance=stance)

    res, fns = _chain(record, x, stances(model, n_strides))
    if res.x is None or any(f is None for f in fns):
        return res, None

    def replay(xc, f):
        return f(xc), None

    def local(xp: np.ndarray) -> MapResult | None:
        r = _chain(replay, xp, fns)[0]
        return None if r.x is None else r

    return res, local


def fd_rel_step(model: StepModel, default: float = 1e-6) -> float:
    """Relative finite-difference step for ``model``'s stride map: 1e4 × its declared
    ``map_noise`` (the level to which the map is smooth), within [1e-6, 1e-4]; ``default``
    for a model that declares none. The noise then costs a forward difference about 1e-4:
    smaller steps lose to it, larger ones to truncation (the kneed walker's max |λ|
    against the reference engine's central differences: off by 1.4e-3 at 1e-6, 1.8e-4 at
    1e-5, 1.5e-3 at 1e-4)."""
    noise = float(getattr(model, "map_noise", 0.0))
    if noise <= 0.0:
        return default
    return min(1e-4, max(1e-6, 1e4 * noise))


def _fd_scale(x: np.ndarray, rel: float) -> np.ndarray:
    return rel * np.maximum(1.0, np.abs(x))


def map_jacobian(model: StepModel, x: np.ndarray, slope: float, *, n_strides: int = 1,
                 rel_step: float | None = None, central: bool = True,
                 px: np.ndarray | None = None, replay: bool = True,
                 local: LocalMap | None = None) -> np.ndarray | None:
    """Finite-difference Jacobian ∂P/∂x, (n, n); None if the map fails at a perturbed state.

    With ``replay`` (default) and a model that can replay its steps, the differences are
    taken on the smooth replayed map (:func:`local_stride_map`; ``local``: one already
    made at ``x``, with ``px`` its value there), default relative step
    :data:`REPLAY_REL_STEP` (forward) or :data:`REPLAY_REL_STEP_CENTRAL`; otherwise on
    the map itself, default :func:`fd_rel_step` (a replay that fails near ``x`` falls
    back to that). ``central`` uses 2n evaluations (error O(h²)); otherwise n forward
    differences from ``px`` = P(x) (computed if not given). Columns of the components a
    model declares in ``ignored_inputs`` (section-state indices its step overrides) are
    0 without evaluations.
    """
    x = np.asarray(x, dtype=float)
    if replay and local is None and can_replay(model):
        r, local = local_stride_map(model, x, slope, n_strides=n_strides)
        if r.x is None:
            return None
        px = r.x
    if local is not None:
        rel = rel_step or (REPLAY_REL_STEP_CENTRAL if central else REPLAY_REL_STEP)

        def L(xp):
            r = local(xp)
            return None if r is None else r.x

        J = _fd_jacobian(L, x, rel, central, px, model)
        if J is not None:
            return J
        px = None if central else px

    def P(xp):
        return stride_map(model, xp, slope, n_strides=n_strides).x

    return _fd_jacobian(P, x, fd_rel_step(model) if rel_step is None else rel_step, central,
                        px, model)


def _fd_jacobian(P: LocalMap, x: np.ndarray, rel: float, central: bool,
                 px: np.ndarray | None, model: StepModel) -> np.ndarray | None:
    n = x.size
    h = _fd_scale(x, rel)
    J = np.empty((n, n))
    ignored = set(getattr(model, "ignored_inputs", ()))
    if not central and px is None:
        px = P(x)
        if px is None:
            return None
    for j in range(n):
        if j in ignored:
            J[:, j] = 0.0
            continue
        e = np.zeros(n)
        e[j] = h[j]
        xp = P(x + e)
        if xp is None:
            return None
        if central:
            xm = P(x - e)
            if xm is None:
                return None
            J[:, j] = (xp - xm) / (2.0 * h[j])
        else:
            J[:, j] = (xp - px) / h[j]
    return J
