"""A stand-in for the assembled robot's GLB, for the report's assembly section and its
tests: every placed solid of :func:`pipeline.design.geometry.design_solids` with both legs
straight and hanging from the hip (thighs at the hip axis, each shank at its thigh's knee),
as a binary glTF with one named node per placed part and the node extras
``{part, mass_g, mass_source, segment, quantity}``.

glTF's frame: metres, +Y up; the segment frames' x forward, y distal (down), z left map to
glTF x, −y, −z (a rotation by π about x).
"""

from __future__ import annotations

import numpy as np
import trimesh

from pipeline.design.bom import SegmentName
from pipeline.design.geometry import design_solids

SEGMENT_TO_GLTF = np.diag([1.0, -1.0, -1.0])
MM_TO_M = 1e-3


def straight_assembly_glb(design) -> bytes:
    """The GLB of ``design`` with straight legs (module docstring); deterministic bytes."""
    segs = design.bom.segments
    knee_m = {SegmentName.OUTER_SHANK: segs[SegmentName.OUTER_THIGH].length_m,
              SegmentName.INNER_SHANK: segs[SegmentName.INNER_THIGH].length_m}
    scene = trimesh.Scene()
    for segment, solids in design_solids(design).items():
        T = np.eye(4)
        T[:3, :3] = SEGMENT_TO_GLTF
        T[:3, 3] = SEGMENT_TO_GLTF @ np.array([0.0, knee_m.get(segment, 0.0), 0.0])
        for ps in solids:
            mesh = ps.solid_mm.to_mesh()
            tm = trimesh.Trimesh(np.asarray(mesh.vert_properties[:, :3], dtype=float) * MM_TO_M,
                                 np.asarray(mesh.tri_verts, dtype=np.int64), process=False)
            extras = {"part": ps.part, "mass_g": round(1e3 * ps.unit_mass_kg, 3),
                      "mass_source": ps.mass_source, "segment": segment.value,
                      "quantity": ps.quantity}
            tm.metadata.update(extras)
            scene.add_geometry(tm, node_name=ps.name, geom_name=ps.name, transform=T,
                               metadata=extras)
    return scene.export(file_type="glb")
