"""3D clearances of the placed parts along the design's planar gait.

Every segment's placed solids (:func:`pipeline.design.geometry.design_solids`, at their
lateral planes as placed in ``bom/assembly.yaml``) move with the planar gait
(:mod:`pipeline.assembly.motion`, :mod:`pipeline.assembly.pose`) at every required
incline, over one stride (a step with each leg in stance). Two numbers per incline:

* **Leg clearance**: the minimum 3D distance [mm] between any part of the inner legs
  (``inner_thigh``, ``inner_shank``) and any part of the outer legs (``outer_thigh``,
  ``outer_shank``), with the phase and step where it occurs and the two parts. Sampling:
  :data:`LEG_SAMPLES` phases per step, uniform in time (Δt ≈ 7 ms: the hip's relative
  angle moves ≤ ~0.02 rad, a few mm at the knee, between samples), then the
  :data:`REFINE_MINIMA` smallest local minima are refined by golden-section search on the
  interval between their neighbours (:data:`REFINE_ITERATIONS` iterations, to < 0.1 % of a
  step). Per configuration: each pair of parts is bounded below by the distance of their
  axis-aligned boxes (inner segment's frame); pairs are visited in increasing box distance
  and the exact distance (``Manifold.min_gap(other, search_length)``, search length = the
  best so far) is computed only while a box is closer than the best: branch and bound, so
  only the few nearest pairs are meshed. Distances are capped at :data:`SEARCH_MM`
  (``capped``: no part pair came closer), searched within :data:`SEARCH_STAGES_MM` in
  turn (``min_gap``'s cost grows steeply with its search length). Overlapping parts give
  0.
* **Foot ground clearance**: the swing shank's lowest point (every solid of the swing
  shank: foot, sole, hubs, screws, at their real width; the minimum over their vertices,
  exact for the meshes) above the slope plane, h(φ) [mm], minimised over the **mid-swing
  window** [φ_a, φ_b]: φ_p is the instant the swing foot-circle centre passes the stance
  foot's along the slope (x_C2 = x_C1, the planar model's ``min_clearance`` instant),
  φ_a the highest point of h on [0, φ_p] (after lift-off), φ_b the highest on [φ_p, 1]
  (before heel strike). So the lift-off and heel-strike neighbourhoods, where h → 0 by
  definition, are excluded, and the dip between them (the kneed walker's scuff risk, the
  shank swinging through under the hip) is what is measured. :data:`FOOT_SAMPLES` phases
  per step (Δt ≈ 1.7 ms; the heights are a matrix product, cheap), the sampled minimum
  refined by golden-section search between its neighbours. The planar model's circle
  clearance (y_C2 − R) at the same instant is reported next to it.

Units: mm for distances, phases in [0, 1] of a step (0 just after heel strike).
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass
from typing import Mapping, Sequence

import manifold3d as m3d
import numpy as np

from pipeline.assembly.motion import StepMotion, gait_motions, required_inclines_deg
from pipeline.assembly.pose import LEG_SEGMENTS, foot_centre_m, robot_pose
from pipeline.design.bom import SegmentName
from pipeline.design.geometry import PlacedSolid, design_solids
from pipeline.model import PlanarWalker

LEG_SAMPLES = 100
FOOT_SAMPLES = 400
REFINE_MINIMA = 3
REFINE_ITERATIONS = 12
SEARCH_STAGES_MM = (4.0, 10.0, 30.0)
SEARCH_MM = SEARCH_STAGES_MM[-1]
INNER_SEGMENTS = (SegmentName.INNER_THIGH, SegmentName.INNER_SHANK)
OUTER_SEGMENTS = (SegmentName.OUTER_THIGH, SegmentName.OUTER_SHANK)
LEG_CLEARANCE_CRITERION = "leg clearance (3D, inner vs outer legs)"
FOOT_CLEARANCE_CRITERION = "swing-foot ground clearance (3D, mid-swing)"
_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0


def golden_min(f, a: float, b: float, iterations: int, key=float):
    """Golden-section search of a unimodal ``f`` on [a, b]: (x, f(x)) of the best point
    evaluated (``key`` orders the values)."""
    x1, x2 = b - _GOLDEN * (b - a), a + _GOLDEN * (b - a)
    f1, f2 = f(x1), f(x2)
    for _ in range(iterations):
        if key(f1) <= key(f2):
            b, x2, f2 = x2, x1, f1
            x1 = b - _GOLDEN * (b - a)
            f1 = f(x1)
        else:
            a, x1, f1 = x1, x2, f2
            x2 = a + _GOLDEN * (b - a)
            f2 = f(x2)
    return (x1, f1) if key(f1) <= key(f2) else (x2, f2)


@dataclass(frozen=True, eq=False)
class SolidSet:
    """The solids of one segment with their boxes in the segment frame [mm]."""

    names: tuple[str, ...]
    solids: tuple[m3d.Manifold, ...]
    lo: np.ndarray          # (k, 3)
    hi: np.ndarray          # (k, 3)

    @staticmethod
    def of(placed: Sequence[PlacedSolid] | Sequence[tuple[str, m3d.Manifold]]) -> "SolidSet":
        pairs = [(p.name, p.solid_mm) if isinstance(p, PlacedSolid) else p for p in placed]
        boxes = [s.bounding_box() for _, s in pairs]
        return SolidSet(tuple(n for n, _ in pairs), tuple(s for _, s in pairs),
                        np.array([b[:3] for b in boxes], dtype=float).reshape(-1, 3),
                        np.array([b[3:] for b in boxes], dtype=float).reshape(-1, 3))

    def vertices(self) -> np.ndarray:
        """Every vertex (n, 3) [mm] of the set's solids."""
        if not self.solids:
            return np.zeros((0, 3))
        return np.vstack([np.asarray(s.to_mesh().vert_properties)[:, :3] for s in self.solids])


@dataclass(frozen=True)
class PairGap:
    """The nearest pair of parts of two sets: distance [mm] (capped at the search length:
    ``capped``) and the two parts' names."""

    distance_mm: float
    part_a: str
    part_b: str
    capped: bool


# A hinted search (Clearances.leg_gap) looks this much beyond the hint, relative and
# absolute: between two leg samples the hip's relative angle moves ~0.02 rad, a few
# tenths of a mm at the parts nearest to the hip axis; a miss only costs the next stage.
HINT_SLACK = 0.05
HINT_SLACK_MM = 0.5


def hinted_search_mm(near_mm: float) -> float:
    """The first search length [mm] for a distance probably ``near_mm``."""
    return (1.0 + HINT_SLACK) * near_mm + HINT_SLACK_MM


def search_stages_mm(near_mm: float | None = None) -> tuple[float, ...]:
    """The search lengths [mm] tried in turn: :data:`SEARCH_STAGES_MM`, or with a hint
    :func:`hinted_search_mm` and the stages beyond it."""
    if near_mm is None or not (math.isfinite(near_mm) and near_mm >= 0.0):
        return SEARCH_STAGES_MM
    first = hinted_search_mm(near_mm)
    if first >= SEARCH_MM:
        return SEARCH_STAGES_MM[-1:]
    return (first,) + tuple(s for s in SEARCH_STAGES_MM if s > first)


# which of (lo, hi) each of a box's 8 corners takes per axis: (8, 3), True = hi
_CORNER_HI = np.stack(np.meshgrid([0, 1], [0, 1], [0, 1], indexing="ij"), -1).reshape(8, 3) == 1


def _corners(lo, hi):
    return np.where(_CORNER_HI[None], hi[:, None, :], lo[:, None, :])     # (k, 8, 3)


def set_gap(a: SolidSet, b: SolidSet, T_a_b: np.ndarray, search_mm: float = SEARCH_MM
            ) -> PairGap:
    """The minimum distance between any solid of ``a`` and any solid of ``b`` placed by
    ``T_a_b`` (4, 4; b's frame → a's frame, mm): branch and bound on box distances, exact
    ``min_gap`` for the pairs whose boxes are closer than the best so far."""
    if not a.solids or not b.solids:
        return PairGap(search_mm, "", "", True)
    cb = _corners(b.lo, b.hi) @ T_a_b[:3, :3].T + T_a_b[:3, 3]
    blo, bhi = cb.min(axis=1), cb.max(axis=1)                          # (kb, 3)
    sep = np.maximum(0.0, np.maximum(a.lo[:, None, :] - bhi[None], blo[None] - a.hi[:, None, :]))
    box = np.sqrt((sep ** 2).sum(-1))                                  # (ka, kb)
    # only pairs whose boxes are within the search can be visited (the best only shrinks):
    # sorting those alone visits them in the same order as sorting all
    near = np.flatnonzero(box.ravel() < search_mm)
    order = near[np.argsort(box.ravel()[near], kind="stable")]
    best, pa, pb, capped = search_mm, "", "", True
    Tb = np.ascontiguousarray(T_a_b[:3, :])
    moved: dict[int, m3d.Manifold] = {}
    for flat in order:
        i, j = divmod(int(flat), box.shape[1])
        if box[i, j] >= best:
            break
        if j not in moved:
            moved[j] = b.solids[j].transform(Tb)
        d = float(a.solids[i].min_gap(moved[j], best))
        if d < best:
            best, pa, pb, capped = d, a.names[i], b.names[j], False
    return PairGap(best, pa, pb, capped)


@dataclass(frozen=True)
class LegGap:
    """The nearest inner/outer pair at one instant: distance [mm], step stance, phase, the
    two parts (inner, outer) and ``capped`` (nothing within the search length)."""

    distance_mm: float
    stance: str
    phase: float
    inner_part: str
    outer_part: str
    capped: bool


@dataclass(frozen=True)
class FootGap:
    """The swing shank's lowest point above the slope at its mid-swing minimum: height
    [mm], the swing leg, the step phase, the planar circle's clearance at that instant
    [mm] and the window's phase interval of that step."""

    clearance_mm: float
    swing: str
    phase: float
    planar_mm: float
    window: tuple[float, float]


@dataclass(frozen=True)
class ClearanceRow:
    """One required incline: the leg and foot clearances (minimum over the stride) and
    the number of configurations evaluated."""

    incline_deg: float
    leg: LegGap
    foot: FootGap
    evaluations: int


@dataclass(frozen=True)
class ClearanceReport:
    """Per-incline rows (gentlest first), the sampling used and the wall time [s]."""

    rows: tuple[ClearanceRow, ...]
    leg_samples: int = LEG_SAMPLES
    foot_samples: int = FOOT_SAMPLES
    search_mm: float = SEARCH_MM
    seconds: float = 0.0

    @property
    def min_leg_mm(self) -> float:
        return min(r.leg.distance_mm for r in self.rows)

    @property
    def min_foot_mm(self) -> float:
        return min(r.foot.clearance_mm for r in self.rows)

    def to_dict(self) -> dict:
        """JSON-ready, rounded to 1 µm (deterministic)."""
        def rnd(x):
            return round(float(x), 4)
        return {"leg_samples_per_step": self.leg_samples,
                "foot_samples_per_step": self.foot_samples, "search_mm": self.search_mm,
                "rows": [{"incline_deg": r.incline_deg,
                          "leg": {"distance_mm": rnd(r.leg.distance_mm),
                                  "capped": r.leg.capped, "stance": r.leg.stance,
                                  "phase": rnd(r.leg.phase), "inner_part": r.leg.inner_part,
                                  "outer_part": r.leg.outer_part},
                          "foot": {"clearance_mm": rnd(r.foot.clearance_mm),
                                   "swing": r.foot.swing, "phase": rnd(r.foot.phase),
                                   "planar_mm": rnd(r.foot.planar_mm),
                                   "window": [rnd(w) for w in r.foot.window]}}
                         for r in self.rows]}


class Clearances:
    """The segments' solid sets and the walker, to evaluate clearances at planar states.

    Parameters
    ----------
    walker : PlanarWalker
    solids : mapping SegmentName → sequence of PlacedSolid, or of (name, Manifold) pairs
        (segment frame, mm); a missing segment has no solids.
    """

    def __init__(self, walker: PlanarWalker, solids: Mapping[SegmentName, Sequence]):
        self.walker = walker
        self.sets = {s: SolidSet.of(solids.get(s, ())) for s in INNER_SEGMENTS + OUTER_SEGMENTS}
        self._verts = {leg: self.sets[LEG_SEGMENTS[leg][1]].vertices() for leg in LEG_SEGMENTS}
        self.evaluations = 0

    def leg_gap(self, slope: float, stance: str, q, phase: float = 0.0,
                near_mm: float | None = None) -> LegGap:
        """The nearest inner/outer pair of parts at configuration ``q``: searched within
        each of :data:`SEARCH_STAGES_MM` in turn until a pair is found (``min_gap``'s cost
        grows steeply with its search length), capped at the last.

        ``near_mm``: the distance probably found (a neighbouring configuration's [mm]):
        searched first within :func:`hinted_search_mm` of it, then within the larger
        stages. A search within any length finds the exact minimum when it is shorter, so
        the hint changes the cost only, never the result."""
        pose = robot_pose(self.walker, slope, stance, q)
        self.evaluations += 1
        rel = [(si, so, np.linalg.inv(pose.T(si)) @ pose.T(so))
               for si in INNER_SEGMENTS for so in OUTER_SEGMENTS]
        for search in search_stages_mm(near_mm):
            best = None
            for si, so, T in rel:
                g = set_gap(self.sets[si], self.sets[so], T,
                            search if best is None else best.distance_mm)
                if not g.capped and (best is None or g.distance_mm < best.distance_mm):
                    best = g
            if best is not None:
                return LegGap(best.distance_mm, stance, float(phase), best.part_a,
                              best.part_b, False)
        return LegGap(SEARCH_STAGES_MM[-1], stance, float(phase), "", "", True)

    def foot_heights(self, slope: float, stance: str, qs: np.ndarray) -> np.ndarray:
        """The swing shank's lowest point above the slope [mm] at configurations (m, 6)."""
        swing = "inner" if stance == "outer" else "outer"
        shank = LEG_SEGMENTS[swing][1]
        v = self._verts[swing]
        out = np.full(len(qs), math.inf)
        if not len(v):
            return out
        for k, q in enumerate(qs):
            pose = robot_pose(self.walker, slope, stance, q)
            T = pose.T(shank)
            out[k] = float(np.min((v @ T[:3, :3].T + T[:3, 3]) @ pose.ground.normal))
        return out

    def step_leg_gap(self, m: StepMotion, samples: int = LEG_SAMPLES) -> LegGap:
        """The minimum of :meth:`leg_gap` over the step (module docstring)."""
        phases = np.linspace(0.0, 1.0, samples + 1)
        qs = m.q_at(phases)
        gaps: list[LegGap] = []
        for q, ph in zip(qs, phases):   # each sample's search starts near the previous one's
            near = gaps[-1].distance_mm if gaps and not gaps[-1].capped else None
            gaps.append(self.leg_gap(m.slope_rad, m.stance, q, ph, near))
        d = np.array([g.distance_mm for g in gaps])
        interior = [i for i in range(len(d))
                    if (i == 0 or d[i] <= d[i - 1]) and (i == len(d) - 1 or d[i] <= d[i + 1])]
        interior.sort(key=lambda i: (d[i], i))
        best = min(gaps, key=lambda g: g.distance_mm)
        for i in interior[:REFINE_MINIMA]:
            if gaps[i].capped:
                continue
            a, b = phases[max(i - 1, 0)], phases[min(i + 1, samples)]
            near = gaps[i].distance_mm
            g = golden_min(lambda ph: self.leg_gap(m.slope_rad, m.stance, m.q_at(ph), ph, near),
                           a, b, REFINE_ITERATIONS, key=lambda g: g.distance_mm)[1]
            if g.distance_mm < best.distance_mm:
                best = g
        return best

    def step_foot_gap(self, m: StepMotion, samples: int = FOOT_SAMPLES) -> FootGap | None:
        """The swing shank's minimum height over the step's mid-swing window (module
        docstring); None if the swing foot never passes the stance foot."""
        swing = "inner" if m.stance == "outer" else "outer"
        phases = np.linspace(0.0, 1.0, samples + 1)
        qs = m.q_at(phases)
        c1 = np.array([foot_centre_m(self.walker, m.stance, q[2], q[3]) for q in qs])
        c2 = np.array([foot_centre_m(self.walker, swing, q[4], q[5]) for q in qs])
        passed = np.flatnonzero(c2[:, 0] >= c1[:, 0])
        if not len(passed):
            return None
        ip = int(passed[0])
        h = self.foot_heights(m.slope_rad, m.stance, qs)
        a = int(np.argmax(h[:ip + 1]))
        b = ip + int(np.argmax(h[ip:]))
        k = a + int(np.argmin(h[a:b + 1]))
        lo, hi = phases[max(k - 1, a)], phases[min(k + 1, b)]

        def f(ph):
            return float(self.foot_heights(m.slope_rad, m.stance, m.q_at(ph)[None])[0])
        ph, hk = golden_min(f, lo, hi, REFINE_ITERATIONS)
        if h[k] < hk:
            ph, hk = float(phases[k]), float(h[k])
        q = m.q_at(ph)
        c = foot_centre_m(self.walker, swing, q[4], q[5])
        planar = (q[1] + c[1] - self.walker.leg(swing).R) * 1e3
        return FootGap(hk, swing, ph, float(planar), (float(phases[a]), float(phases[b])))

    def row(self, incline_deg: float, motions: Sequence[StepMotion]) -> ClearanceRow:
        n0 = self.evaluations
        legs = [self.step_leg_gap(m) for m in motions]
        feet = [f for f in (self.step_foot_gap(m) for m in motions) if f is not None]
        leg = min(legs, key=lambda g: g.distance_mm)
        foot = min(feet, key=lambda f: f.clearance_mm) if feet else \
            FootGap(-math.inf, "", math.nan, math.nan, (math.nan, math.nan))
        return ClearanceRow(float(incline_deg), leg, foot, self.evaluations - n0)


def design_clearances(design) -> ClearanceReport:
    """:func:`clearance_report` of ``design`` at its required inclines, kept for the last
    few designs (the gate and the report of one run share it; a Design is immutable)."""
    return _design_clearances(design)


@functools.lru_cache(maxsize=4)
def _design_clearances(design) -> ClearanceReport:
    return clearance_report(design)


def clearance_report(design, inclines_deg: Sequence[float] | None = None) -> ClearanceReport:
    """The clearances of ``design`` (a :class:`pipeline.design.build.Design`) along its
    gait at ``inclines_deg`` (default: every required incline of its targets).

    Raises
    ------
    pipeline.core.errors.PdwError
        No gait of the design at one of the inclines.
    """
    t0 = time.perf_counter()
    inclines = tuple(inclines_deg) if inclines_deg is not None else \
        required_inclines_deg(design.bom.targets)
    c = Clearances(design.walker, design_solids(design))
    rows = tuple(c.row(a, gait_motions(design.walker, math.radians(a))) for a in inclines)
    return ClearanceReport(rows, seconds=time.perf_counter() - t0)


@dataclass(frozen=True)
class ClearanceCriterion:
    """One gate row, shaped like :class:`pipeline.stability.envelope.Criterion` (name,
    value, limit, passed, detail; ``passed`` None: not gated)."""

    name: str
    value: str
    limit: str
    passed: bool | None
    detail: str = ""

    def to_dict(self) -> dict:
        return {"criterion": self.name, "value": self.value, "limit": self.limit,
                "passed": self.passed, "detail": self.detail}


def _judge(value: float, limit: float | None) -> bool | None:
    return None if limit is None else bool(math.isfinite(value) and value >= limit)


def clearance_criteria(report: ClearanceReport, targets) -> list[ClearanceCriterion]:
    """The leg and foot clearance rows of the gate: the minimum over the report's inclines
    against ``targets.min_leg_clearance_mm`` / ``min_foot_ground_clearance_mm`` (None:
    reported only). No rows (no gait found): both fail when gated."""
    leg_lim = getattr(targets, "min_leg_clearance_mm", None)
    foot_lim = getattr(targets, "min_foot_ground_clearance_mm", None)
    if not report.rows:
        return [ClearanceCriterion(n, "no gait", "-" if l is None else f">= {l:g} mm",
                                   None if l is None else False, "no gait to move the parts")
                for n, l in ((LEG_CLEARANCE_CRITERION, leg_lim),
                             (FOOT_CLEARANCE_CRITERION, foot_lim))]
    leg = min(report.rows, key=lambda r: r.leg.distance_mm)
    foot = min(report.rows, key=lambda r: r.foot.clearance_mm)
    lv = leg.leg.distance_mm
    leg_value = (f">= {lv:.2f} mm" if leg.leg.capped else f"{lv:.2f} mm")
    leg_detail = ("no inner/outer part pair within the search length" if leg.leg.capped
                  else f"{leg.leg.inner_part} vs {leg.leg.outer_part} at "
                       f"{leg.incline_deg:g} deg, {leg.leg.stance} stance, phase "
                       f"{leg.leg.phase:.3f}")
    fv = foot.foot.clearance_mm
    foot_detail = (f"{foot.foot.swing} swing foot at {foot.incline_deg:g} deg, phase "
                   f"{foot.foot.phase:.3f} (planar circle {foot.foot.planar_mm:.2f} mm)")
    return [ClearanceCriterion(LEG_CLEARANCE_CRITERION, leg_value,
                               "-" if leg_lim is None else f">= {leg_lim:g} mm",
                               _judge(lv, leg_lim), leg_detail),
            ClearanceCriterion(FOOT_CLEARANCE_CRITERION, f"{fv:.2f} mm",
                               "-" if foot_lim is None else f">= {foot_lim:g} mm",
                               _judge(fv, foot_lim), foot_detail)]


__all__ = ["ClearanceCriterion", "clearance_criteria", "design_clearances", "ClearanceReport", "ClearanceRow", "Clearances", "FOOT_CLEARANCE_CRITERION",
           "FOOT_SAMPLES", "FootGap", "INNER_SEGMENTS",
           "LEG_CLEARANCE_CRITERION", "LEG_SAMPLES", "LegGap", "OUTER_SEGMENTS", "PairGap",
           "REFINE_ITERATIONS", "REFINE_MINIMA", "SEARCH_MM", "SEARCH_STAGES_MM",
           "golden_min", "hinted_search_mm", "search_stages_mm", "SolidSet", "clearance_report",
           "set_gap"]
