"""The assembled robot as a trimesh scene and a glTF binary (GLB), in the world frame.

One node per placed solid (:class:`pipeline.design.geometry.PlacedSolid`), named by
``PlacedSolid.name`` (``"outer_shank/foot (mirrored)"``; a name that two placement lines
share gets `` [2]``, `` [3]`` … on its later copies, in BOM order), with the transform
T_world_segment · T_segment_part [mm] (:mod:`pipeline.assembly.pose`). Geometry is shared:
one mesh per part in its own frame and one for its mirror image (a mirrored pose is the
part reflected through its own z = 0, then placed), so 30 copies of a nut are one mesh.
The ground is the node ``ground``: a square of :data:`GROUND_HALF_SIZE_MM` in the slope
plane, under the stance foot. Each part node's glTF ``extras``: ``part``, ``segment``,
``quantity`` (copies at this pose), ``mass_g`` (one unit), ``mass_source``.

World frame: X forward, Z up, Y left, mm (the MJCF's, in mm). :func:`assembly_glb` puts
the design's gait at the gentlest required incline, step with the outer leg in stance, at
a phase of that step (default :data:`MID_SWING_PHASE`), and writes it in glTF's own
convention (metres, +Y up: :data:`T_GLTF_WORLD`), which viewers assume.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import trimesh

from pipeline.assembly.motion import gait_motions, required_inclines_deg
from pipeline.assembly.pose import RobotPose, robot_pose
from pipeline.design.geometry import design_solids, part_solids_mm

MID_SWING_PHASE = 0.5
SCENE_STANCE = "outer"
GROUND_HALF_SIZE_MM = 400.0
GROUND_NODE = "ground"
# glTF ← world: mm → m, and Z up → Y up (x stays forward: (x, y, z) → (x, z, −y))
T_GLTF_WORLD = np.diag([1e-3, 1e-3, 1e-3, 1.0]) @ np.array(
    [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])


def _mesh(solid) -> trimesh.Trimesh:
    m = solid.to_mesh()
    return trimesh.Trimesh(vertices=np.asarray(m.vert_properties, dtype=np.float64)[:, :3],
                           faces=np.asarray(m.tri_verts, dtype=np.int64), process=False)


def assembly_scene(design, pose: RobotPose, T_frame_world: np.ndarray | None = None
                   ) -> trimesh.Scene:
    """The design's placed solids at ``pose`` (module docstring); ``T_frame_world``: the
    scene's frame ← the world frame (default the world frame itself, mm)."""
    T_fw = np.eye(4) if T_frame_world is None else np.asarray(T_frame_world, dtype=float)
    bom = design.bom
    unit = part_solids_mm(bom, {n: b.stl for n, b in design.parts.items()})
    scene = trimesh.Scene(base_frame="world")
    meshes: dict[str, trimesh.Trimesh] = {}
    seen: dict[str, int] = {}
    for segment, placed in design_solids(design).items():
        T_ws = T_fw @ pose.T(segment)
        for ps in placed:
            key = ps.part + (".mirrored" if ps.mirrored else "")
            if key not in meshes:
                solid = unit[ps.part]
                meshes[key] = _mesh(solid.mirror((0.0, 0.0, 1.0)) if ps.mirrored else solid)
                scene.geometry[key] = meshes[key]
            seen[ps.name] = seen.get(ps.name, 0) + 1
            name = ps.name if seen[ps.name] == 1 else f"{ps.name} [{seen[ps.name]}]"
            scene.graph.update(frame_from="world", frame_to=name,
                               matrix=T_ws @ ps.T_segment_part_mm, geometry=key,
                               metadata={"part": ps.part, "segment": segment.value,
                                         "quantity": int(ps.quantity),
                                         "mass_g": round(1e3 * ps.unit_mass_kg, 4),
                                         "mass_source": ps.mass_source})
    h = GROUND_HALF_SIZE_MM
    ground = trimesh.Trimesh(vertices=[[-h, -h, 0.0], [h, -h, 0.0], [h, h, 0.0], [-h, h, 0.0]],
                             faces=[[0, 1, 2], [0, 2, 3]], process=False)
    scene.geometry[GROUND_NODE] = ground
    scene.graph.update(frame_from="world", frame_to=GROUND_NODE,
                       matrix=T_fw @ pose.ground.transform_mm(), geometry=GROUND_NODE,
                       metadata={"slope_rad": float(pose.slope_rad)})
    return scene


def gait_pose(design, incline_deg: float, phase: float, stance: str = SCENE_STANCE
              ) -> RobotPose:
    """The design's gait at ``incline_deg`` [deg], step with ``stance`` in stance, at
    ``phase`` in [0, 1] of that step."""
    if not 0.0 <= phase <= 1.0:
        raise ValueError(f"phase must lie in [0, 1], got {phase!r}")
    slope = math.radians(incline_deg)
    motion = next(m for m in gait_motions(design.walker, slope) if m.stance == stance)
    return robot_pose(design.walker, slope, stance, motion.q_at(phase))


@functools.lru_cache(maxsize=4)
def assembly_glb(design, phase: float = MID_SWING_PHASE) -> bytes:
    """GLB bytes of the robot at the gentlest required incline's gait at ``phase``
    (deterministic: same design and phase, same bytes)."""
    incline = required_inclines_deg(design.bom.targets)[0]
    scene = assembly_scene(design, gait_pose(design, incline, phase), T_GLTF_WORLD)
    scene.metadata["incline_deg"] = float(incline)
    scene.metadata["phase"] = float(phase)
    scene.metadata["stance"] = SCENE_STANCE
    return trimesh.exchange.gltf.export_glb(scene, include_normals=False)


__all__ = ["GROUND_HALF_SIZE_MM", "GROUND_NODE", "MID_SWING_PHASE", "SCENE_STANCE",
           "assembly_glb", "assembly_scene", "gait_pose"]
