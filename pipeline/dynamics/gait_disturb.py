"""Disturbed walks from a gait: survival, the largest step and push survived, rough floors.

Generic over ``StepModel`` (a model whose ``step`` takes ``disturbance=``,
:class:`pipeline.dynamics.disturbance.Disturbance`). Lengths and impulses are in the
model's units: m and N s, or leg lengths and hip mass × √(g l) for the simplest walker.

*Survived* (:func:`disturbed_walk`): after the disturbance the walker takes ``n_steps``
steps (default :data:`SURVIVAL_STEPS`) with no failure outcome and ends within
``return_tol`` (default :data:`RETURN_TOL`, ∞-norm of the section state) of its fixed
point. A walk that has come within :data:`CONVERGED_TOL` of the fixed point and is still
contracting stops early, survived (the same early exit as
:func:`pipeline.dynamics.gait_walk.walks`: a stable gait's linear neighbourhood keeps it).
The disturbance is met at the first step, with the outer leg in stance; for a model with
unequal legs the limits are also found with the inner leg in stance and the smaller one
is the walker's (:func:`disturbance_limits`).

The largest disturbance survived (:func:`largest_survived`) is found by doubling from a
first guess until a walk fails, then bisecting to ``resolution``: the reported value
survived and the value ``resolution`` above it (at most) did not (both walked).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from pipeline.dynamics.disturbance import Disturbance, DisturbanceError, step_disturbances
from pipeline.dynamics.gait_map import stances
from pipeline.dynamics.outcomes import Outcome, StepModel

SURVIVAL_STEPS = 30
RETURN_TOL = 1e-3
CONVERGED_TOL = 1e-9
LEGS = ("outer", "inner")


class DisturbanceKind(str, enum.Enum):
    """The disturbances whose largest survived value is searched."""

    STEP_DOWN = "step_down"
    STEP_UP = "step_up"
    PUSH_FORWARD = "push_forward"
    PUSH_BACKWARD = "push_backward"

    @property
    def is_push(self) -> bool:
        return self in (DisturbanceKind.PUSH_FORWARD, DisturbanceKind.PUSH_BACKWARD)


@dataclass(frozen=True)
class Reference:
    """The gait a disturbance is met from.

    ``fixed_points`` maps a stance leg to the section state (n,) entering a step with
    that leg in stance; ``step_times`` [s] and ``outputs`` (step time [s], step length
    [m]) of that step on the gait. ``slope`` [rad] in the model's convention.
    """

    slope: float
    fixed_points: dict
    step_times: dict
    outputs: dict

    @classmethod
    def of_gait(cls, model: StepModel, gait) -> "Reference":
        """From a :class:`pipeline.dynamics.gait.Gait` (its ``state`` and the cycle's
        ``steps``, outer leg first)."""
        if gait.state is None or not gait.steps:
            raise ValueError("the gait has no fixed point to disturb")
        legs = stances(model)
        xs, ts, ys = {}, {}, {}
        x = np.asarray(gait.state, dtype=float)
        for leg, st in zip(legs, gait.steps):
            xs[leg] = x.copy()
            ts[leg] = float(st.t_step)
            ys[leg] = step_outputs(st)
            x = np.asarray(st.x_next, dtype=float)
        if model.symmetric:
            xs["inner"], ts["inner"], ys["inner"] = xs["outer"], ts["outer"], ys["outer"]
        return cls(float(gait.slope), xs, ts, ys)


def step_outputs(result) -> np.ndarray:
    """The gait indicators of one step, (2,): step time [s] and step length [m] (the
    feet's distance at heel strike), Hobbelen and Wisse's choice."""
    return np.array([float(result.t_step), float(result.metrics["step_length"])])


@dataclass
class DisturbedWalk:
    """How a disturbed walk ended: ``outcome`` is ``WALKS`` (survived), ``NO_RETURN``
    (no failure in ``n_steps`` steps but not back within the tolerance) or the failure
    of the step that ended it; ``steps`` completed, the final ``deviation`` (∞-norm from
    the fixed point, None after a failure), the per-step ``outputs`` (k, 2)."""

    outcome: Outcome
    steps: int
    deviation: float | None
    detail: str = ""
    outputs: list = field(default_factory=list)

    @property
    def survived(self) -> bool:
        return self.outcome is Outcome.WALKS


def disturbed_walk(model: StepModel, ref: Reference, disturbances: Sequence[Disturbance | None],
                   *, first_stance: str = "outer", n_steps: int = SURVIVAL_STEPS,
                   return_tol: float = RETURN_TOL, x0: np.ndarray | None = None,
                   early_exit: bool = True) -> DisturbedWalk:
    """Walk from the gait (or from ``x0``) with ``disturbances[k]`` met at step k; after
    the disturbances, at least ``n_steps`` more steps (module docstring)."""
    if n_steps < 1:
        raise ValueError(f"survival steps must be >= 1, got {n_steps}")
    if not return_tol > 0:      # inf: no return test (a rough floor keeps disturbing)
        raise ValueError(f"return tolerance must be a number > 0, got {return_tol!r}")
    k0 = LEGS.index(first_stance)
    x = np.asarray(ref.fixed_points[first_stance] if x0 is None else x0, dtype=float).copy()
    # the disturbed step (the first) and n_steps after it, and every listed disturbance
    total = max(len(disturbances), n_steps + 1) if disturbances else n_steps
    per = 1 if model.symmetric else 2
    last_dev = math.inf
    outputs = []
    for i in range(total):
        leg = LEGS[(k0 + i) % 2]
        d = disturbances[i] if i < len(disturbances) else None
        r = model.step(x, ref.slope, stance=leg, disturbance=d)
        if r.outcome is not Outcome.STEP:
            return DisturbedWalk(r.outcome, i, None, str(r.metrics.get("detail", "")), outputs)
        outputs.append(step_outputs(r))
        x = np.asarray(r.x_next, dtype=float)
        nxt = LEGS[(k0 + i + 1) % 2]
        dev = float(np.max(np.abs(x - ref.fixed_points[nxt])))
        if early_exit and i + 1 >= len(disturbances) and (i + 1) % per == 0:
            if dev <= CONVERGED_TOL and dev < last_dev:
                return DisturbedWalk(Outcome.WALKS, i + 1, dev, "", outputs)
            last_dev = dev
    outcome = Outcome.WALKS if dev <= return_tol else Outcome.NO_RETURN
    return DisturbedWalk(outcome, total, dev, "", outputs)


def kind_disturbances(kind: DisturbanceKind, size: float, ref: Reference, stance: str,
                      push_phase: float) -> list[Disturbance]:
    """The disturbances of a walk meeting ``kind`` of ``size`` (≥ 0, model units) at its
    first step: a step down/up at that step's heel strike (and the trailing foot on the
    previous floor in the next step), or a push at ``push_phase`` × the gait's step time."""
    if not (math.isfinite(size) and size >= 0):
        raise DisturbanceError(f"disturbance size must be a finite number >= 0, got {size!r}")
    if kind is DisturbanceKind.STEP_DOWN:
        return step_disturbances([0.0, -size, -size])
    if kind is DisturbanceKind.STEP_UP:
        return step_disturbances([0.0, size, size])
    if not (math.isfinite(push_phase) and 0.0 <= push_phase < 1.0):
        raise DisturbanceError(f"push phase must be in [0, 1) of the step, got {push_phase!r}")
    sign = 1.0 if kind is DisturbanceKind.PUSH_FORWARD else -1.0
    return [Disturbance(push_impulse=sign * size, push_time=push_phase * ref.step_times[stance])]


@dataclass
class Limit:
    """The largest disturbance of a kind survived: ``survived`` walked, ``failed`` (the
    smallest size found to fail, None if none up to ``cap``) with ``failed_outcome``."""

    kind: DisturbanceKind
    stance: str
    survived: float
    failed: float | None
    failed_outcome: str | None
    evaluations: int
    capped: bool = False

    def to_dict(self) -> dict:
        return {"kind": self.kind.value, "stance": self.stance, "survived": self.survived,
                "failed": self.failed, "failed_outcome": self.failed_outcome,
                "evaluations": self.evaluations, "capped": self.capped}


def largest_survived(survives: Callable[[float], DisturbedWalk], *, first: float,
                     resolution: float, cap: float) -> tuple[float, float | None, str | None, int]:
    """(largest size survived, smallest failed or None, its outcome, walks): doubling from
    ``first`` up to ``cap``, then bisection to ``resolution`` (module docstring)."""
    if not (0 < resolution <= first <= cap):
        raise ValueError(f"need 0 < resolution {resolution} <= first {first} <= cap {cap}")
    n = 0
    lo, hi, hi_outcome = 0.0, None, None
    b = first
    while True:
        w = survives(b)
        n += 1
        if not w.survived:
            hi, hi_outcome = b, w.outcome.value
            break
        lo = b
        if b >= cap:
            return lo, None, None, n
        b = min(2.0 * b, cap)
    while hi - lo > resolution:
        m = 0.5 * (lo + hi)
        w = survives(m)
        n += 1
        if w.survived:
            lo = m
        else:
            hi, hi_outcome = m, w.outcome.value
    return lo, hi, hi_outcome, n


def disturbance_limit(model: StepModel, ref: Reference, kind: DisturbanceKind, *,
                      stance: str = "outer", resolution: float, first: float, cap: float,
                      push_phase: float = 0.5, n_steps: int = SURVIVAL_STEPS,
                      return_tol: float = RETURN_TOL) -> Limit:
    """The largest ``kind`` survived when met at a step with ``stance`` in stance."""
    def survives(size: float) -> DisturbedWalk:
        return disturbed_walk(model, ref, kind_disturbances(kind, size, ref, stance, push_phase),
                              first_stance=stance, n_steps=n_steps, return_tol=return_tol)

    lo, hi, out, n = largest_survived(survives, first=first, resolution=resolution, cap=cap)
    return Limit(kind, stance, lo, hi, out, n, capped=hi is None)


def rough_floor_walk(model: StepModel, ref: Reference, sigma: float, seed: int, *,
                     max_steps: int) -> DisturbedWalk:
    """A walk of up to ``max_steps`` steps on a rough floor: each footstep's floor height
    (along the slope normal) is drawn from N(0, σ²) [model length units], independently,
    by ``numpy.random.default_rng(seed)``; the first footstep's floor is 0. Ends
    ``WALKS`` when all steps were taken (no return test: the floor keeps disturbing)."""
    if not (math.isfinite(sigma) and sigma >= 0):
        raise DisturbanceError(f"floor roughness sigma must be a finite number >= 0, got {sigma!r}")
    rng = np.random.default_rng(seed)
    z = np.concatenate([[0.0], rng.normal(0.0, sigma, max_steps)]) if sigma > 0 else \
        np.zeros(max_steps + 1)
    dist = step_disturbances(z)
    return disturbed_walk(model, ref, dist, n_steps=1, return_tol=math.inf, early_exit=False)


__all__ = ["CONVERGED_TOL", "DisturbanceKind", "DisturbedWalk", "LEGS", "Limit", "RETURN_TOL",
           "Reference", "SURVIVAL_STEPS", "disturbance_limit", "disturbed_walk",
           "kind_disturbances", "largest_survived", "rough_floor_walk", "step_outputs"]
