"""Can each printed part be printed as it is built, and what does it take?

Pure functions of a part's mesh (a ``trimesh.Trimesh`` in mm, part frame, z = the print
direction, bed at z = 0), its print settings (:class:`~pipeline.design.bom.PrintSettings`)
and the printer (:class:`~pipeline.design.bom.Printer`):

- :func:`bed_fit`: the part's bounding box against the bed less its margin, a 90° turn
  about z allowed;
- :func:`overhang_mask` / :func:`overhang_area_mm2`: the faces that need support, by the
  usual slicer rule: a downward face whose normal lies within :data:`SUPPORT_ANGLE_DEG` of
  -z (the surface is more than 45° from vertical), except the faces lying on the bed;
  bridges (horizontal downward faces above the bed, such as the roof of a horizontal bore)
  count, as a slicer would support them unless told to bridge;
- :func:`wall_thickness`: points sampled on the surface (area-weighted, fixed seed), a ray
  cast from each into the solid along its inward normal; the distance to the first face it
  meets is the local thickness, when that face lies within :data:`WALL_FACES_DEG` of
  parallel to the first (a wall has two faces; a ray started just beside the mouth of a
  tilted hole only grazes the hole). A side wall (normal within :data:`SIDE_WALL_TILT_DEG` of
  horizontal) is thin when thinner than :data:`WALL_LINES` line widths (a slicer cannot lay
  two perimeters in it); a top or bottom skin when thinner than :data:`SKIN_LAYERS` layer
  height (it prints as no layer at all). The thinnest few places are reported, at least
  :data:`THIN_CLUSTER_MM` apart;
- :func:`filament_use`: the filament of one unit from its mass (the weighed mass when the
  BOM has one, else the FDM model's): volume = m / ρ, length = volume / (π d² / 4), and a
  **rough** print time = volume / (line width × layer height × print speed), with no travel,
  acceleration or cooling time: an order of magnitude, not a slicer's estimate.

:func:`printability` applies them to every printed part of a
:class:`~pipeline.design.build.Design`; :func:`printability_document` is its JSON form.

The rays are cast by :func:`first_hit`, a vectorised Möller–Trumbore test of every
ray against every triangle (numpy): trimesh's ``RayMeshIntersector`` needs the ``rtree``
package, which the project does not pin, and the parts have a few thousand triangles.
"""

from __future__ import annotations

import enum
import functools
import hashlib
import importlib.metadata
import io
import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np
import trimesh

from pipeline.core.cache import digest, file_digest
from pipeline.core.memo import per_object
from pipeline.core.store import Store
from pipeline.core.numbers import round_sig
from pipeline.core.units import GRAM_KG, MM
from pipeline.design.bom import Printer, PrintSettings
from pipeline.design.build import Design

Vec3 = tuple[float, float, float]

# A downward face whose outward normal lies within this angle of -z needs support (the
# surface is more than this far from vertical) [deg].
SUPPORT_ANGLE_DEG = 45.0
# A face all of whose vertices lie within this of the part's lowest z lies on the bed [mm].
BED_CONTACT_TOL_MM = 0.01
# A side wall thinner than WALL_LINES line widths cannot hold two perimeters; a top/bottom
# skin thinner than SKIN_LAYERS layer heights prints as nothing.
WALL_LINES = 2
SKIN_LAYERS = 1
# A sample whose normal lies within this angle of horizontal is on a side wall [deg].
SIDE_WALL_TILT_DEG = 45.0
# Surface samples of the wall check: about SAMPLES_PER_MM2 per mm² of surface, clipped.
SAMPLES_PER_MM2 = 0.5
MIN_SAMPLES = 256
MAX_SAMPLES = 1500
SAMPLE_SEED = 0
# Thin places reported: the thinnest THIN_REPORTED, each THIN_CLUSTER_MM from the others.
THIN_CLUSTER_MM = 3.0
THIN_REPORTED = 5
# The far face of a wall lies within this angle of parallel to the near one [deg].
WALL_FACES_DEG = 45.0
# Walls are measured up to this thickness: a thicker one is reported as thicker [mm].
PROBE_MM = 10.0
# A ray starts this far inside its face (so it does not meet the face it starts on) [mm].
RAY_START_MM = 1e-4
RAY_CHUNK = 64          # rays tested together (against the triangles near them)
FIT_TOL_MM = 1e-6       # a part exactly as large as the usable bed fits
WALLS_KIND = "printability"   # the store kind of the wall checks (:func:`stored_walls`)
WALLS_VERSION = 1             # layout of a stored wall check


class WallKind(enum.Enum):
    """Which way a thin place was measured, and so which limit applies."""

    SIDE = "side"    # across a side wall: WALL_LINES × line width
    SKIN = "skin"    # across a top or bottom skin: SKIN_LAYERS × layer height


@dataclass(frozen=True)
class BedFit:
    """The part's bounding box against the bed.

    ``size_mm``: the part's bounding box (x, y, z) in its frame [mm]; ``usable_mm``: the
    bed less the margin along each edge (x, y, z) [mm]; ``fits``: the box fits, as built or
    turned 90° about z; ``turned``: it fits only turned.
    """

    fits: bool
    turned: bool
    size_mm: Vec3
    usable_mm: Vec3


@dataclass(frozen=True)
class ThinWall:
    """A place thinner than its limit: ``location_mm`` is the middle of the chord across
    the wall (part frame, mm), ``thickness_mm`` the chord's length along the surface
    normal, ``limit_mm`` the limit of its ``kind``."""

    location_mm: Vec3
    thickness_mm: float
    limit_mm: float
    kind: WallKind


@dataclass(frozen=True)
class Walls:
    """The wall check of one part.

    ``thinnest_mm`` / ``thinnest_at_mm``: the thinnest side wall found and the middle of its
    chord (part frame, mm; None without a side sample); ``thin``: the thin places, thinnest
    first (at most :data:`THIN_REPORTED`, :data:`THIN_CLUSTER_MM` apart); ``side_limit_mm``
    and ``skin_limit_mm``: the limits; ``samples``: the rays cast.
    """

    thinnest_mm: float | None
    thinnest_at_mm: Vec3 | None
    thin: tuple[ThinWall, ...]
    side_limit_mm: float
    skin_limit_mm: float
    samples: int


@dataclass(frozen=True)
class Filament:
    """Filament of a print: ``mass_kg``, ``volume_m3``, ``length_m`` of filament and a
    rough print time ``rough_time_s`` (extruded volume / (line width × layer height ×
    print speed); no travel, acceleration or cooling)."""

    mass_kg: float
    volume_m3: float
    length_m: float
    rough_time_s: float

    def times(self, n: int) -> "Filament":
        """The filament of ``n`` such prints."""
        return Filament(self.mass_kg * n, self.volume_m3 * n, self.length_m * n,
                        self.rough_time_s * n)


@dataclass(frozen=True)
class PartPrintability:
    """Everything :func:`printability` says about one printed part.

    ``profile``: its print profile's name; ``quantity``: its BOM quantity; ``overhang_mm2``:
    the area needing support [mm²]; ``filament``: one unit (``total`` for the quantity).
    """

    name: str
    profile: str
    quantity: int
    bed: BedFit
    overhang_mm2: float
    walls: Walls
    filament: Filament

    @property
    def fits(self) -> bool:
        return self.bed.fits

    @property
    def total(self) -> Filament:
        """The filament of all ``quantity`` units."""
        return self.filament.times(self.quantity)


# ----------------------------------------------------------------------------- meshes
def mesh_from_stl(stl: bytes) -> trimesh.Trimesh:
    """The mesh of binary or ASCII STL bytes (mm), vertices merged (deterministic)."""
    mesh = trimesh.load(io.BytesIO(stl), file_type="stl", process=True)
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise ValueError("the STL holds no triangles")
    return mesh


def as_mesh(vertices: np.ndarray, faces: np.ndarray) -> trimesh.Trimesh:
    """A mesh of vertices (n, 3) [mm] and triangles (m, 3), outward (counter-clockwise)."""
    return trimesh.Trimesh(vertices=np.asarray(vertices, float), faces=np.asarray(faces),
                           process=True)


# ----------------------------------------------------------------------------- bed
def bed_fit(bounds_mm: np.ndarray, printer: Printer) -> BedFit:
    """Whether a part with bounding box ``bounds_mm`` ((2, 3): min and max corner, mm, part
    frame) fits the bed of ``printer`` less its margin, as built or turned 90° about z."""
    b = np.asarray(bounds_mm, float)
    size = b[1] - b[0]
    ux, uy, uz = (u / MM for u in printer.usable_m)
    tall_ok = size[2] <= uz + FIT_TOL_MM
    straight = tall_ok and size[0] <= ux + FIT_TOL_MM and size[1] <= uy + FIT_TOL_MM
    turned = tall_ok and size[1] <= ux + FIT_TOL_MM and size[0] <= uy + FIT_TOL_MM
    return BedFit(fits=bool(straight or turned), turned=bool(turned and not straight),
                  size_mm=tuple(float(s) for s in size), usable_mm=(ux, uy, uz))


# ----------------------------------------------------------------------------- overhangs
def overhang_mask(mesh: trimesh.Trimesh, angle_deg: float = SUPPORT_ANGLE_DEG,
                  bed_tol_mm: float = BED_CONTACT_TOL_MM) -> np.ndarray:
    """The faces that need support, bool (m,): the angle between the face's outward normal
    and -z is below ``angle_deg``, and not all its vertices lie on the bed (within
    ``bed_tol_mm`` of the lowest z)."""
    n = mesh.face_normals
    down = n[:, 2] < -math.cos(math.radians(angle_deg))
    z = mesh.vertices[mesh.faces][:, :, 2]
    on_bed = np.all(z <= mesh.bounds[0, 2] + bed_tol_mm, axis=1)
    return down & ~on_bed


def overhang_area_mm2(mesh: trimesh.Trimesh, angle_deg: float = SUPPORT_ANGLE_DEG) -> float:
    """The area of the faces of :func:`overhang_mask` [mm²]."""
    return float(mesh.area_faces[overhang_mask(mesh, angle_deg)].sum())


# ----------------------------------------------------------------------------- walls
def first_hit(origins: np.ndarray, directions: np.ndarray, triangles: np.ndarray,
              max_distance: float = math.inf) -> tuple[np.ndarray, np.ndarray]:
    """(distance, triangle index) of the first triangle each ray meets within
    ``max_distance`` (inf and -1 when none), each (n,).

    ``origins`` and ``directions`` (n, 3) (unit directions), ``triangles`` (m, 3, 3); the
    Möller–Trumbore test, :data:`RAY_CHUNK` rays at a time against the triangles that can
    lie within ``max_distance`` of them (the rays are grouped by position first, so a group
    sees only the triangles near it; every triangle when ``max_distance`` is infinite).
    """
    o = np.asarray(origins, float)
    d = np.asarray(directions, float)
    tri = np.asarray(triangles, float)
    out = np.full(len(o), np.inf)
    hit_index = np.full(len(o), -1, dtype=np.int64)
    if len(o) == 0 or len(tri) == 0:
        return out, hit_index
    lo_t, hi_t = tri.min(axis=1), tri.max(axis=1)
    finite = math.isfinite(max_distance)
    if finite:
        cell = np.floor((o - o.min(axis=0)) / max(max_distance, 1e-9)).astype(np.int64)
        order = np.lexsort((o[:, 2], o[:, 1], o[:, 0], cell[:, 2], cell[:, 1], cell[:, 0]))
    else:
        order = np.arange(len(o))
    eps = 1e-12
    for s in range(0, len(o), RAY_CHUNK):
        rays = order[s:s + RAY_CHUNK]
        oc, dc = o[rays], d[rays]
        if finite:   # the box of the chunk's ray segments (origin to max_distance along it)
            ends = oc + max_distance * dc
            lo, hi = np.minimum(oc, ends).min(axis=0), np.maximum(oc, ends).max(axis=0)
            near = np.flatnonzero(np.all((hi_t >= lo) & (lo_t <= hi), axis=1))
            if len(near) == 0:
                continue
            tc = tri[near]
        else:
            near, tc = np.arange(len(tri)), tri
        # components as (k, 1) rays against (1, m) triangles: cheaper than np.cross
        ox, oy, oz = (oc[:, i:i + 1] for i in range(3))
        dx, dy, dz = (dc[:, i:i + 1] for i in range(3))
        v0 = tc[:, 0]
        e1 = tc[:, 1] - v0
        e2 = tc[:, 2] - v0
        ax, ay, az = e1[:, 0], e1[:, 1], e1[:, 2]
        bx, by, bz = e2[:, 0], e2[:, 1], e2[:, 2]
        px, py, pz = dy * bz - dz * by, dz * bx - dx * bz, dx * by - dy * bx   # d × e2
        det = px * ax + py * ay + pz * az
        ok = np.abs(det) > eps
        inv = np.divide(1.0, det, out=np.zeros_like(det), where=ok)
        tx, ty, tz = ox - v0[:, 0], oy - v0[:, 1], oz - v0[:, 2]
        u = (tx * px + ty * py + tz * pz) * inv
        qx, qy, qz = ty * az - tz * ay, tz * ax - tx * az, tx * ay - ty * ax   # tv × e1
        v = (dx * qx + dy * qy + dz * qz) * inv
        t = (qx * bx + qy * by + qz * bz) * inv
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > eps) & (t <= max_distance)
        t = np.where(hit, t, np.inf)
        j = np.argmin(t, axis=1)
        best = t[np.arange(len(rays)), j]
        out[rays] = best
        hit_index[rays] = np.where(np.isfinite(best), near[j], -1)
    return out, hit_index


def sample_count(area_mm2: float) -> int:
    """Rays of the wall check for a surface of ``area_mm2``."""
    return int(np.clip(round(area_mm2 * SAMPLES_PER_MM2), MIN_SAMPLES, MAX_SAMPLES))


def _clustered(order: np.ndarray, points: np.ndarray) -> list[int]:
    """Indices of ``order`` kept greedily, each THIN_CLUSTER_MM from those kept before."""
    kept: list[int] = []
    for i in order:
        if all(np.linalg.norm(points[i] - points[j]) >= THIN_CLUSTER_MM for j in kept):
            kept.append(int(i))
            if len(kept) == THIN_REPORTED:
                break
    return kept


def wall_thickness(mesh: trimesh.Trimesh, settings: PrintSettings,
                   samples: int | None = None) -> Walls:
    """The wall check of ``mesh`` (module docstring) for the line width and layer height of
    ``settings``; ``samples``: the rays (default :func:`sample_count` of the area)."""
    side_limit = WALL_LINES * settings.line_width_m / MM
    skin_limit = SKIN_LAYERS * settings.layer_height_m / MM
    n = sample_count(mesh.area) if samples is None else int(samples)
    points, faces = trimesh.sample.sample_surface(mesh, n, seed=SAMPLE_SEED)
    inward = -mesh.face_normals[faces]
    t, far = first_hit(points + RAY_START_MM * inward, inward, mesh.triangles, PROBE_MM)
    t = t + RAY_START_MM
    # a wall has two faces within WALL_FACES_DEG of parallel: the far face must face the
    # ray (a ray from just beside the mouth of a tilted hole grazes the hole's wall)
    facing = np.einsum("ij,ij->i", mesh.face_normals[np.maximum(far, 0)], inward)
    valid = np.isfinite(t) & (far >= 0) & (facing >= math.cos(math.radians(WALL_FACES_DEG)))
    side = np.abs(inward[:, 2]) <= math.sin(math.radians(SIDE_WALL_TILT_DEG))
    middle = points + inward * np.where(valid, t, 0.0)[:, None] / 2
    limit = np.where(side, side_limit, skin_limit)
    thin = valid & (t < limit)
    idx = np.flatnonzero(thin)
    order = idx[np.lexsort((middle[idx, 2], middle[idx, 1], middle[idx, 0], t[idx]))]
    walls = tuple(ThinWall(location_mm=tuple(float(c) for c in middle[i]),
                           thickness_mm=float(t[i]), limit_mm=float(limit[i]),
                           kind=WallKind.SIDE if side[i] else WallKind.SKIN)
                  for i in _clustered(order, middle))
    side_ok = np.flatnonzero(valid & side)
    if side_ok.size:
        k = side_ok[np.lexsort((middle[side_ok, 2], middle[side_ok, 1], middle[side_ok, 0],
                                t[side_ok]))[0]]
        thinnest, at = float(t[k]), tuple(float(c) for c in middle[k])
    else:
        thinnest, at = None, None
    return Walls(thinnest_mm=thinnest, thinnest_at_mm=at, thin=walls,
                 side_limit_mm=side_limit, skin_limit_mm=skin_limit, samples=n)


# ----------------------------------------------------------------------------- filament
def filament_use(mass_kg: float, density_kg_m3: float, printer: Printer,
                 settings: PrintSettings) -> Filament:
    """The filament of a print of ``mass_kg`` (module docstring): its volume, its length on
    the printer's filament diameter, and the rough print time at the printer's speed with
    the line width and layer height of ``settings``."""
    volume = mass_kg / density_kg_m3
    length = volume / (math.pi * printer.filament_diameter_m ** 2 / 4)
    rate = settings.line_width_m * settings.layer_height_m * printer.print_speed_m_s
    return Filament(mass_kg=mass_kg, volume_m3=volume, length_m=length,
                    rough_time_s=volume / rate)


# ----------------------------------------------------------------------------- the design
def part_printability(name: str, mesh: trimesh.Trimesh, settings: PrintSettings,
                      printer: Printer, mass_kg: float, density_kg_m3: float,
                      quantity: int = 1, profile: str = "",
                      walls: Walls | None = None) -> PartPrintability:
    """:class:`PartPrintability` of one part (its mesh in mm, part frame, z up);
    ``walls``: its :func:`wall_thickness` for ``settings`` when known (else computed)."""
    return PartPrintability(name=name, profile=profile, quantity=quantity,
                            bed=bed_fit(mesh.bounds, printer),
                            overhang_mm2=overhang_area_mm2(mesh),
                            walls=wall_thickness(mesh, settings) if walls is None else walls,
                            filament=filament_use(mass_kg, density_kg_m3, printer, settings))


def walls_key(stl: bytes, settings: PrintSettings) -> str:
    """The store key of the wall check of a part's STL for ``settings``: the mesh's bytes,
    the line width and layer height, this module's code and trimesh's and numpy's
    versions (the surface samples are trimesh's). No mass is in it."""
    return digest({"version": WALLS_VERSION, "stl_sha256": hashlib.sha256(stl).hexdigest(),
                   "line_width_m": settings.line_width_m,
                   "layer_height_m": settings.layer_height_m,
                   "code": file_digest(__file__), "libraries": _wall_libraries()})


@functools.lru_cache(maxsize=None)
def _wall_libraries() -> dict[str, str]:
    """The versions of the libraries a wall check depends on (looked up once: every part's
    key needs them)."""
    return {n: importlib.metadata.version(n) for n in ("trimesh", "numpy")}


def walls_document(w: Walls) -> dict:
    """A wall check as JSON data (floats exact; :func:`walls_of` reads it back)."""
    return {"thinnest_mm": w.thinnest_mm, "thinnest_at_mm": w.thinnest_at_mm,
            "thin": [{"location_mm": t.location_mm, "thickness_mm": t.thickness_mm,
                      "limit_mm": t.limit_mm, "kind": t.kind.value} for t in w.thin],
            "side_limit_mm": w.side_limit_mm, "skin_limit_mm": w.skin_limit_mm,
            "samples": w.samples}


def walls_of(doc: Mapping) -> Walls:
    """The :class:`Walls` of :func:`walls_document` (KeyError, TypeError or ValueError for
    another layout)."""
    at = doc["thinnest_at_mm"]
    return Walls(thinnest_mm=None if doc["thinnest_mm"] is None else float(doc["thinnest_mm"]),
                 thinnest_at_mm=None if at is None else tuple(float(c) for c in at),
                 thin=tuple(ThinWall(tuple(float(c) for c in t["location_mm"]),
                                     float(t["thickness_mm"]), float(t["limit_mm"]),
                                     WallKind(t["kind"])) for t in doc["thin"]),
                 side_limit_mm=float(doc["side_limit_mm"]),
                 skin_limit_mm=float(doc["skin_limit_mm"]), samples=int(doc["samples"]))


def stored_walls(stl: bytes, mesh: trimesh.Trimesh, settings: PrintSettings,
                 store: Store) -> Walls:
    """:func:`wall_thickness` of a part, read from ``store`` (the ``printability`` kind)
    when it holds it for the same mesh and settings (:func:`walls_key`), else computed and
    written there: a mass-only edit of the BOM casts no ray again."""
    return store.through_json(walls_key(stl, settings) if store.enabled else None,
                              lambda: wall_thickness(mesh, settings), walls_document, walls_of)


@per_object
def design_printability(design: Design, cache: bool = True) -> dict[str, PartPrintability]:
    """:func:`printability` kept for each design while it lives (the gate, the release and
    the report of one run share it; a Design is immutable; ``design_printability.put``
    keeps one computed in another process). Do not mutate the result."""
    return printability(design, cache)


def printability(design: Design, cache: bool = True) -> dict[str, PartPrintability]:
    """:class:`PartPrintability` of every printed part of ``design`` (by name, sorted), on
    the BOM's printer. The mass is the part's as composed (its FDM model, calibrated to the
    weighed mass when the BOM gives one). The wall checks are read from the store when it
    holds them (:func:`stored_walls`; ``cache`` False: neither read nor written)."""
    bom = design.bom
    store = Store(WALLS_KIND, True if cache else None)
    out: dict[str, PartPrintability] = {}
    for name in sorted(design.parts):
        part, built = bom.printed[name], design.parts[name]
        mesh = mesh_from_stl(built.stl)
        out[name] = part_printability(name, mesh, part.print, bom.printer,
                                      built.fdm.props.mass_kg, part.material.density_kg_m3,
                                      part.quantity, part.print_profile,
                                      stored_walls(built.stl, mesh, part.print, store))
    return out


def not_fitting(results: Mapping[str, PartPrintability]) -> list[str]:
    """The parts that do not fit the bed, sorted."""
    return sorted(n for n, r in results.items() if not r.fits)


def _r(x: float | None) -> float | None:
    return None if x is None else round_sig(float(x), 6)


def _vec(v) -> list[float] | None:
    return None if v is None else [_r(c) for c in v]


def _filament_doc(f: Filament) -> dict:
    return {"mass_g": _r(f.mass_kg / GRAM_KG), "length_m": _r(f.length_m),
            "volume_mm3": _r(f.volume_m3 / MM ** 3), "rough_time_h": _r(f.rough_time_s / 3600)}


def printer_document(printer: Printer) -> dict:
    """The printer as the documents give it (mm, mm/s)."""
    return {"name": printer.name, "bed_mm": _vec(b / MM for b in printer.bed_m),
            "margin_mm": _r(printer.margin_m / MM), "nozzle_mm": _r(printer.nozzle_m / MM),
            "filament_diameter_mm": _r(printer.filament_diameter_m / MM),
            "print_speed_mm_s": _r(printer.print_speed_m_s / MM)}


def printability_document(results: Mapping[str, PartPrintability], printer: Printer) -> dict:
    """The JSON document of :func:`printability` (``pdw print --json``): units in the keys,
    six significant digits."""
    parts = {}
    for name, r in sorted(results.items()):
        w = r.walls
        parts[name] = {
            "profile": r.profile, "quantity": r.quantity,
            "fits_bed": r.bed.fits, "turned_90deg": r.bed.turned,
            "size_mm": _vec(r.bed.size_mm),
            "overhang_mm2": _r(r.overhang_mm2),
            "thinnest_wall_mm": _r(w.thinnest_mm), "thinnest_wall_at_mm": _vec(w.thinnest_at_mm),
            "thin_walls": [{"at_mm": _vec(t.location_mm), "thickness_mm": _r(t.thickness_mm),
                            "limit_mm": _r(t.limit_mm), "kind": t.kind.value} for t in w.thin],
            "wall_limits_mm": {"side": _r(w.side_limit_mm), "skin": _r(w.skin_limit_mm)},
            "wall_samples": w.samples,
            "filament_per_unit": _filament_doc(r.filament),
            "filament_total": _filament_doc(r.total),
        }
    total = Filament(0.0, 0.0, 0.0, 0.0)
    for r in results.values():
        t = r.total
        total = Filament(total.mass_kg + t.mass_kg, total.volume_m3 + t.volume_m3,
                         total.length_m + t.length_m, total.rough_time_s + t.rough_time_s)
    return {
        "printer": printer_document(printer),
        "rules": {"support_angle_deg": SUPPORT_ANGLE_DEG, "wall_lines": WALL_LINES,
                  "skin_layers": SKIN_LAYERS, "side_wall_tilt_deg": SIDE_WALL_TILT_DEG,
                  "print_time": "rough: extruded volume / (line width x layer height x "
                                "print speed), no travel or acceleration"},
        "parts": parts,
        "not_fitting": not_fitting(results),
        "filament_total": _filament_doc(total),
    }


__all__ = ["BED_CONTACT_TOL_MM", "BedFit", "FIT_TOL_MM", "Filament", "MAX_SAMPLES", "MIN_SAMPLES",
           "PROBE_MM", "PartPrintability", "RAY_START_MM", "SAMPLES_PER_MM2", "SAMPLE_SEED",
           "SIDE_WALL_TILT_DEG", "SKIN_LAYERS", "SUPPORT_ANGLE_DEG", "THIN_CLUSTER_MM",
           "WALLS_KIND", "stored_walls", "walls_document", "walls_key", "walls_of",
           "THIN_REPORTED", "ThinWall", "WALL_FACES_DEG", "WALL_LINES", "WallKind", "Walls",
           "as_mesh", "bed_fit", "filament_use", "first_hit", "mesh_from_stl", "not_fitting",
           "overhang_area_mm2", "overhang_mask", "part_printability", "printability",
           "printability_document", "printer_document", "sample_count", "wall_thickness"]
