"""Interference of the assembled parts, and the declared fits measured as fits.

The robot is assembled at its **zero pose** (every joint angle zero: both legs straight
down, the shanks' knee axes on the thighs' distal joints), in the hip frame (origin on the
hip axis, x forward, y down the legs, z left; mm). Every pair of placed solids whose
bounding boxes overlap is intersected with manifold3d; a pair named by a fit of
``assembly.yaml`` (``fits:``) is measured as that fit instead:

* the fit's inner part (a bought cylinder or tube: a shaft, a bearing's outer ring) is
  replaced by a probe cylinder of its diameter ``D + δ`` at the same pose, and the
  clearance is the largest ``δ`` (diametral, mm) at which the probe still does not
  intersect the outer part: > 0 a clearance, < 0 an interference (a press);
* it must lie in the band of the fit's kind (:data:`parts.fits.FIT_CLEARANCE_MM`).

Every other pair must not intersect (volume at most :data:`INTERFERENCE_VOLUME_MM3`).
Point masses (screws, nuts, electronics lumped as points in the BOM) have no solid and
are listed, not checked.
"""

from __future__ import annotations

import functools
import hashlib
import math
from dataclasses import dataclass
from typing import Iterable, Mapping, Sequence

import manifold3d as m3d
import numpy as np

from parts.fits import FIT_CLEARANCE_MM, FitKind
from pipeline.assembly.motion import gait_motions, required_inclines_deg
from pipeline.assembly.pose import robot_pose
from pipeline.core.cache import digest
from pipeline.design.bom import Bom, PrimitiveKind, SegmentName
from pipeline.design.geometry import PlacedSolid, design_solids, point_masses

# The volume [mm^3] below which two solids count as touching, not intersecting: faces in
# contact on a tilted part meet within the float32 rounding of the placed meshes (measured
# up to ~0.3 mm^3 along a shaft's end face in its bore); 1 mm^3 is a 0.1 mm overlap over
# 10 mm^2, below a print's size scatter.
INTERFERENCE_VOLUME_MM3 = 1.0
# A fit's clearance is searched in [-FIT_SEARCH_MM, +FIT_SEARCH_MM] (diametral) to
# FIT_RESOLUTION_MM by bisection on the probe's diameter.
FIT_SEARCH_MM = 2.0
FIT_RESOLUTION_MM = 0.002
# The probe's facets: not the BOM primitives' count, so that a probe of the bore's own
# diameter meets a bought bore at its vertices, not along coincident faces.
PROBE_SEGMENTS = 181
# The probe is shorter than the part by this at each end: a fit is radial, and a shaft's
# end face resting on a bore's bottom is a contact, not part of the fit.
PROBE_END_CLEARANCE_MM = 0.2
# The volume [mm^3] above which the probe touches: tighter than INTERFERENCE_VOLUME_MM3
# (a probe is exact, not a placed mesh), so the fit is resolved to FIT_RESOLUTION_MM.
PROBE_TOUCH_VOLUME_MM3 = 0.01
# Which thigh each shank hangs from (its knee axis at the thigh's length along y).
SHANK_OF_THIGH = {SegmentName.OUTER_SHANK: SegmentName.OUTER_THIGH,
                  SegmentName.INNER_SHANK: SegmentName.INNER_THIGH}


@dataclass(frozen=True, eq=False)
class AssembledSolid:
    """A placed solid in the assembly frame (the hip frame at the zero pose, mm)."""

    placed: PlacedSolid
    T_hip_segment_mm: np.ndarray
    solid_mm: m3d.Manifold

    @property
    def name(self) -> str:
        return self.placed.name

    @functools.cached_property
    def line(self) -> str:
        """``"<segment>/<label>"`` of its placement line (the mirrored pose's too)."""
        label = self.placed.label.removesuffix(" (mirrored)")
        return f"{self.placed.segment.value}/{label}"


@dataclass(frozen=True)
class Intersection:
    """Two solids that intersect by ``volume_mm3`` and are not a declared fit."""

    a: str
    b: str
    volume_mm3: float


@dataclass(frozen=True)
class FitResult:
    """A declared fit as measured: ``clearance_mm`` diametral (< 0: interference), None
    when the two parts do not come within :data:`FIT_SEARCH_MM` of each other."""

    inner: str
    outer: str
    kind: FitKind
    clearance_mm: float | None
    band_mm: tuple[float, float]
    line: int

    @property
    def passed(self) -> bool:
        c = self.clearance_mm
        return c is not None and self.band_mm[0] <= c <= self.band_mm[1]


@dataclass(frozen=True)
class InterferenceReport:
    """Every undeclared intersection and every declared fit of the assembled robot."""

    intersections: tuple[Intersection, ...]
    fits: tuple[FitResult, ...]
    solids: int
    pairs_checked: int
    point_masses: tuple[tuple[str, str, int], ...]

    @property
    def failed_fits(self) -> tuple[FitResult, ...]:
        return tuple(f for f in self.fits if not f.passed)

    @property
    def passed(self) -> bool:
        return not self.intersections and not self.failed_fits


def translation_mm(offset_mm: Sequence[float]) -> np.ndarray:
    """4×4 transform of a pure translation [mm]."""
    T = np.eye(4)
    T[:3, 3] = offset_mm
    return T


def zero_pose_transforms(bom: Bom) -> dict[SegmentName, np.ndarray]:
    """T_hip_segment [mm] of every segment at the zero pose: the hip and thighs share the
    hip frame; a shank's knee axis sits at its thigh's length along y."""
    out = {name: np.eye(4) for name in bom.segments}
    for shank, thigh in SHANK_OF_THIGH.items():
        if shank in out and thigh in bom.segments:
            out[shank] = translation_mm((0.0, bom.segments[thigh].length_m * 1e3, 0.0))
    return out


def assembled(solids: Mapping[SegmentName, Sequence[PlacedSolid]],
              transforms: Mapping[SegmentName, np.ndarray]) -> tuple[AssembledSolid, ...]:
    """Every placed solid moved by its segment's transform (T_frame_segment, mm)."""
    out = []
    for seg, placed in solids.items():
        T = np.asarray(transforms[seg], dtype=float)
        for p in placed:
            s = p.solid_mm if np.array_equal(T, np.eye(4)) else \
                p.solid_mm.transform(np.ascontiguousarray(T[:3, :]))
            out.append(AssembledSolid(p, T, s))
    return tuple(out)


def placed_boxes_mm(solids: Sequence[AssembledSolid]) -> np.ndarray:
    """(n, 6) boxes [mm] (min x, y, z, max x, y, z) in the assembly frame that contain the
    solids: each solid's box in its segment frame (:attr:`PlacedSolid.box_mm`) moved by
    its segment's transform, and boxed again (no smaller than the solid's own box; equal
    to it when the transform does not rotate). Computed without moving the meshes."""
    if not solids:
        return np.zeros((0, 6))
    local = np.stack([s.placed.box_mm for s in solids])                  # (n, 6)
    T = np.stack([s.T_hip_segment_mm for s in solids])                   # (n, 4, 4)
    centre, half = 0.5 * (local[:, :3] + local[:, 3:]), 0.5 * (local[:, 3:] - local[:, :3])
    c = np.einsum("nij,nj->ni", T[:, :3, :3], centre) + T[:, :3, 3]
    h = np.einsum("nij,nj->ni", np.abs(T[:, :3, :3]), half)
    return np.concatenate([c - h, c + h], axis=1)


# how far [mm] a box of :func:`placed_boxes_mm` may lie inside the solid's exact box through
# rounding, with room to spare (a moved vertex rounded to float32 at 1 m is 3e-5 mm off)
BOX_SLACK_MM = 1e-3


def _candidate_pairs(solids: Sequence[AssembledSolid], across_segments_only: bool
                     ) -> list[tuple[int, int]]:
    """(i, j), i < j in order, of every pair of ``solids`` whose boxes of
    :func:`placed_boxes_mm` overlap (of two segments only with ``across_segments_only``):
    every pair whose exact boxes overlap is among them."""
    b = placed_boxes_mm(solids)
    lo, hi = b[:, None, :3] - BOX_SLACK_MM, b[:, None, 3:] + BOX_SLACK_MM
    near = np.all((lo <= b[None, :, 3:]) & (b[None, :, :3] <= hi), axis=2)
    near = np.triu(near, k=1)
    if across_segments_only:
        seg = np.array([s.placed.segment.value for s in solids])
        near &= seg[:, None] != seg[None, :]
    return [(int(i), int(j)) for i, j in zip(*np.nonzero(near))]


def _boxes_overlap(a: Sequence[float], b: Sequence[float], margin: float = 0.0) -> bool:
    """Manifold bounding boxes (min x, y, z, max x, y, z) within ``margin`` of each other."""
    return all(a[i] <= b[i + 3] + margin and b[i] <= a[i + 3] + margin for i in range(3))


def intersection_volume_mm3(a: m3d.Manifold, b: m3d.Manifold) -> float:
    """Volume [mm^3] common to two solids."""
    return float((a ^ b).volume())


def probe_diameter_mm(solid: AssembledSolid, bom: Bom) -> tuple[float, float]:
    """(diameter, length) [mm] of a fit's inner part: a bought cylinder, or a tube's outer
    diameter. Raises ValueError for any other part."""
    part = bom.bought.get(solid.placed.part)
    g = None if part is None else part.geometry
    if g is not None and g.kind is PrimitiveKind.CYLINDER:
        return g.diameter_m * 1e3, g.length_m * 1e3
    if g is not None and g.kind is PrimitiveKind.TUBE:
        return g.outer_diameter_m * 1e3, g.length_m * 1e3
    raise ValueError(f"{solid.line}: a fit's inner part must be a bought cylinder or tube "
                     f"(a shaft, a bearing), not {solid.placed.part!r}")


def probe(solid: AssembledSolid, diameter_mm: float, length_mm: float) -> m3d.Manifold:
    """A cylinder of ``diameter_mm`` along the inner part's axis, at its pose."""
    c = m3d.Manifold.cylinder(length_mm - 2 * PROBE_END_CLEARANCE_MM, 0.5 * diameter_mm,
                              0.5 * diameter_mm, PROBE_SEGMENTS, True)
    T = solid.T_hip_segment_mm @ solid.placed.T_segment_part_mm
    return c.transform(np.ascontiguousarray(T[:3, :]))


def _fit_cell_mm() -> float:
    """The width [mm] of the cell :func:`fit_clearance_mm`'s bisection ends in: the search
    interval halved until no wider than :data:`FIT_RESOLUTION_MM` (exact in binary)."""
    w = 2 * FIT_SEARCH_MM
    while w > FIT_RESOLUTION_MM:
        w *= 0.5
    return w


def fit_clearance_mm(inner: AssembledSolid, outer: m3d.Manifold, bom: Bom,
                     hint_mm: float | None = None) -> float | None:
    """The diametral clearance [mm] of ``inner`` in ``outer`` (see the module docstring):
    None when the probe at +:data:`FIT_SEARCH_MM` still does not touch; -FIT_SEARCH_MM or
    less is returned as -FIT_SEARCH_MM.

    ``hint_mm``: where the clearance probably is (the same fit at a neighbouring pose).
    The bisection from [-FIT_SEARCH_MM, FIT_SEARCH_MM] ends in the cell of its final grid
    where the probe starts to touch; the larger probe contains the smaller one, so
    touching only grows with the diameter, and when the probe touches at the upper end of
    the hint's cell and not at its lower end, that cell is the one the bisection ends in:
    the same result from two intersections instead of thirteen. Otherwise the bisection
    runs from the whole interval."""
    d, length = probe_diameter_mm(inner, bom)

    def touches(delta: float) -> bool:
        return intersection_volume_mm3(probe(inner, d + delta, length), outer) \
            > PROBE_TOUCH_VOLUME_MM3

    lo, hi = -FIT_SEARCH_MM, FIT_SEARCH_MM
    if hint_mm is not None and lo < hint_mm < hi:
        w = _fit_cell_mm()
        a = lo + math.floor((hint_mm - lo) / w) * w     # the grid's points are exact
        # touching at a + w, so at hi too; not at a, so not at lo either
        if a + w <= hi and touches(a + w) and not touches(a):
            return round(0.5 * (a + (a + w)), 4)
    if not touches(hi):
        return None
    if touches(lo):
        return lo
    while hi - lo > FIT_RESOLUTION_MM:
        mid = 0.5 * (lo + hi)
        if touches(mid):
            hi = mid
        else:
            lo = mid
    return round(0.5 * (lo + hi), 4)


def check_fit(fit, by_line: Mapping[str, Sequence[AssembledSolid]], bom: Bom,
              hints: Mapping[tuple[str, str], float] | None = None) -> list[FitResult]:
    """Every pose pair of a declared fit (a mirrored pose with the partner nearest to it),
    measured; pairs whose boxes are further apart than the search are not pairs.
    ``hints``: (inner, outer) name → the pair's clearance at another pose [mm]
    (:func:`fit_clearance_mm`)."""
    band = FIT_CLEARANCE_MM[fit.kind]
    out = []
    for a in by_line[fit.inner]:
        near = [b for b in by_line[fit.outer]
                if _boxes_overlap(a.solid_mm.bounding_box(), b.solid_mm.bounding_box(),
                                  FIT_SEARCH_MM)]
        if not near:
            out.append(FitResult(a.name, fit.outer, fit.kind, None, band, fit.line))
            continue
        for b in near:
            out.append(FitResult(a.name, b.name, fit.kind,
                                 fit_clearance_mm(a, b.solid_mm, bom,
                                                  (hints or {}).get((a.name, b.name))),
                                 band, fit.line))
    return out


def interference(bom: Bom, solids: Sequence[AssembledSolid], fits: Iterable = (),
                 across_segments_only: bool = False,
                 hints: Mapping[tuple[str, str], float] | None = None
                 ) -> tuple[tuple[Intersection, ...], tuple[FitResult, ...], int]:
    """(undeclared intersections, fit results, pairs intersected) of ``solids``;
    ``across_segments_only``: only pairs and fits of two segments (those a pose moves);
    ``hints``: where each fit's clearance probably is (:func:`check_fit`)."""
    fits = tuple(fits)
    by_line: dict[str, list[AssembledSolid]] = {}
    for s in solids:
        by_line.setdefault(s.line, []).append(s)
    declared = {frozenset((f.inner, f.outer)) for f in fits}
    boxes: dict[int, tuple] = {}     # the exact boxes, of the solids of a candidate pair only

    def box(i: int):
        if i not in boxes:
            boxes[i] = solids[i].solid_mm.bounding_box()
        return boxes[i]

    found, pairs = [], 0
    for i, j in _candidate_pairs(solids, across_segments_only):
        a, b = solids[i], solids[j]
        if a.line == b.line or not _boxes_overlap(box(i), box(j)):
            continue
        if frozenset((a.line, b.line)) in declared:
            continue
        pairs += 1
        v = intersection_volume_mm3(a.solid_mm, b.solid_mm)
        if v > INTERFERENCE_VOLUME_MM3:
            found.append(Intersection(a.name, b.name, round(v, 3)))
    if across_segments_only:
        fits = [f for f in fits if f.inner.split("/", 1)[0] != f.outer.split("/", 1)[0]]
    results = [r for f in fits for r in check_fit(f, by_line, bom, hints)]
    return tuple(found), tuple(results), pairs


def zero_pose_solids(design) -> tuple[AssembledSolid, ...]:
    """Every placed solid of a :class:`pipeline.design.build.Design` at the zero pose."""
    return assembled(design_solids(design), zero_pose_transforms(design.bom))


def zero_pose_point_masses(bom: Bom) -> tuple[tuple[str, str, int], ...]:
    """(``"<segment>/<label>"``, part, copies) of every placement line without a solid."""
    return tuple((f"{seg.value}/{label}", part, n) for seg in bom.segments
                 for label, part, n in point_masses(bom, seg))


def interference_inputs_sha256(bom: Bom, solids: Sequence[AssembledSolid]) -> str:
    """sha256 of everything :func:`interference_report` reads: each solid's names, its
    placement and zero-pose transforms and its mesh (the exact vertices and triangles),
    the fits, every bought part's shape (a fit's probe is its inner part's primitive) and
    the point masses. No mass is in it: a mass-only edit of the BOM has the same digest."""
    h = hashlib.sha256()
    for s in solids:
        mesh = s.solid_mm.to_mesh()
        for text in (s.name, s.line, s.placed.part, s.placed.segment.value):
            h.update(text.encode() + b"\0")
        for a in (s.T_hip_segment_mm, s.placed.T_segment_part_mm, mesh.vert_properties,
                  mesh.tri_verts):
            a = np.ascontiguousarray(a)
            h.update(f"{a.dtype.str}{a.shape}".encode())
            h.update(a.tobytes())
    shapes = {n: (b.geometry, b.assembly_shape) for n, b in sorted(bom.bought.items())}
    h.update(digest({"fits": bom.fits, "shapes": shapes,
                     "points": zero_pose_point_masses(bom)}).encode())
    return h.hexdigest()


@functools.lru_cache(maxsize=4)
def interference_report(design) -> InterferenceReport:
    """The interference check of a :class:`pipeline.design.build.Design` at its zero pose
    (kept for the last few designs: the gate and the report of one run share it; a Design
    is immutable and hashed by identity)."""
    return interference_of(design.bom, zero_pose_solids(design))


def interference_of(bom: Bom, solids: Sequence[AssembledSolid]) -> InterferenceReport:
    """:func:`interference_report` of the zero-pose ``solids`` of ``bom``."""
    found, fits, pairs = interference(bom, solids, bom.fits)
    return InterferenceReport(found, fits, len(solids), pairs, zero_pose_point_masses(bom))


@dataclass(frozen=True)
class PoseInterference:
    """The intersections and cross-segment fits at one pose of the gait: ``incline_deg``,
    the planar leg in ``stance``, ``phase`` of its step and ``what`` the pose is."""

    incline_deg: float
    stance: str
    phase: float
    what: str
    intersections: tuple[Intersection, ...]
    fits: tuple[FitResult, ...]

    @property
    def passed(self) -> bool:
        return not self.intersections and all(f.passed for f in self.fits)


def gait_poses(motion) -> list[tuple[float, str]]:
    """The phases of a step that bend the robot most: the swing knee's deepest flexion
    (its most negative knee angle) and the widest hip angle between the thighs."""
    q = np.asarray(motion.q)
    n = len(q) - 1
    flex = int(np.argmin(q[:, 5]))
    spread = int(np.argmax(np.abs(q[:, 4] - q[:, 2])))
    return [(flex / n, "swing knee most flexed"), (spread / n, "thighs furthest apart")]


def at_the_stop(q: np.ndarray, stop_rad: float) -> np.ndarray:
    """``q`` (6,) with both knee angles held at most at the stop's hyperextension [rad].

    A knee on its compliant stop goes past it by the stop's deflection (τ/k, a few
    hundredths of a degree to a few tenths): that is the TPU pad's compression, which rigid
    solids show as a pad–shank overlap; the solids are placed at the stop itself."""
    q = np.array(q, dtype=float)
    q[3] = min(q[3], stop_rad)
    q[5] = min(q[5], stop_rad)
    return q


@functools.lru_cache(maxsize=4)
def gait_interference(design) -> tuple[PoseInterference, ...]:
    """Intersections between the segments' parts (and the fits across segments) at the
    poses of :func:`gait_poses` of each step of the design's gait at every required
    incline; pairs within one segment do not move and are :func:`interference_report`'s.

    Raises
    ------
    pipeline.core.errors.PdwError
        No gait of the design at a required incline.
    """
    bom, walker = design.bom, design.walker
    placed = design_solids(design)
    stop = bom.knee_stop.hyperextension_rad
    out = []
    # a fit's clearance at the last pose: where to look first at the next
    hints: dict[tuple[str, str], float] = {}
    for incline in required_inclines_deg(bom.targets):
        slope = math.radians(incline)
        for motion in gait_motions(walker, slope):
            for phase, what in gait_poses(motion):
                q = at_the_stop(motion.q[round(phase * (len(motion.q) - 1))], stop)
                pose = robot_pose(walker, slope, motion.stance, q)
                solids = assembled(placed, {s: pose.T(s) for s in placed})
                found, fits, _ = interference(bom, solids, bom.fits, across_segments_only=True,
                                              hints=hints)
                hints.update({(f.inner, f.outer): f.clearance_mm for f in fits
                              if f.clearance_mm is not None})
                out.append(PoseInterference(float(incline), motion.stance, round(phase, 4),
                                            what, found, fits))
    return tuple(out)


def report_document(r: InterferenceReport) -> dict:
    """The JSON document of ``pdw assembly --json`` (volumes mm^3, clearances mm)."""
    return {
        "passed": r.passed,
        "solids": r.solids,
        "pairs_checked": r.pairs_checked,
        "intersections": [{"a": x.a, "b": x.b, "volume_mm3": x.volume_mm3}
                          for x in r.intersections],
        "fits": [{"inner": f.inner, "outer": f.outer, "kind": f.kind.value,
                  "clearance_mm": f.clearance_mm, "band_mm": list(f.band_mm),
                  "passed": f.passed, "line": f.line} for f in r.fits],
        "point_masses": [{"line": a, "part": p, "copies": n} for a, p, n in r.point_masses],
        "pose": "zero (every joint angle 0, hip frame)",
    }


__all__ = [
    "AssembledSolid", "FIT_RESOLUTION_MM", "PoseInterference", "at_the_stop", "gait_interference",
    "gait_poses", "FIT_SEARCH_MM", "FitResult",
    "INTERFERENCE_VOLUME_MM3", "InterferenceReport", "Intersection", "assembled",
    "check_fit", "fit_clearance_mm", "interference", "interference_inputs_sha256",
    "interference_of", "interference_report", "zero_pose_point_masses", "zero_pose_solids",
    "intersection_volume_mm3", "report_document", "translation_mm", "zero_pose_transforms",
]
