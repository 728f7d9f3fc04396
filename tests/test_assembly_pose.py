"""The robot's pose at a planar state and its glTF scene."""

from __future__ import annotations

import io
import json
import math
import struct

import numpy as np
import pytest
import trimesh

from pipeline.assembly.pose import (GroundPlane, foot_centre_m, robot_pose,
                                    segment_transform_mm, standing_q)
from pipeline.assembly.scene import GROUND_NODE, assembly_glb, assembly_scene
from pipeline.design.bom import SegmentName
from pipeline.design.geometry import design_solids


def test_zero_angles_put_the_segments_straight_down(built):
    pose = robot_pose(built.walker, 0.0, "outer", np.zeros(6))
    for seg in SegmentName:
        R = pose.T(seg)[:3, :3]
        assert np.allclose(R @ [0, 1, 0], [0, 0, -1])      # distal = down
        assert np.allclose(R @ [1, 0, 0], [1, 0, 0])       # forward = X
        assert np.allclose(R @ [0, 0, 1], [0, 1, 0])       # left = Y
    knee = pose.T(SegmentName.OUTER_SHANK)[:3, 3]
    assert np.allclose(knee, [0, 0, -1e3 * built.walker.leg("outer").L_U])


def test_a_positive_thigh_angle_moves_the_knee_forward_on_the_slope(built):
    a = math.radians(-3.0)
    q = np.array([0.1, 0.5, 0.2, 0.0, -0.1, 0.0])
    pose = robot_pose(built.walker, a, "inner", q)
    hip = pose.T(SegmentName.HIP)[:3, 3]
    knee = pose.T(SegmentName.INNER_SHANK)[:3, 3]
    L = 1e3 * built.walker.leg("inner").L_U
    beta = 0.2 + a   # from the downward vertical
    assert np.allclose(knee - hip, L * np.array([math.sin(beta), 0, -math.cos(beta)]))
    assert pose.ground.height_mm(hip) == pytest.approx(500.0)


def test_segment_transform_is_a_rotation():
    T = segment_transform_mm(0.7, (1, 2, 3))
    assert np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3))
    assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0)


@pytest.mark.parametrize("slope_deg,stance", [(-3.0, "outer"), (-2.5, "inner")])
def test_the_stance_foot_touches_the_ground(built, slope_deg, stance):
    a = math.radians(slope_deg)
    q = standing_q(built.walker, stance, [0.15, 0.0, -0.3, -0.4])
    pose = robot_pose(built.walker, a, stance, q)
    shank = SegmentName.OUTER_SHANK if stance == "outer" else SegmentName.INNER_SHANK
    T = pose.T(shank)
    low = min(float(np.min((np.asarray(p.solid_mm.to_mesh().vert_properties)[:, :3]
                            @ T[:3, :3].T + T[:3, 3]) @ pose.ground.normal))
              for p in design_solids(built)[shank])
    # the sole's outer surface is the foot circle (a polygon of it: within its chord error)
    assert low == pytest.approx(0.0, abs=0.15)
    c = foot_centre_m(built.walker, stance, q[2], q[3])
    assert q[1] + c[1] == pytest.approx(built.walker.leg(stance).R)


def test_ground_plane_frame():
    g = GroundPlane(math.radians(-4.0))
    assert g.tangent[2] < 0 and g.normal[2] > 0
    assert g.height_mm(100 * g.tangent) == pytest.approx(0.0, abs=1e-12)


def test_bad_pose_input_is_refused(built):
    with pytest.raises(ValueError, match="stance"):
        robot_pose(built.walker, 0.0, "left", np.zeros(6))
    with pytest.raises(ValueError, match="finite"):
        robot_pose(built.walker, 0.0, "outer", [0, 0, math.nan, 0, 0, 0])


@pytest.mark.slow
def test_the_glb_has_one_named_node_per_placed_solid_with_metadata(built):
    data = assembly_glb(built)
    assert assembly_glb(built) == data                       # deterministic
    placed = [p for v in design_solids(built).values() for p in v]
    scene = trimesh.load(io.BytesIO(data), file_type="glb")
    nodes = [n for n in scene.graph.nodes_geometry if n != GROUND_NODE]
    assert len(nodes) == len(placed)
    assert len(set(nodes)) == len(nodes)
    assert "outer_shank/foot (mirrored)" in nodes
    n = json.loads(data[20:20 + struct.unpack_from("<I", data, 12)[0]])
    by_name = {x["name"]: x for x in n["nodes"]}
    foot = by_name["outer_shank/foot (mirrored)"]["extras"]
    assert foot["part"] == "foot_outer" and foot["segment"] == "outer_shank"
    assert foot["mass_g"] > 0 and foot["mass_source"] in ("fdm model", "weighed")
    nuts = [x for x in n["nodes"] if x.get("extras", {}).get("part") == "nut_m3"]
    assert len({x["mesh"] for x in nuts}) <= 2                # shared: plain + mirrored
    total = sum(x["extras"]["mass_g"] * x["extras"]["quantity"] for x in n["nodes"]
                if "mass_g" in x.get("extras", {}))
    assert 0 < total < 1e3 * built.total_mass_kg


def test_scene_nodes_sit_at_the_pose(built):
    pose = robot_pose(built.walker, 0.0, "outer", np.array([0, 0.6, 0, 0, 0, 0]))
    scene = assembly_scene(built, pose)
    T, _ = scene.graph.get("hip/hip shaft")
    assert T[2, 3] == pytest.approx(600.0)
