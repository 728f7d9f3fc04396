"""``pdw tune``: move the BOM's adjustable positions to bring the planar parameters to target.

The variables are the coordinates ``c = position · direction`` [m] of every placement with an
``adjustable`` entry in ``bom/assembly.yaml``, each kept in its [min, max]; a mirrored copy
follows its placement. Moving a part changes its segment's CoM and inertia; each trial
position is the moved BOM's :meth:`pipeline.design.build.Design.rebuilt` (no part is
built, only the moved placement line and its segment are composed again: milliseconds).

Objectives (:class:`Objective`):

- ``NOMINAL``: least squares of (value − nominal) / (range width) over every swept Table 3-2
  parameter of both legs and I_H (``scipy.optimize.least_squares`` with bounds);
- ``MARGIN``: maximise the smallest margin share (:mod:`pipeline.stability.envelope`, expensive) by a
  bounded compass (pattern) search from the current positions, ``max_evals`` evaluations.

``write_positions`` writes the new coordinates into ``assembly.yaml`` with ruamel.yaml's
round trip (comments, order and flow style kept), rounded to ``ROUND_MM``.
"""

from __future__ import annotations

import enum
import io
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
from ruamel.yaml import YAML
from scipy.optimize import least_squares

from pipeline.core.atomic import write_text
from pipeline.core.units import MM
from pipeline.design.bom import Bom, SegmentName
from pipeline.design.build import Design
from pipeline.model import HIP_SPECS, LEG_NAMES, PlanarWalker

ROUND_MM = 0.1  # positions are written to 0.1 mm


class Objective(str, enum.Enum):
    NOMINAL = "nominal"
    MARGIN = "margin"
    ROBUST = "robust"    # P(walk) under the BOM's tolerances (``pipeline.stability.robust``)


@dataclass(frozen=True)
class AdjustablePosition:
    """One adjustable placement: segment, index in its ``placements`` list, label, part,
    direction (unit, segment frame), limits and current coordinate [m]."""

    segment: SegmentName
    index: int
    label: str
    part: str
    direction: tuple[float, float, float]
    min_m: float
    max_m: float
    coord_m: float


def adjustables(bom: Bom) -> list[AdjustablePosition]:
    """Every adjustable placement of ``bom`` (segment order, then list order)."""
    out = []
    for name, seg in bom.segments.items():
        for i, p in enumerate(seg.placements):
            a = p.adjustable
            if a is None:
                continue
            d = np.asarray(a.direction, dtype=float)
            out.append(AdjustablePosition(name, i, p.label, p.part, tuple(float(x) for x in d),
                                          a.min_m, a.max_m, float(p.position @ d)))
    return out


def moved_bom(bom: Bom, adj: Sequence[AdjustablePosition], coords_m: Sequence[float]) -> Bom:
    """``bom`` with each adjustable placement moved to coordinate ``coords_m[i]``."""
    segs = dict(bom.segments)
    for a, c in zip(adj, coords_m):
        seg = segs[a.segment]
        pls = list(seg.placements)
        p = pls[a.index]
        d = np.asarray(a.direction)
        pos = p.position + (float(c) - float(p.position @ d)) * d
        pls[a.index] = replace(p, position_m=tuple(float(x) for x in pos))
        segs[a.segment] = replace(seg, placements=tuple(pls))
    return replace(bom, segments=segs)


class Positions:
    """The design as a function of its adjustable coordinates [m]: ``design(coords)`` is
    :meth:`Design.rebuilt` of the BOM with every adjustable placement moved there."""

    def __init__(self, design: Design):
        self.base = design
        self.adj = adjustables(design.bom)

    @property
    def x0(self) -> np.ndarray:
        """The BOM's coordinates [m]."""
        return np.array([a.coord_m for a in self.adj])

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) limits of the coordinates [m]."""
        return np.array([a.min_m for a in self.adj]), np.array([a.max_m for a in self.adj])

    def design(self, coords_m: Sequence[float] | None = None) -> Design:
        """The design with the adjustable placements at ``coords_m`` (None: as in the BOM)."""
        if coords_m is None:
            return self.base
        return self.base.rebuilt(moved_bom(self.base.bom, self.adj, coords_m))

    def walker(self, coords_m: Sequence[float] | None = None) -> PlanarWalker:
        """The planar walker with the adjustable placements at ``coords_m``."""
        return self.design(coords_m).walker


def swept_targets(targets) -> list[tuple[str, float, float]]:
    """(name, nominal, width) of every target with a range (the mapped parameters)."""
    return [(n, t.nominal, t.range[1] - t.range[0]) for n, t in targets.parameters.items()
            if t.range is not None and t.range[1] > t.range[0]]


def nominal_residuals(w: PlanarWalker, targets) -> np.ndarray:
    """(value − nominal)/width for each swept parameter (each leg separately; hip once)."""
    hip = {s.name for s in HIP_SPECS}
    r = []
    for name, nom, width in swept_targets(targets):
        if name in hip:
            r.append((getattr(w, name) - nom) / width)
        else:
            r.extend((getattr(w.leg(l), name) - nom) / width for l in LEG_NAMES)
    return np.array(r)


@dataclass
class TuneResult:
    adj: list[AdjustablePosition]
    before_m: np.ndarray
    after_m: np.ndarray
    walker_before: PlanarWalker
    walker_after: PlanarWalker
    objective: Objective
    cost_before: float
    cost_after: float

    def moves_mm(self) -> list[tuple[AdjustablePosition, float, float]]:
        """(adjustable, old coordinate [mm], new coordinate [mm], rounded to ROUND_MM)."""
        return [(a, b / MM, round_mm(c / MM)) for a, b, c in
                zip(self.adj, self.before_m, self.after_m)]


def round_mm(x: float) -> float:
    return round(round(x / ROUND_MM) * ROUND_MM, 6)


def tune_nominal(design: Design) -> TuneResult:
    """Bounded least squares on :func:`nominal_residuals` against the design's targets
    (variables in mm for scaling)."""
    dm = Positions(design)
    targets = design.bom.targets
    lo, hi = dm.bounds
    x0 = np.clip(dm.x0, lo, hi)
    w0 = dm.walker()
    c0 = float(np.sum(nominal_residuals(w0, targets) ** 2))
    if not dm.adj:
        return TuneResult([], x0, x0, w0, w0, Objective.NOMINAL, c0, c0)
    fun = lambda xmm: nominal_residuals(dm.walker(xmm * MM), targets)  # noqa: E731
    sol = least_squares(fun, x0 / MM, bounds=(lo / MM, hi / MM), diff_step=1e-4,
                        x_scale="jac", max_nfev=200)
    # moved coordinates are rounded to ROUND_MM; unmoved ones keep their exact value (a
    # tilted adjustment direction's coordinate is not a multiple of ROUND_MM)
    x = np.array([x0[i] if abs(v - x0[i] / MM) < 0.5 * ROUND_MM else round_mm(v) * MM
                  for i, v in enumerate(sol.x)])
    x = np.clip(x, lo, hi)
    w1 = dm.walker(x)
    c1 = float(np.sum(nominal_residuals(w1, targets) ** 2))
    if c1 > c0:  # never worse than where we started
        x, w1, c1 = x0, w0, c0
    return TuneResult(dm.adj, x0, x, w0, w1, Objective.NOMINAL, c0, c1)


def tune_margin(design: Design, score: Callable[[PlanarWalker], float],
                max_evals: int = 20, initial_step_mm: float = 10.0) -> TuneResult:
    """Maximise ``score(walker)`` (e.g. the smallest margin share) by a bounded compass
    search: try ± step on each coordinate, accept improvements, halve the step when none."""
    dm = Positions(design)
    lo, hi = dm.bounds
    x = np.clip(dm.x0, lo, hi)
    w0 = dm.walker(x)
    best = s0 = float(score(w0))
    evals = 1
    step = initial_step_mm * MM
    while evals < max_evals and step >= ROUND_MM * MM:
        improved = False
        for i in range(len(x)):
            for sgn in (1, -1):
                if evals >= max_evals:
                    break
                xt = x.copy()
                xt[i] = np.clip(round_mm((xt[i] + sgn * step) / MM) * MM, lo[i], hi[i])
                if xt[i] == x[i]:
                    continue
                st = float(score(dm.walker(xt)))
                evals += 1
                if st > best:
                    x, best, improved = xt, st, True
                    break
        if not improved:
            step /= 2
    return TuneResult(dm.adj, np.clip(dm.x0, lo, hi), x, w0, dm.walker(x), Objective.MARGIN,
                      -s0, -best)


# -- writing assembly.yaml --------------------------------------------------------------
def _yaml():
    y = YAML()
    y.preserve_quotes = True
    y.width = 4096
    y.indent(mapping=2, sequence=4, offset=2)
    y.representer.add_representer(
        type(None), lambda r, d: r.represent_scalar("tag:yaml.org,2002:null", "null"))
    return y


def _num(x: float):
    x = round(float(x), 6)
    return int(x) if x == int(x) else x


def updated_assembly_text(text: str, result: TuneResult) -> str:
    """``assembly.yaml`` text with the tuned positions (everything else kept)."""
    y = _yaml()
    data = y.load(text)
    for a, old_mm, new_mm in result.moves_mm():
        if new_mm == round_mm(old_mm):
            continue  # not moved (below the rounding): keep the text as it is
        node = data["segments"][a.segment.value]["placements"][a.index]
        pos = node["position_mm"]
        d = np.asarray(a.direction)
        cur = np.array([float(v) for v in pos])
        moved = cur + (new_mm - float(cur @ d)) * d
        for k in range(3):
            if abs(moved[k] - cur[k]) > 1e-9:
                pos[k] = _num(moved[k])
    buf = io.StringIO()
    y.dump(data, buf)
    return buf.getvalue()


def write_positions(bom_dir: Path | str, result: TuneResult) -> Path:
    """Write the tuned positions into ``<bom_dir>/assembly.yaml`` (atomically)."""
    path = Path(bom_dir) / "assembly.yaml"
    write_text(path, updated_assembly_text(path.read_text(), result))
    return path


__all__ = ["AdjustablePosition", "Objective", "Positions", "TuneResult", "adjustables",
           "moved_bom", "nominal_residuals", "swept_targets", "tune_margin", "tune_nominal",
           "updated_assembly_text", "write_positions"]
