"""Forward walks: a number of steps from a section state, with early exit at a fixed
point (:func:`walks`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from pipeline.dynamics.gait_map import stances
from pipeline.dynamics.outcomes import Outcome, StepModel, StepResult, Trajectory


@dataclass
class Walk:
    """A forward walk: per-step results, section states (``states[0]`` = start), absolute
    step start times, and (if recorded) per-step trajectories with absolute times."""

    slope: float
    outcome: Outcome                       # STEP if all steps succeeded, else the failure
    steps: list[StepResult]
    states: list[np.ndarray]
    start_times: list[float]
    stance: list[str]
    trajectories: list[Trajectory] = field(default_factory=list)
    converged_at: int | None = None        # steps walked when it stopped early (``walks``)

    @property
    def survived(self) -> bool:
        return self.outcome is Outcome.STEP

    @property
    def n_steps(self) -> int:
        """Completed steps."""
        return sum(1 for s in self.steps if s.outcome is Outcome.STEP)

    def to_dict(self, state_names: Sequence[str]) -> dict:
        out = []
        for i, s in enumerate(self.steps):
            d = {"index": i, "stance": self.stance[i], "outcome": s.outcome.value,
                 "t_start": self.start_times[i], "t_step": float(s.t_step),
                 "state_before": {n: float(v) for n, v in zip(state_names, self.states[i])}}
            if s.x_next is not None:
                d["state_after"] = {n: float(v) for n, v in zip(state_names, s.x_next)}
            for k, v in s.metrics.items():
                if isinstance(v, (int, float)) and math.isfinite(v):
                    d[k] = float(v)
                elif isinstance(v, str):
                    d[k] = v
            out.append(d)
        return {"slope_rad": self.slope, "outcome": self.outcome.value,
                "completed_steps": self.n_steps, "steps": out}


def walks(model: StepModel, x0: np.ndarray, slope: float, n: int, *, record: bool = True,
          first_stance: str = "outer", fixed_point: np.ndarray | None = None,
          converged_tol: float = 1e-9) -> Walk:
    """Walk ``n`` steps from section state ``x0`` (stance legs alternate from ``first_stance``);
    stops at the first failed step.

    Early exit (``fixed_point`` (n,) given, a fixed point of the stride map with
    ``first_stance`` in stance): the walk stops, survived, after a whole number of strides
    once the state is within ``converged_tol`` (∞-norm) of ``fixed_point`` and closer to it
    than one stride before (contracting); ``converged_at`` is then the steps walked.
    """
    if n < 0:
        raise ValueError(f"number of steps must be >= 0, got {n}")
    per = len(stances(model))
    xf = None if fixed_point is None else np.asarray(fixed_point, dtype=float)
    last_dev = math.inf
    legs = ("outer", "inner")
    k = legs.index(first_stance)
    x = np.asarray(x0, dtype=float).copy()
    w = Walk(slope, Outcome.STEP, [], [x.copy()], [], [])
    t = 0.0
    for i in range(n):
        stance = legs[(k + i) % 2]
        r = model.step(x, slope, stance=stance, record=record)
        w.steps.append(r)
        w.start_times.append(t)
        w.stance.append(stance)
        if record and r.trajectory is not None:
            tr = r.trajectory
            w.trajectories.append(Trajectory(tr.t + t, tr.q, tr.qd, tr.names))
        if r.outcome is not Outcome.STEP:
            w.outcome = r.outcome
            break
        t += float(r.t_step)
        x = np.asarray(r.x_next, dtype=float).copy()
        w.states.append(x.copy())
        if xf is not None and (i + 1) % per == 0:
            dev = float(np.max(np.abs(x - xf)))
            if dev <= converged_tol and dev < last_dev:
                w.converged_at = i + 1
                break
            last_dev = dev
    return w


walk = walks
