"""MJCF export (pipeline/sim3d/mjcf.py): inertias from the pipeline, belt coupling, the visual
meshes (no mass, on the feet), determinism."""

import math
import struct
from pathlib import Path

import mujoco
import numpy as np
import pytest

from pipeline.core.errors import PdwError
from pipeline.sim3d import meshes, mjcf
from pipeline.design.bom import SegmentName
from pipeline.design.build import compute
from pipeline.design.massprops import MassProps, total

pytestmark = pytest.mark.mujoco

BOM = Path(__file__).resolve().parents[1] / "bom"


@pytest.fixture(scope="module")
def files(built):
    return mjcf.mjcf_files(built)


@pytest.fixture(scope="module")
def model(spec):
    return mujoco.MjModel.from_xml_string(mjcf.mjcf_xml(spec))


def _tensor(m, bid):
    """Full inertia tensor about the CoM in the body frame from MuJoCo's principal form."""
    R = np.empty(9)
    mujoco.mju_quat2Mat(R, m.body_iquat[bid])
    R = R.reshape(3, 3)
    return R @ np.diag(m.body_inertia[bid]) @ R.T


SEGMENT_OF = {"hip": SegmentName.HIP, "outer_thigh": SegmentName.OUTER_THIGH,
              "inner_thigh": SegmentName.INNER_THIGH, "inner_shank": SegmentName.INNER_SHANK}


@pytest.mark.parametrize("body", sorted(SEGMENT_OF))
def test_body_mass_com_inertia_equal_pipeline(built, model, body):
    seg = built.segments[SEGMENT_OF[body]].props
    bid = model.body(body).id
    assert model.body_mass[bid] == pytest.approx(seg.mass_kg, rel=1e-10)
    np.testing.assert_allclose(model.body_ipos[bid], seg.com_m, atol=1e-12)
    np.testing.assert_allclose(_tensor(model, bid), seg.inertia_com_kg_m2, rtol=1e-6, atol=1e-12)


def test_outer_shanks_sum_to_the_pipeline_segment(built, model):
    """The two outer shank bodies (same frame at equal knee angles) add up to OUTER_SHANK."""
    parts = []
    for side in ("left", "right"):
        bid = model.body(f"outer_shank_{side}").id
        parts.append(MassProps(float(model.body_mass[bid]), model.body_ipos[bid].copy(),
                               _tensor(model, bid), "segment:outer_shank"))
    s = total(parts, "segment:outer_shank")
    seg = built.segments[SegmentName.OUTER_SHANK].props
    assert s.mass_kg == pytest.approx(seg.mass_kg, rel=1e-10)
    np.testing.assert_allclose(s.com_m, seg.com_m, atol=1e-12)
    np.testing.assert_allclose(s.inertia_com_kg_m2, seg.inertia_com_kg_m2, rtol=1e-6, atol=1e-12)
    # mirror halves: equal masses, CoMs on opposite sides
    m0, m1 = (model.body_mass[model.body(f"outer_shank_{x}").id] for x in ("left", "right"))
    assert m0 == pytest.approx(m1, rel=0.02)
    assert model.body_ipos[model.body("outer_shank_left").id][2] > 0.05
    assert model.body_ipos[model.body("outer_shank_right").id][2] < -0.05


def test_total_mass_equals_bom(built, model):
    """Σ copies × unit mass over every placement of the BOM (independent of composition)."""
    bom = built.bom
    unit = {n: p.mass_kg for n, p in bom.bought.items()}
    unit.update({n: b.fdm.props.mass_kg for n, b in built.parts.items()})
    bom_mass = sum(unit[pl.part] * pl.copies for seg in bom.segments.values()
                   for pl in seg.placements)
    assert float(np.sum(model.body_mass)) == pytest.approx(bom_mass, rel=1e-10)
    assert bom_mass == pytest.approx(3.7, abs=0.05)  # the thesis robot's mass


def test_inertia_not_inferred_from_geoms(model):
    assert all(model.geom_contype[g] == 0 or model.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE
               for g in range(model.ngeom))
    # moving a geom would change nothing: inertiafromgeom is off (hip body has only visuals)
    assert model.body_mass[0] == 0.0


def test_foot_sphere_on_the_foot_circle(built, model):
    """Centre = (R sin ε, L_B − R cos ε) in the shank frame; radius R."""
    foot = built.bom.segments[SegmentName.INNER_SHANK].foot
    L_B = built.segments[SegmentName.INNER_SHANK].length_m
    g = model.geom("inner_foot_0").id
    assert model.geom_size[g][0] == pytest.approx(foot.radius_m)
    np.testing.assert_allclose(model.geom_pos[g][:2],
                               [foot.radius_m * math.sin(foot.eps_rad),
                                L_B - foot.radius_m * math.cos(foot.eps_rad)], atol=1e-12)
    # the shank end (0, L_B) lies on the circle
    c = model.geom_pos[g][:2]
    assert math.hypot(0 - c[0], L_B - c[1]) == pytest.approx(foot.radius_m, abs=1e-12)


def test_knee_joints_positive_moves_foot_forward(model):
    d = mujoco.MjData(model)
    mujoco.mj_forward(model, d)
    x0 = d.geom_xpos[model.geom("inner_foot_0").id][0]
    d.qpos[model.jnt_qposadr[model.joint("inner_knee").id]] = 0.2
    mujoco.mj_forward(model, d)
    assert d.geom_xpos[model.geom("inner_foot_0").id][0] > x0 + 0.02


def test_belt_couples_outer_knees(model):
    d = mujoco.MjData(model)
    d.qpos[model.jnt_qposadr[model.joint("hip_z").id]] = 2.0   # in the air
    d.qvel[model.jnt_dofadr[model.joint("outer_knee_left").id]] = 3.0
    for _ in range(400):
        mujoco.mj_step(model, d)
    a = d.qpos[model.jnt_qposadr[model.joint("outer_knee_left").id]]
    b = d.qpos[model.jnt_qposadr[model.joint("outer_knee_right").id]]
    assert abs(a) > 0.05
    assert a == pytest.approx(b, abs=1e-3)


def test_export_deterministic(built, files, tmp_path):
    a = mjcf.mjcf_xml(mjcf.design_spec(built))
    b = mjcf.mjcf_xml(mjcf.design_spec(compute(BOM, progress=False)))
    assert a.encode() == b.encode()
    changed = mjcf.export(built, tmp_path / "1")
    assert sorted(changed) == sorted(tmp_path / "1" / rel for rel in files)
    for rel, data in files.items():   # a second call's bytes (the fixture)
        assert (tmp_path / "1" / rel).read_bytes() == data
    mujoco.MjModel.from_xml_path(str(tmp_path / "1" / "walker.xml"))


def test_knee_stop_values_stored(built, model):
    ks = built.bom.knee_stop
    k, d, stop = model.numeric("knee_stop_inner_knee").data
    assert (k, d) == (ks.stiffness_nm_per_rad, ks.damping_nms_per_rad)
    assert stop == pytest.approx(math.radians(1.0))
    k2, d2, _ = model.numeric("knee_stop_outer_knee_left").data
    assert (k2 * 2, d2 * 2) == (k, d)


# -- visual meshes -----------------------------------------------------------------------------
def _stl_vertices_m(stl: bytes) -> np.ndarray:
    n = struct.unpack_from("<I", stl, 80)[0]
    rec = np.frombuffer(stl, dtype=[("n", "<f4", (3,)), ("v", "<f4", (9,)), ("a", "<u2")],
                        count=n, offset=84)
    return rec["v"].reshape(-1, 3).astype(float) * meshes.MESH_SCALE


def test_mesh_visuals_load_and_carry_no_mass(files, model, spec, tmp_path):
    """MuJoCo loads walker.xml with its mjcf/*.stl (from a folder and from memory); each body
    has one mesh visual (group 1, no contacts); the body masses, CoMs and inertias are those of
    the model without visuals, bit for bit; the foot spheres are the only collision geoms."""
    for rel, data in files.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_bytes(data)
    from_path = mujoco.MjModel.from_xml_path(str(tmp_path / mjcf.MJCF_FILE))
    from_memory = mujoco.MjModel.from_xml_string(
        files[mjcf.MJCF_FILE].decode(), assets={k: v for k, v in files.items() if k.endswith(".stl")})
    for m in (from_path, from_memory):
        assert m.nmesh == len(meshes.BODY_SEGMENTS) == m.nbody - 1
        for name in meshes.BODY_SEGMENTS:
            bid = m.body(name).id
            vis = [g for g in range(m.ngeom) if m.geom_bodyid[g] == bid
                   and m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH]
            assert [m.geom(g).name for g in vis] == [f"{name}_vis"]
            g = vis[0]
            assert (m.geom_contype[g], m.geom_conaffinity[g], m.geom_group[g]) == (0, 0, 1)
        colliding = {m.geom(g).name for g in range(m.ngeom) if m.geom_contype[g]}
        assert all(m.geom_type[m.geom(n).id] == mujoco.mjtGeom.mjGEOM_SPHERE for n in colliding)
        assert colliding == {f.name for b in spec.bodies for f in b.feet}
        for attr in ("body_mass", "body_ipos", "body_inertia", "body_iquat", "body_pos",
                     "body_quat"):
            np.testing.assert_array_equal(getattr(m, attr), getattr(model, attr), err_msg=attr)


def test_simulation_model_has_no_visuals(spec):
    xml = mjcf.mjcf_xml(spec)
    assert "mesh" not in xml and "capsule" not in xml
    with pytest.raises(PdwError, match="bodies the model does not have"):
        mjcf.mjcf_xml(spec, meshes={"shin": "shin.stl"})


def test_foot_meshes_sit_on_the_foot_spheres(files, spec):
    """The lowest point (max y) of a shank's mesh is its foot sphere's, centre_y + R, below
    the sphere's centre: the visual and the collision feet coincide."""
    for b in spec.bodies:
        if not b.feet:
            continue
        v = _stl_vertices_m(files[f"{mjcf.MESH_DIR}/{meshes.mesh_file(b.name)}"])
        f = b.feet[0]
        assert v[:, 1].max() == pytest.approx(f.centre_m[1] + f.radius_m, abs=5e-4)
        lowest = v[v[:, 1] > v[:, 1].max() - 1e-4]
        assert lowest[:, 0].mean() == pytest.approx(f.centre_m[0], abs=3e-3)
        zs = [ft.centre_m[2] for ft in b.feet]
        assert v[:, 2].min() < min(zs) and v[:, 2].max() > max(zs)


def test_mjcf_files_deterministic(built, files):
    assert mjcf.mjcf_files(built) == files
    assert set(files) == {mjcf.MJCF_FILE} | {f"{mjcf.MESH_DIR}/{b}.stl"
                                             for b in meshes.BODY_SEGMENTS}
