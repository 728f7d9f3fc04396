"""MJCF export (pipeline/sim3d/mjcf.py): inertias from the pipeline, belt coupling, determinism."""

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from pipeline.sim3d import mjcf
from pipeline.design.bom import SegmentName
from pipeline.design.build import compute
from pipeline.design.massprops import MassProps, total

pytestmark = pytest.mark.mujoco

BOM = Path(__file__).resolve().parents[1] / "bom"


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


def test_export_deterministic(built, tmp_path):
    a = mjcf.mjcf_xml(mjcf.design_spec(built))
    b = mjcf.mjcf_xml(mjcf.design_spec(compute(BOM, progress=False)))
    assert a.encode() == b.encode()
    mjcf.export(built, tmp_path / "1")
    mjcf.export(built, tmp_path / "2")
    assert (tmp_path / "1" / "walker.xml").read_bytes() == (tmp_path / "2" / "walker.xml").read_bytes()
    mujoco.MjModel.from_xml_path(str(tmp_path / "1" / "walker.xml"))


def test_knee_stop_values_stored(built, model):
    ks = built.bom.knee_stop
    k, d, stop = model.numeric("knee_stop_inner_knee").data
    assert (k, d) == (ks.stiffness_nm_per_rad, ks.damping_nms_per_rad)
    assert stop == pytest.approx(math.radians(1.0))
    k2, d2, _ = model.numeric("knee_stop_outer_knee_left").data
    assert (k2 * 2, d2 * 2) == (k, d)
