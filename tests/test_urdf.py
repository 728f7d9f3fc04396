"""URDF export (pipeline/sim3d/urdf.py) and the bodies' visual meshes (pipeline/sim3d/meshes.py):
the URDF parses with urdf_parser_py, its links carry the pipeline's (and the MJCF's) mass
properties, its joints are the MJCF hinges (forward kinematics agree with MuJoCo), the meshes
are closed and complete, the files are deterministic, and ``pdw urdf`` writes them."""

from __future__ import annotations

import json
import math
import struct
import xml.etree.ElementTree as ET
from collections import Counter
from pathlib import Path
from types import SimpleNamespace

import manifold3d as m3d
import mujoco
import numpy as np
import pytest
from urdf_parser_py.urdf import URDF

from parts.mesh import mesh_arrays

import pipeline.cli as cli
from pipeline.cli import sim3d
from pipeline.core.errors import PdwError
from pipeline.design.bom import SegmentName
from pipeline.design.geometry import design_solids
from pipeline.design.massprops import MassProps, total
from pipeline.design.segments import bought_props, place
from pipeline.sim3d import meshes, mjcf, urdf

pytestmark = pytest.mark.mujoco

REL = 1e-9


@pytest.fixture(scope="module")
def files(built):
    return urdf.urdf_files(built)


@pytest.fixture(scope="module")
def robot(files):
    return URDF.from_xml_string(files["urdf/walker.urdf"].decode())


@pytest.fixture(scope="module")
def model(spec):
    return mujoco.MjModel.from_xml_string(mjcf.mjcf_xml(spec))


@pytest.fixture(scope="module")
def mjcf_inertials(spec):
    """body name -> (mass, pos, fullinertia) as written in the MJCF text."""
    root = ET.fromstring(mjcf.mjcf_xml(spec))
    out = {}
    for body in root.iter("body"):
        i = body.find("inertial")
        out[body.get("name")] = (float(i.get("mass")),
                                 np.array(i.get("pos").split(), dtype=float),
                                 np.array(i.get("fullinertia").split(), dtype=float))
    return out


def _full(I):
    I = np.asarray(I)
    return np.array([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])


def _close(a, b, rel=REL, floor=0.0):
    """Equal to ``rel`` relative to the largest magnitude of ``b`` (off-diagonal inertias
    and CoM components can be ~0), or to ``floor`` if that is larger."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale = max(float(np.max(np.abs(b))), floor)
    np.testing.assert_allclose(a, b, rtol=0, atol=rel * scale)


def _link_props(robot, name, frame=None) -> MassProps:
    i = robot.link_map[name].inertial
    assert i.origin.rpy == [0.0, 0.0, 0.0]
    return MassProps(i.mass, np.array(i.origin.xyz), np.array(i.inertia.to_matrix()),
                     frame or f"link:{name}")


# ----------------------------------------------------------------------------- structure
def test_links_are_the_mjcf_bodies_plus_a_massless_base(robot, spec):
    assert [l.name for l in robot.links] == [urdf.BASE_LINK] + [b.name for b in spec.bodies]
    assert robot.get_root() == urdf.BASE_LINK
    assert robot.link_map[urdf.BASE_LINK].inertial is None
    base = robot.joint_map[urdf.BASE_JOINT]
    assert (base.type, base.parent, base.child) == ("fixed", "base", "hip")


def test_base_orientation_is_the_mjcf_hip_orientation(robot, model):
    """rpy of base_to_hip = the MJCF hip body's quat (segment y -> world -Z, z -> world Y)."""
    roll, pitch, yaw = robot.joint_map[urdf.BASE_JOINT].origin.rpy
    cr, sr = math.cos(roll), math.sin(roll)
    R = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    assert pitch == 0.0 and yaw == 0.0
    Rm = np.empty(9)
    mujoco.mju_quat2Mat(Rm, model.body_quat[model.body("hip").id])
    np.testing.assert_allclose(R, Rm.reshape(3, 3), atol=1e-12)
    np.testing.assert_allclose(R @ [0, 1, 0], [0, 0, -1], atol=1e-15)


def test_joints_are_the_mjcf_hinges(robot, model):
    """Every MJCF hinge below the hip: a URDF revolute joint of the same name, parent,
    child, axis and origin; the belt equality is a mimic of the same joints."""
    hinges = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
              and model.joint(j).name != "hip_pitch"]
    assert sorted(model.joint(j).name for j in hinges) == sorted(
        j.name for j in robot.joints if j.type != "fixed")
    for j in hinges:
        name = model.joint(j).name
        uj = robot.joint_map[name]
        child = model.jnt_bodyid[j]
        parent = model.body_parentid[child]
        assert uj.type == "revolute"
        assert (uj.parent, uj.child) == (model.body(parent).name, model.body(child).name)
        np.testing.assert_array_equal(uj.axis, model.jnt_axis[j])
        np.testing.assert_allclose(uj.origin.xyz, model.body_pos[child], atol=1e-12)
        assert uj.origin.rpy == [0.0, 0.0, 0.0]
        assert np.all(model.body_quat[child] == [1, 0, 0, 0])
        assert uj.limit.effort == 0.0
    eq = model.equality("outer_belt")
    right = robot.joint_map[model.joint(int(eq.obj1id[0])).name]
    assert right.name == "outer_knee_right"
    assert right.mimic.joint == model.joint(int(eq.obj2id[0])).name == "outer_knee_left"
    assert (right.mimic.multiplier, right.mimic.offset) == (eq.data[1], eq.data[0]) == (1.0, 0.0)
    assert sum(j.mimic is not None for j in robot.joints) == 1


def _rot(axis, q):
    a = np.asarray(axis, dtype=float)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(q) * K + (1 - math.cos(q)) * K @ K


def test_forward_kinematics_agree_with_mujoco(robot, model):
    """The foot-sphere centres in the world at random joint angles: URDF chain (base at the
    MJCF world origin, hip slides and pitch zero) = MuJoCo."""
    rng = np.random.default_rng(1)
    q = {n: float(rng.uniform(-0.8, 0.8)) for n in
         ("outer_hip", "outer_knee_left", "inner_hip", "inner_knee")}
    q["outer_knee_right"] = q["outer_knee_left"]   # the mimic
    d = mujoco.MjData(model)
    for n, v in q.items():
        d.qpos[model.jnt_qposadr[model.joint(n).id]] = v
    mujoco.mj_forward(model, d)
    roll = robot.joint_map[urdf.BASE_JOINT].origin.rpy[0]
    R0 = np.array([[1, 0, 0], [0, math.cos(roll), -math.sin(roll)],
                   [0, math.sin(roll), math.cos(roll)]])
    pose = {urdf.BASE_LINK: (np.eye(3), np.zeros(3)), "hip": (R0, np.zeros(3))}
    todo = [j for j in robot.joints if j.type == "revolute"]
    while todo:
        j = next(j for j in todo if j.parent in pose)
        R, p = pose[j.parent]
        pose[j.child] = (R @ _rot(j.axis, q[j.name]), p + R @ np.array(j.origin.xyz))
        todo.remove(j)
    n = 0
    for link in robot.links:
        for c in link.collisions:
            R, p = pose[link.name]
            np.testing.assert_allclose(p + R @ np.array(c.origin.xyz),
                                       d.geom_xpos[model.geom(c.name).id], atol=1e-12)
            assert c.geometry.radius == model.geom_size[model.geom(c.name).id][0]
            n += 1
    assert n == 4   # two outer feet, two inner feet


# ----------------------------------------------------------------------------- inertials
def test_link_inertials_equal_the_pipeline_and_the_mjcf(robot, spec, model, mjcf_inertials):
    for b in spec.bodies:
        p = _link_props(robot, b.name)
        assert p.mass_kg == pytest.approx(b.props.mass_kg, rel=REL)
        _close(p.com_m, b.props.com_m)
        _close(p.inertia_com_kg_m2, b.props.inertia_com_kg_m2)
        m, pos, full = mjcf_inertials[b.name]
        assert p.mass_kg == pytest.approx(m, rel=REL)
        _close(p.com_m, pos)
        _close(_full(p.inertia_com_kg_m2), full)
        assert p.mass_kg == pytest.approx(model.body_mass[model.body(b.name).id], rel=REL)
    assert sum(_link_props(robot, b.name).mass_kg for b in spec.bodies) == pytest.approx(
        float(np.sum(model.body_mass)), rel=REL)


SEGMENT_LINKS = {SegmentName.HIP: ("hip",), SegmentName.OUTER_THIGH: ("outer_thigh",),
                 SegmentName.OUTER_SHANK: ("outer_shank_left", "outer_shank_right"),
                 SegmentName.INNER_THIGH: ("inner_thigh",),
                 SegmentName.INNER_SHANK: ("inner_shank",)}


@pytest.mark.parametrize("segment", list(SEGMENT_LINKS), ids=lambda s: s.value)
def test_links_equal_massprops_json(built, robot, segment):
    """The links of a segment (the outer shank's two summed) = massprops.json's segment, to
    its 9 significant digits, and = the composed segment to 1e-9."""
    frame = f"segment:{segment.value}"
    s = total([_link_props(robot, n, frame) for n in SEGMENT_LINKS[segment]], frame)
    seg = built.segments[segment].props
    assert s.mass_kg == pytest.approx(seg.mass_kg, rel=REL)
    _close(s.com_m, seg.com_m)
    _close(s.inertia_com_kg_m2, seg.inertia_com_kg_m2)
    doc = json.loads(built.files["massprops.json"])["segments"][segment.value]["total"]
    assert doc["frame"] == frame
    assert s.mass_kg == pytest.approx(doc["mass"]["value"], rel=1e-8)
    _close(s.com_m, doc["com"]["value"], rel=1e-8, floor=1e-3)   # the hip's CoM is 0: 1e-11 m
    _close(s.inertia_com_kg_m2, doc["inertia_about_com"]["value"], rel=1e-8)


# ----------------------------------------------------------------------------- meshes
def _triangles(stl: bytes) -> np.ndarray:
    count = struct.unpack_from("<I", stl, 80)[0]
    assert len(stl) == 84 + 50 * count
    rec = np.frombuffer(stl, dtype=[("n", "<f4", (3,)), ("v", "<f4", (9,)), ("a", "<u2")],
                        count=count, offset=84)
    return rec["v"].reshape(-1, 3, 3).astype(np.float64)


def _closed(tri: np.ndarray) -> bool:
    """Every directed edge (a, b) occurs as often as (b, a), vertices merged where their
    float32 coordinates are equal: a union of closed, consistently oriented shells."""
    _, index = np.unique(tri.reshape(-1, 3), axis=0, return_inverse=True)
    f = index.reshape(-1, 3).astype(np.int64)
    n = int(f.max()) + 1
    a = np.concatenate([f[:, 0], f[:, 1], f[:, 2]])
    b = np.concatenate([f[:, 1], f[:, 2], f[:, 0]])
    fwd, fwd_count = np.unique(a * n + b, return_counts=True)
    rev, rev_count = np.unique(b * n + a, return_counts=True)
    return bool(np.array_equal(fwd, rev) and np.array_equal(fwd_count, rev_count))


@pytest.fixture(scope="module")
def parts(built):
    return meshes.body_parts(built)


@pytest.fixture(scope="module")
def solids(built):
    return design_solids(built)


def test_visual_meshes_exist_are_closed_and_hold_every_placed_solid(files, robot, parts,
                                                                   solids):
    for link in robot.links[1:]:
        (vis,) = link.visuals
        assert vis.geometry.scale == [meshes.MESH_SCALE] * 3
        stl = files[f"urdf/{vis.geometry.filename}"]
        tri = _triangles(stl)
        assert _closed(tri), link.name
        expected = sum(len(meshes.triangles_mm(s)) for s in parts[link.name])
        assert len(tri) == expected > 0
        vol = np.einsum("ij,ij->", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])) / 6.0
        assert vol > 0
    # every placed solid of the robot is in exactly one body (none of the outer shank lies on
    # its mid-plane in the default design)
    placed = Counter(s.name for ss in parts.values() for s in ss)
    assert placed == Counter(s.name for ss in solids.values() for s in ss)


def test_a_mesh_with_a_missing_triangle_is_not_closed(files):
    tri = _triangles(files["urdf/meshes/inner_shank.stl"])
    assert _closed(tri) and not _closed(tri[1:])


def test_outer_shank_meshes_split_like_the_mass(built, parts, solids):
    """The side of each placed solid's volume centroid = the side of its CoM, by which
    mjcf.split_by_side splits the outer shank's mass (labels are unique in this segment)."""
    bom = built.bom
    seg = SegmentName.OUTER_SHANK
    props = {n: bought_props(p) for n, p in bom.bought.items()}
    props.update(built.printed_props)
    mass_side = {}
    for pl in bom.segments[seg].placements:
        for p, r, mirrored in pl.poses():
            z = place(props[pl.part], r, p, mirrored, pl.quantity, "s").com_m[2]
            mass_side[pl.label + (" (mirrored)" if mirrored else "")] = (
                meshes.Side.LEFT if z > 0 else meshes.Side.RIGHT)
    left = {s.label for s in parts["outer_shank_left"]}
    right = {s.label for s in parts["outer_shank_right"]}
    assert left and right and not left & right
    assert all(mass_side[x] is meshes.Side.LEFT for x in left)
    assert all(mass_side[x] is meshes.Side.RIGHT for x in right)
    assert len(left | right) == len(solids[seg])


def test_centroid_of_a_box_and_the_mid_plane():
    """A box's volume centroid is its centre; on z = 0 it belongs to both sides."""
    box = m3d.Manifold.cube((4.0, 6.0, 8.0), True).translate((1.0, -2.0, 3.0))
    v, f = mesh_arrays(box)
    np.testing.assert_allclose(meshes.centroid_mm(v[f]), [1.0, -2.0, 3.0], atol=1e-12)
    assert meshes.side_of(v[f]) is meshes.Side.LEFT
    assert meshes.side_of((v * [1, 1, -1])[f][:, ::-1]) is meshes.Side.RIGHT   # mirrored
    v0, f0 = mesh_arrays(m3d.Manifold.cube((4.0, 6.0, 8.0), True))
    assert meshes.side_of(v0[f0]) is meshes.Side.ALL
    with pytest.raises(ValueError, match="no volume"):
        meshes.centroid_mm(v[f][:, ::-1])   # inside out


def test_stl_of_triangles_round_trips():
    tri = np.array([[[0, 0, 0], [1, 0, 0], [0, 2, 0]], [[0, 0, 0], [0, 0, 3], [1, 0, 0]]], float)
    stl = meshes.stl_of_triangles(tri)
    assert stl[:80] == meshes.STL_HEADER
    np.testing.assert_array_equal(_triangles(stl), tri)
    normals = np.frombuffer(stl, dtype="<f4", count=3, offset=84)
    np.testing.assert_array_equal(normals, [0, 0, 1])


# ----------------------------------------------------------------------------- files
def test_files_are_deterministic_and_under_urdf(built, files):
    again = urdf.urdf_files(built)
    assert again == files
    assert set(files) == {"urdf/walker.urdf"} | {f"urdf/meshes/{b}.stl"
                                                 for b in meshes.BODY_SEGMENTS}
    assert urdf.urdf_document(built).encode() == files["urdf/walker.urdf"]
    # the URDF's meshes are the MJCF's
    mj = mjcf.mjcf_files(built)
    for b in meshes.BODY_SEGMENTS:
        assert mj[f"{mjcf.MESH_DIR}/{b}.stl"] == files[f"urdf/meshes/{b}.stl"]


def test_body_segments_are_the_mjcf_bodies(spec):
    assert list(meshes.BODY_SEGMENTS) == [b.name for b in spec.bodies]


def test_non_finite_numbers_and_unknown_meshes_are_refused(spec):
    b = spec.bodies[0]
    nan_props = SimpleNamespace(mass_kg=float("nan"), com_m=b.props.com_m,
                                inertia_com_kg_m2=b.props.inertia_com_kg_m2)
    bad = type(b)(b.name, b.parent, b.pos_m, b.joint, nan_props)
    broken = type(spec)((bad,) + spec.bodies[1:], spec.knee_stops, spec.g, spec.total_mass_kg)
    with pytest.raises(PdwError, match="non-finite"):
        urdf.urdf_xml(broken)
    with pytest.raises(PdwError, match="links the model does not have"):
        urdf.urdf_xml(spec, {"shin": "meshes/shin.stl"})


# ----------------------------------------------------------------------------- CLI
def test_pdw_urdf_writes_the_files_atomically(built, monkeypatch, tmp_path, capsys, files):
    monkeypatch.setattr(sim3d, "_design", lambda args: built)   # the default bom/, built once
    out = tmp_path / "g"
    assert cli.main(["urdf", "--out", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    for rel, data in files.items():
        assert (out / rel).read_bytes() == data
    assert (out / ".pdw-output").is_file()
    assert {f["status"] for f in doc["files"]} == {"written"}
    masses = {x["link"]: x["mass_kg"] for x in doc["links"]}
    robot = URDF.from_xml_file(str(out / "urdf" / "walker.urdf"))
    for name, m in masses.items():
        assert robot.link_map[name].inertial.mass == m
    assert doc["total_mass_kg"] == pytest.approx(3.70, abs=0.05)
    # a stale mesh in the owned folder goes; a second run changes nothing else
    (out / "urdf" / "meshes" / "old.stl").write_bytes(b"x")
    assert cli.main(["urdf", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "walker.urdf: unchanged" in text and "old.stl: removed" in text
    assert not (out / "urdf" / "meshes" / "old.stl").exists()


def test_pdw_urdf_refuses_a_foreign_folder(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert cli.main(["urdf", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and "Traceback" not in err
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]
