"""The visual mesh of each 3D-model body: the placed parts of its segment, in its frame.

One body of the MuJoCo (:mod:`pipeline.sim3d.mjcf`) and URDF (:mod:`pipeline.sim3d.urdf`)
models is one segment (:data:`BODY_SEGMENTS`), its frame the segment frame (origin on the
proximal joint axis, x forward, y distal, z = x × y = left). Its visual mesh is the
concatenation of the triangle meshes of every placed solid of the segment
(:func:`pipeline.design.geometry.design_solids`: the printed parts' released meshes and the
bought parts' BOM primitives; point masses have none), with no boolean union: touching or
overlapping parts stay separate closed shells in one file. ``quantity`` copies at one pose
are one shell. The outer shank segment is split into a left and a right body by the sign of
each placed solid's volume centroid z, as :func:`pipeline.sim3d.mjcf.split_by_side` splits
its mass; a solid centred on z = 0 goes into both (its mass is halved between them).

The meshes are binary STL in **mm** (the parts' unit; the models scale them by 0.001),
deterministic (fixed header, the solids in BOM order).
"""

from __future__ import annotations

import enum
from typing import Mapping, Sequence

import numpy as np

from parts.mesh import mesh_arrays, triangles_stl_bytes
from pipeline.design.bom import SegmentName
from pipeline.design.geometry import PlacedSolid, design_solids

STL_HEADER = b"pdw body visual mesh binary STL (mm, body frame)".ljust(80, b" ")
# |centroid z| below this [mm] counts as on the mid-plane (goes into both outer shanks)
MID_PLANE_TOLERANCE_MM = 1e-6
MESH_SCALE = 1e-3   # STL mm -> model m


class Side(enum.Enum):
    """Which placed solids of a segment a body takes: all, or those left (centroid z > 0)
    or right (z < 0) of the segment's mid-plane."""

    ALL = "all"
    LEFT = "left"
    RIGHT = "right"


# body name -> (segment, side): the bodies of pipeline.sim3d.mjcf.walker_spec, in its order
BODY_SEGMENTS: dict[str, tuple[SegmentName, Side]] = {
    "hip": (SegmentName.HIP, Side.ALL),
    "outer_thigh": (SegmentName.OUTER_THIGH, Side.ALL),
    "outer_shank_left": (SegmentName.OUTER_SHANK, Side.LEFT),
    "outer_shank_right": (SegmentName.OUTER_SHANK, Side.RIGHT),
    "inner_thigh": (SegmentName.INNER_THIGH, Side.ALL),
    "inner_shank": (SegmentName.INNER_SHANK, Side.ALL),
}


def triangles_mm(solid: PlacedSolid) -> np.ndarray:
    """The triangles of a placed solid, shape (m, 3, 3) [mm, segment frame], CCW outward."""
    v, f = mesh_arrays(solid.solid_mm)
    return v[f]


def centroid_mm(tri: np.ndarray) -> np.ndarray:
    """Volume centroid [mm], shape (3,), of the closed surface ``tri`` (m, 3, 3) (the
    divergence theorem over the tetrahedra from the origin)."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    vol6 = np.einsum("ij,ij->i", a, np.cross(b, c))
    total = vol6.sum()
    if total <= 0.0:
        raise ValueError("centroid of a surface that encloses no volume")
    return (vol6[:, None] * (a + b + c)).sum(axis=0) / (4.0 * total)


def side_of(tri: np.ndarray) -> Side:
    """LEFT or RIGHT by the sign of the volume centroid z of ``tri``; ALL on the mid-plane."""
    z = float(centroid_mm(tri)[2])
    if abs(z) < MID_PLANE_TOLERANCE_MM:
        return Side.ALL
    return Side.LEFT if z > 0 else Side.RIGHT


def select(solids: Sequence[PlacedSolid], side: Side
           ) -> list[tuple[PlacedSolid, np.ndarray]]:
    """The placed solids (with their triangles, mm) a body of ``side`` takes, in order."""
    out = []
    for s in solids:
        tri = triangles_mm(s)
        if side is Side.ALL or side_of(tri) in (side, Side.ALL):
            out.append((s, tri))
    return out


def stl_of_triangles(tri: np.ndarray) -> bytes:
    """Binary STL of triangles (m, 3, 3) [mm] with this module's header
    (:func:`parts.mesh.triangles_stl_bytes`)."""
    return triangles_stl_bytes(tri, STL_HEADER)


def body_parts(design) -> dict[str, list[PlacedSolid]]:
    """Body name -> the placed solids of its visual mesh (BOM order), for a
    :class:`pipeline.design.build.Design`."""
    by_segment = design_solids(design)
    return {body: [s for s, _ in select(by_segment[seg], side)]
            for body, (seg, side) in BODY_SEGMENTS.items()}


def body_meshes(design) -> dict[str, bytes]:
    """Body name -> its visual mesh as a binary STL [mm, body frame] (module docstring).

    Raises
    ------
    ValueError
        A body has no solid (a segment of point masses only).
    """
    by_segment = design_solids(design)
    out: dict[str, bytes] = {}
    for body, (seg, side) in BODY_SEGMENTS.items():
        chosen = select(by_segment[seg], side)
        if not chosen:
            raise ValueError(f"body {body!r}: segment {seg.value} has no solid for its mesh")
        out[body] = stl_of_triangles(np.concatenate([t for _, t in chosen]))
    return out


def mesh_file(body: str) -> str:
    """The file name of a body's mesh: ``<body>.stl``."""
    return f"{body}.stl"


def file_names(bodies: Mapping[str, object] | Sequence[str]) -> dict[str, str]:
    """Body name -> its mesh file name, for the given bodies."""
    return {b: mesh_file(b) for b in bodies}


__all__ = ["BODY_SEGMENTS", "MESH_SCALE", "MID_PLANE_TOLERANCE_MM", "STL_HEADER", "Side",
           "body_meshes", "body_parts", "centroid_mm", "file_names", "mesh_file", "select",
           "side_of", "stl_of_triangles", "triangles_mm"]
