"""Continuation of a gait along a parameter or the slope, and the slope range on which a
walker walks (:func:`find_slope_range`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
from tqdm import tqdm

from pipeline.dynamics.gait_search import Gait, find_gait
from pipeline.dynamics.outcomes import Outcome, StepModel


@dataclass
class Continuation:
    """Gaits along a list of parameter values (``values[i]`` ↔ ``gaits[i]``, None = not reached)."""

    values: list[float]
    gaits: list[Gait | None]

    def walking(self) -> list[float]:
        return [v for v, g in zip(self.values, self.gaits) if g is not None and g.walks]

    def stable(self) -> list[float]:
        return [v for v, g in zip(self.values, self.gaits)
                if g is not None and g.walks and g.stable]


def continuation(solve: Callable[[float, np.ndarray], Gait], values: Sequence[float],
                 x0: np.ndarray, *, max_halvings: int = 3, progress: bool = False,
                 desc: str = "continuation") -> Continuation:
    """Natural-parameter continuation: ``solve(value, guess)`` at each value in order.

    The guess is extrapolated from the last converged states: the cubic through the last
    four (lower orders through fewer; after the first, the state itself; on a column of
    the kneed maps a cubic starts Newton 10× closer than a quadratic, a quartic further
    away). On failure the interval from the last converged value is bisected,
    recursively up to ``max_halvings`` levels (intermediate solutions are not reported);
    if it still fails, the branch has ended: that value gets the failed Gait and the
    remaining ones None. Only period-one gaits (CONVERGED) continue a branch; the first
    value must converge from ``x0`` or the continuation stops there.
    """
    vals = [float(v) for v in values]
    gaits: list[Gait | None] = [None] * len(vals)
    bar = None
    if progress:
        bar = tqdm(total=len(vals), desc=desc, unit="pt", leave=False)
    x_start = np.asarray(x0, dtype=float)
    hist: list[tuple[float, np.ndarray]] = []   # the last four converged (value, state)

    def predict(v: float) -> np.ndarray:
        """Lagrange extrapolation through the last (up to) four converged states."""
        if not hist:
            return x_start
        if len(hist) == 1:
            return hist[0][1]
        out = np.zeros_like(x_start)
        for i, (vi, xi) in enumerate(hist):
            w = 1.0
            for j, (vj, _) in enumerate(hist):
                if j != i:
                    w *= (v - vj) / (vi - vj)
            out += w * xi
        return out

    def accept(v: float, g: Gait) -> None:
        hist.append((v, np.asarray(g.state, dtype=float)))
        del hist[:-4]

    def reach(target: float, depth: int) -> Gait:
        g = solve(target, predict(target))
        if g.outcome is Outcome.CONVERGED:
            accept(target, g)
            return g
        if depth >= max_halvings or not hist:
            return g
        gm = reach(0.5 * (hist[-1][0] + target), depth + 1)
        if gm.outcome is not Outcome.CONVERGED:
            return g
        return reach(target, depth + 1)

    try:
        for i, v in enumerate(vals):
            g = reach(v, 0)
            gaits[i] = g
            if bar is not None:
                bar.update(1)
            if g.outcome is not Outcome.CONVERGED:
                break
    finally:
        if bar is not None:
            bar.close()
    return Continuation(vals, gaits)


def continue_in_slope(model: StepModel, slopes: Sequence[float], x0: np.ndarray, *,
                      progress: bool = False, settle_steps: int = 0, **kw) -> Continuation:
    """Continuation of a gait of ``model`` along ``slopes`` [rad] from the guess ``x0``.

    With ``settle_steps`` > 0, a value where Newton fails from the prediction is retried by
    walking that many strides from it and polishing (for maps that are non-smooth near the
    fixed point, e.g. a double-stance phase switching on and off)."""
    def solve(s: float, guess: np.ndarray) -> Gait:
        return find_gait(model, s, guess, settle_steps=settle_steps, try_period_two=False)
    return continuation(solve, slopes, x0, progress=progress, desc="slope", **kw)


def continue_in_parameter(model_factory: Callable[[float], StepModel], values: Sequence[float],
                          slope: float, x0: np.ndarray, *, progress: bool = False,
                          **kw) -> Continuation:
    """Continuation along a parameter: ``model_factory(value)`` builds the model at each value."""
    def solve(v: float, guess: np.ndarray) -> Gait:
        return find_gait(model_factory(v), slope, guess, settle_steps=0, try_period_two=False)
    return continuation(solve, values, x0, progress=progress, desc="parameter", **kw)


@dataclass
class SlopeRange:
    """Where a walker walks along a list of slopes (continuation both ways from a seed)."""

    slopes: list[float]
    gaits: list[Gait | None]
    seed_index: int | None

    def walking(self) -> list[float]:
        return [s for s, g in zip(self.slopes, self.gaits) if g is not None and g.walks]

    def stable(self) -> list[float]:
        return [s for s, g in zip(self.slopes, self.gaits)
                if g is not None and g.walks and g.stable]

    def interval(self, stable_only: bool = True) -> tuple[float, float] | None:
        """(min, max) slope of the contiguous run containing the seed; None if no seed."""
        if self.seed_index is None:
            return None
        ok = [g is not None and g.walks and (g.stable or not stable_only) for g in self.gaits]
        i = self.seed_index
        if not ok[i]:
            return None
        lo = hi = i
        while lo > 0 and ok[lo - 1]:
            lo -= 1
        while hi < len(ok) - 1 and ok[hi + 1]:
            hi += 1
        a, b = self.slopes[lo], self.slopes[hi]
        return (min(a, b), max(a, b))


def find_slope_range(model_factory: Callable[[], StepModel] | StepModel, slopes: Sequence[float],
                     x0: np.ndarray | None = None, *, seed_order: Sequence[int] | None = None,
                     progress: bool = False, settle_steps: int = 0) -> SlopeRange:
    """Range of ``slopes`` (sorted list, rad) on which the walker has a period-one gait.

    A seed gait is searched with ``find_gait`` (guess ``x0`` or the model's default) at the
    slopes in ``seed_order`` (default: from the middle outwards) until one converges; the
    branch is then continued to both ends of the list (``settle_steps``: see
    ``continue_in_slope``).
    """
    model = model_factory() if callable(model_factory) and not hasattr(model_factory, "step") \
        else model_factory
    sl = [float(s) for s in slopes]
    n = len(sl)
    if seed_order is None:
        mid = n // 2
        seed_order = sorted(range(n), key=lambda i: (abs(i - mid), i))
    gaits: list[Gait | None] = [None] * n
    seed = None
    for i in seed_order:
        g = find_gait(model, sl[i], x0)
        if g.outcome is Outcome.CONVERGED:
            seed, gaits[i] = i, g
            break
    if seed is None:
        return SlopeRange(sl, gaits, None)
    up = continue_in_slope(model, sl[seed:], gaits[seed].state, progress=progress,
                           settle_steps=settle_steps)
    down = continue_in_slope(model, sl[seed::-1], gaits[seed].state, progress=progress,
                             settle_steps=settle_steps)
    for k, g in enumerate(up.gaits):
        gaits[seed + k] = g
    for k, g in enumerate(down.gaits):
        if k:
            gaits[seed - k] = g
    return SlopeRange(sl, gaits, seed)
