"""The design's period-one gait against incline: the report's gait table and walk figures.

The inclines are the map incline axis (``bom/targets.yaml`` ``map_incline_deg``) thinned to
``step_deg``, with every required incline (``walk_incline_deg``) on a grid of at most
0.5 deg and the interval's ends always kept. A period-one gait of the design is searched
near the required inclines (:func:`pipeline.stability.maps.run_seed`), then continued along
the inclines and each gait confirmed by a walk (:func:`pipeline.stability.maps.classify_slopes`,
``confirm_steps`` steps; the maps and the gate use 30). At a few inclines (default: the
gentlest, middle and steepest walking one) a walk of ``walk_steps`` steps from the fixed
point is recorded for the figures.

Angles: ``incline_deg`` in degrees (negative downhill), ``slope_rad`` the model's slope
[rad]. Step length [m] and speed [m/s] along the slope, step period [s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from pipeline.dynamics.gait import Walk, walks
from pipeline.dynamics.outcomes import Outcome
from pipeline.model import PlanarWalker
from pipeline.stability.maps import (KneedSpec, MapOptions, SeedJob, classify_slopes,
                                     incline_slopes, run_seed, seed_order)

SWEEP_CONFIRM_STEPS = 15   # confirming walk of each incline (maps and gate: 30)
REQUIRED_STEP_DEG = 0.5    # the largest incline spacing on the required inclines [deg]


@dataclass(frozen=True)
class InclineGait:
    """The design at one incline: the cell's outcome (``walks``: a stable, confirmed
    period-one gait) and, where a period-one gait converged, its step length [m], speed
    [m/s], step period [s] and max |λ| of its Floquet multipliers [-] (None elsewhere)."""

    incline_deg: float
    slope_rad: float
    outcome: Outcome | None
    walks: bool
    step_length_m: float | None = None
    speed_m_s: float | None = None
    step_period_s: float | None = None
    max_abs_eigenvalue: float | None = None


@dataclass(frozen=True)
class RecordedWalk:
    """A walk of the design from its fixed point at ``incline_deg`` (``walk`` None: no
    period-one gait there)."""

    incline_deg: float
    walk: Walk | None


@dataclass(frozen=True)
class GaitSweep:
    """The design's gait against incline (module docstring). ``rows`` sorted by incline
    (steepest first); ``required_deg`` (steepest, gentlest) of ``walk_incline_deg``;
    ``model``: the kneed walker the walks ran on (for their figures). No rows: no
    period-one gait of the design was found near the required inclines."""

    rows: tuple[InclineGait, ...]
    walks: tuple[RecordedWalk, ...]
    required_deg: tuple[float, float]
    step_deg: float
    confirm_steps: int
    model: object

    @property
    def found(self) -> bool:
        """A period-one gait of the design was found (the sweep has rows)."""
        return bool(self.rows)

    @property
    def required_step_deg(self) -> float:
        """Incline spacing on the required inclines [deg]."""
        return min(self.step_deg, REQUIRED_STEP_DEG)

    @property
    def required_rows(self) -> tuple[InclineGait, ...]:
        """The rows on the required inclines (ends included)."""
        lo, hi = self.required_deg
        return tuple(r for r in self.rows if lo - 1e-9 <= r.incline_deg <= hi + 1e-9)

    @property
    def range_deg(self) -> tuple[float, float] | None:
        """(gentlest, steepest) walking incline [deg] of the contiguous walking run around
        the middle of the required inclines; None when no incline walks."""
        return walking_range([r.incline_deg for r in self.rows], [r.walks for r in self.rows],
                             0.5 * sum(self.required_deg))


def walking_range(incline_deg: Sequence[float], ok: Sequence[bool], centre_deg: float
                  ) -> tuple[float, float] | None:
    """(gentlest = largest, steepest = most negative) incline [deg] of the contiguous run of
    ``ok`` (by sorted incline) that contains ``centre_deg``, or else lies nearest to it;
    None when nothing is ``ok``."""
    order = sorted(range(len(incline_deg)), key=lambda i: incline_deg[i])
    d = [float(incline_deg[i]) for i in order]
    k = [bool(ok[i]) for i in order]
    runs, start = [], None
    for j, v in enumerate(k + [False]):
        if v and start is None:
            start = j
        if not v and start is not None:
            runs.append((start, j - 1))
            start = None
    if not runs:
        return None
    best = min(runs, key=lambda r: 0 if d[r[0]] <= centre_deg <= d[r[1]]
               else min(abs(d[r[0]] - centre_deg), abs(d[r[1]] - centre_deg)))
    return d[best[1]], d[best[0]]


def sweep_slopes(targets, step_deg: float) -> tuple[float, ...]:
    """The sweep's slopes [rad], sorted (module docstring)."""
    req = sorted(targets.walk_incline_deg)
    allv = incline_slopes(targets)

    def on_grid(d, h):
        return abs(d / h - round(d / h)) < 1e-6

    keep = [s for s, d in zip(allv, np.degrees(allv))
            if on_grid(d, step_deg) or any(abs(d - r) < 1e-6 for r in req)
            or (req[0] - 1e-9 <= d <= req[1] + 1e-9
                and on_grid(d, min(step_deg, REQUIRED_STEP_DEG)))]
    return tuple(sorted(keep))


def _finite(x) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def gait_sweep(walker: PlanarWalker, targets, step_deg: float = 1.0,
               walk_inclines_deg: Sequence[float] | None = None, walk_steps: int = 8,
               confirm_steps: int = SWEEP_CONFIRM_STEPS) -> GaitSweep:
    """The design's gait against incline and a few recorded walks (module docstring).

    ``walk_inclines_deg``: inclines [deg] of the recorded walks (the nearest swept incline
    each); default the gentlest, middle and steepest walking incline (the required
    interval's ends and middle when none walks). Raises ValueError for ``step_deg`` <= 0.
    """
    if not step_deg > 0:
        raise ValueError(f"the incline spacing must be > 0 deg, got {step_deg}")
    req = tuple(sorted(targets.walk_incline_deg))
    slopes = sweep_slopes(targets, step_deg)
    spec = KneedSpec(walker)
    model = spec.model()
    req_rad = tuple(s for s in slopes if req[0] - 1e-9 <= math.degrees(s) <= req[1] + 1e-9)
    opts = MapOptions(confirm_steps=confirm_steps)
    seed = run_seed(SeedJob(spec, slopes, seed_order(slopes, req_rad or slopes),
                            opts.seed_tries))
    if seed is None:
        return GaitSweep((), (), req, step_deg, confirm_steps, model)
    seeds = [(int(np.argmin(np.abs(np.asarray(slopes) - seed[0]))), seed[1])]
    gaits, cells = classify_slopes(model, slopes, seeds, spec.guess, opts)
    rows = tuple(InclineGait(
        math.degrees(s), float(s), None if c is None else c.label,
        bool(c is not None and c.walks),
        None if g is None else _finite(g.step_length), None if g is None else _finite(g.speed),
        None if g is None else _finite(g.step_period),
        None if g is None else _finite(g.max_abs_eigenvalue))
        for s, g, c in zip(slopes, gaits, cells))
    if walk_inclines_deg is None:   # gentlest, middle and steepest walking incline
        ok_deg = sorted((r.incline_deg for r in rows if r.walks), reverse=True)
        walk_inclines_deg = tuple(dict.fromkeys(
            ok_deg[i] for i in (0, len(ok_deg) // 2, len(ok_deg) - 1))) if ok_deg \
            else (req[1], 0.5 * (req[0] + req[1]), req[0])
    recorded = []
    for want in walk_inclines_deg:
        j = int(np.argmin([abs(math.degrees(s) - want) for s in slopes]))
        g = gaits[j]
        w = None if g is None or g.state is None else \
            walks(model, g.state, slopes[j], walk_steps, record=True)
        recorded.append(RecordedWalk(math.degrees(slopes[j]), w))
    return GaitSweep(rows, tuple(recorded), req, step_deg, confirm_steps, model)


__all__ = ["GaitSweep", "InclineGait", "RecordedWalk", "SWEEP_CONFIRM_STEPS", "gait_sweep",
           "sweep_slopes", "walking_range"]
