"""The parts of each segment as solids, placed in the segment frame.

Every placed part of ``bom/assembly.yaml`` becomes a :class:`PlacedSolid`: a printed part
is its generated mesh (the STL the design released), a bought part its BOM primitive
(cylinder, tube or box, axis = local z, centred on its origin); point masses have no solid.
Placements follow :mod:`pipeline.design.segments` exactly (``p_segment = R p_part +
position``; a mirrored copy is reflected through the segment's z = 0 plane), so the solids
sit where the mass model puts their mass.

Units: **mm** for every solid and transform here (the parts' own unit, and the unit of
fits and print checks), named ``*_mm``; the segment frames are those of
:mod:`pipeline.design.bom.types` (origin on the proximal joint axis, x forward, y distal,
z = x × y).
"""

from __future__ import annotations

import functools
import struct
from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping

import manifold3d as m3d
import numpy as np

from parts.mesh import BINARY_HEADER_BYTES, BINARY_PREFIX_BYTES, STL_FACET
from pipeline.core.errors import GeometryError
from pipeline.design.bom import AXIS_ROTATION, BoughtPart, PartKind, PrimitiveKind, SegmentName

# facets of a primitive's circle: fine enough that a 0.1 mm fit on a 6 mm shaft is
# resolved (the chord error of a 3 mm radius over 96 facets is 1.6 µm)
CIRCLE_SEGMENTS = 96
MIRROR_Z = np.diag([1.0, 1.0, -1.0])
M_TO_MM = 1e3


@dataclass(frozen=True, eq=False)
class PlacedSolid:
    """One pose of one placement line: ``quantity`` copies of ``part`` share it.

    Attributes
    ----------
    segment : SegmentName
    label : str
        The placement's label; the mirrored pose's label ends in ``" (mirrored)"``.
    part : str
    kind : PartKind
    quantity : int
        Units at this pose (the BOM's ``quantity``).
    mirrored : bool
    T_segment_part_mm : ndarray, shape (4, 4)
        Part frame → segment frame, translation in mm (for a mirrored pose the rotation is
        the reflected one, ``M R M``, applied to the part reflected through its own z = 0).
    solid_mm : manifold3d.Manifold
        The part in the segment frame [mm].
    unit_mass_kg : float
        One unit's mass as the mass model uses it.
    mass_source : str
        ``measured``, ``catalogue`` or ``estimate`` (bought), ``weighed`` or ``fdm model``
        (printed).
    """

    segment: SegmentName
    label: str
    part: str
    kind: PartKind
    quantity: int
    mirrored: bool
    T_segment_part_mm: np.ndarray
    solid_mm: m3d.Manifold
    unit_mass_kg: float
    mass_source: str

    @property
    def name(self) -> str:
        """``"<segment>/<label>"``: unique within the robot."""
        return f"{self.segment.value}/{self.label}"

    @functools.cached_property
    def box_mm(self) -> np.ndarray:
        """(6,) the solid's bounding box in the segment frame [mm]: min x, y, z, max x,
        y, z."""
        return np.asarray(self.solid_mm.bounding_box(), dtype=float)


def stl_solid_mm(stl: bytes, name: str) -> m3d.Manifold:
    """A binary STL (mm) as a Manifold, vertices merged where their float32 coordinates are
    equal (the STL of a Manifold shares them exactly).

    Raises
    ------
    GeometryError
        The STL is empty or not a closed manifold.
    """
    count = (struct.unpack_from("<I", stl, BINARY_HEADER_BYTES)[0]
             if len(stl) >= BINARY_PREFIX_BYTES else 0)
    if count == 0:
        raise GeometryError(f"part {name!r}: its mesh is empty")
    rec = np.frombuffer(stl, dtype=STL_FACET, count=count, offset=BINARY_PREFIX_BYTES)
    corners = rec["v"].reshape(-1, 3)
    verts, index = np.unique(corners, axis=0, return_inverse=True)
    mesh = m3d.Mesh(vert_properties=np.ascontiguousarray(verts, dtype=np.float32),
                    tri_verts=np.ascontiguousarray(index.reshape(-1, 3), dtype=np.uint32))
    solid = m3d.Manifold(mesh)
    if solid.status() != m3d.Error.NoError or solid.is_empty():
        raise GeometryError(f"part {name!r}: its mesh is not a closed manifold "
                            f"({solid.status().name})")
    return solid


def _cylinder(d_mm: float, length_mm: float) -> m3d.Manifold:
    return m3d.Manifold.cylinder(length_mm, 0.5 * d_mm, 0.5 * d_mm, CIRCLE_SEGMENTS, True)


def belt_loop_solid_mm(loop) -> m3d.Manifold:
    """A :class:`~pipeline.design.bom.BeltLoop` as a solid [mm]: the band between the hull
    of the two pulley circles and the hull of those circles grown by the belt's thickness,
    extruded over its width along z, centred."""
    r, h = 0.5 * loop.pulley_diameter_m * M_TO_MM, 0.5 * loop.centre_distance_m * M_TO_MM

    def stadium(radius: float) -> m3d.CrossSection:
        c = m3d.CrossSection.circle(radius, CIRCLE_SEGMENTS)
        return m3d.CrossSection.batch_hull([c.translate((0.0, -h)), c.translate((0.0, h))])

    band = stadium(r + loop.thickness_m * M_TO_MM) - stadium(r)
    w = loop.width_m * M_TO_MM
    return m3d.Manifold.extrude(band, w).translate((0.0, 0.0, -0.5 * w))


def primitive_solid_mm(part: BoughtPart) -> m3d.Manifold | None:
    """A bought part's solid [mm]: its ``assembly_shape`` if it has one, else its BOM
    primitive (axis = local z, centred); None for a point mass."""
    if part.assembly_shape is not None:
        return belt_loop_solid_mm(part.assembly_shape)
    g = part.geometry
    if g.kind is PrimitiveKind.POINT:
        return None
    if g.kind is PrimitiveKind.CYLINDER:
        return _cylinder(g.diameter_m * M_TO_MM, g.length_m * M_TO_MM)
    if g.kind is PrimitiveKind.TUBE:
        length = g.length_m * M_TO_MM
        # the bore cut longer than the tube so no face of the two coincides
        return (_cylinder(g.outer_diameter_m * M_TO_MM, length)
                - _cylinder(g.inner_diameter_m * M_TO_MM, length + 1.0))
    if g.kind is PrimitiveKind.BOX:
        solid = m3d.Manifold.cube(tuple(float(s) * M_TO_MM for s in g.size_m), True)
        for b in g.bores:
            # cut longer than the box so no face of the two coincides
            c = _cylinder(b.diameter_m * M_TO_MM, g.size_m[b.axis.index] * M_TO_MM + 1.0)
            T = np.eye(4)
            T[:3, :3] = AXIS_ROTATION[b.axis]
            T[:3, 3] = np.asarray(b.at_m) * M_TO_MM
            solid = solid - c.transform(np.ascontiguousarray(T[:3, :]))
        return solid
    raise ValueError(f"{part.name}: unknown primitive kind {g.kind!r}")


def part_solids_mm(bom, stl_of: Mapping[str, bytes]) -> dict[str, m3d.Manifold | None]:
    """One unit of every placed part as a solid in its own frame [mm] (None: a point mass).

    Parameters
    ----------
    bom : pipeline.design.bom.Bom
    stl_of : mapping printed part name → its binary STL (mm, part frame)
    """
    names = sorted({pl.part for seg in bom.segments.values() for pl in seg.placements})
    out: dict[str, m3d.Manifold | None] = {}
    for n in names:
        out[n] = (stl_solid_mm(stl_of[n], n) if n in bom.printed
                  else primitive_solid_mm(bom.bought[n]))
    return out


def transform_mm(rotation: np.ndarray, position_m: np.ndarray) -> np.ndarray:
    """The 4×4 homogeneous transform of a rotation and a position in m, translation in mm."""
    T = np.eye(4)
    T[:3, :3] = rotation
    T[:3, 3] = np.asarray(position_m, dtype=float) * M_TO_MM
    return T


def placed(solid: m3d.Manifold, T_mm: np.ndarray, mirrored: bool) -> m3d.Manifold:
    """``solid`` (part frame) in the segment frame: reflected through its own z = 0 first
    when ``mirrored`` (see :func:`pipeline.design.segments.place`)."""
    if mirrored:
        solid = solid.mirror((0.0, 0.0, 1.0))
    return solid.transform(np.ascontiguousarray(T_mm[:3, :]))


def _mass_source(bom, name: str) -> str:
    if name in bom.bought:
        return bom.bought[name].mass_source.value
    return "weighed" if bom.printed[name].weighed_mass_kg is not None else "fdm model"


def segment_solids(bom, solids: Mapping[str, m3d.Manifold | None],
                   unit_mass_kg: Mapping[str, float], segment: SegmentName
                   ) -> tuple[PlacedSolid, ...]:
    """Every pose of every placement line of ``segment`` that has a solid, in BOM order.

    Parameters
    ----------
    solids : from :func:`part_solids_mm`
    unit_mass_kg : part name → one unit's mass [kg] as the mass model uses it
    """
    out = []
    for pl in bom.segments[segment].placements:
        solid = solids[pl.part]
        if solid is None:
            continue
        for p, r, mirrored in pl.poses():
            T = transform_mm(r, p)
            label = pl.label + (" (mirrored)" if mirrored else "")
            out.append(PlacedSolid(segment, label, pl.part, pl.part_kind, pl.quantity,
                                   mirrored, T, placed(solid, T, mirrored),
                                   float(unit_mass_kg[pl.part]), _mass_source(bom, pl.part)))
    return tuple(out)


def point_masses(bom, segment: SegmentName) -> tuple[tuple[str, str, int], ...]:
    """(label, part, copies) of the placement lines of ``segment`` that have no solid."""
    return tuple((pl.label, pl.part, pl.copies) for pl in bom.segments[segment].placements
                 if pl.part_kind is PartKind.BOUGHT
                 and bom.bought[pl.part].geometry.kind is PrimitiveKind.POINT)


@functools.lru_cache(maxsize=4)
def design_solids(design) -> Mapping[SegmentName, tuple[PlacedSolid, ...]]:
    """Every segment's placed solids of a :class:`pipeline.design.build.Design` [mm], read
    only (kept for the last few designs: the assembly checks, the scene and the robot
    descriptions of one run share them; a Design is immutable and hashed by identity)."""
    bom = design.bom
    solids = part_solids_mm(bom, {n: b.stl for n, b in design.parts.items()})
    mass = {n: p.mass_kg for n, p in design.unit_props.items()}
    return MappingProxyType({name: segment_solids(bom, solids, mass, name)
                             for name in bom.segments})


__all__ = [
    "CIRCLE_SEGMENTS", "PlacedSolid", "belt_loop_solid_mm", "design_solids", "part_solids_mm", "placed",
    "point_masses", "primitive_solid_mm", "segment_solids", "stl_solid_mm", "transform_mm",
]
