"""Mesh convergence, refinement studies, region selection and the result cache (issue 5)."""

import math

import manifold3d
import numpy as np
import pytest
import trimesh

from pipeline.strength import beams, fea, stresscache

pytestmark = pytest.mark.fea

MAT = fea.ElasticMaterial(2e9, 0.3)


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("PDW_CACHE_DIR", str(tmp_path / "cache"))


def beam():
    box = trimesh.creation.box(extents=(100.0, 10.0, 10.0))
    box.apply_translation((50.0, 0, 0))
    return box


CANTILEVER = fea.LoadCase(fea.PlaneSelector.parse("x=min"), fea.PlaneSelector.parse("x=max"),
                          (0.0, -10.0, 0.0))


@pytest.mark.slow
def test_deflection_converges_with_refinement():
    # maxvolume ÷ 4 per level (h ÷ 4^(1/3) = 1.59); reference = a finer mesh.
    vols = [80.0, 20.0, 5.0]
    u = [fea.analyse(beam(), MAT, CANTILEVER, fea.MeshOptions(v)).load_displacement_m for v in vols]
    ref = fea.analyse(beam(), MAT, CANTILEVER, fea.MeshOptions(2.0)).load_displacement_m
    # conforming displacement FEM is too stiff: the compliance grows towards the limit
    assert u[0] < u[1] < u[2] < ref
    err = [abs(ref - x) for x in u]
    assert err[0] > err[1] > err[2]
    h_ratio = 4.0 ** (1 / 3)
    rate = math.log(err[0] / err[1]) / math.log(h_ratio)
    assert rate > 1.5, f"observed rate {rate:.2f}"  # P2: ~3 for the displacement
    # the limit is Euler–Bernoulli plus a little shear compliance (Timoshenko: +0.8 %)
    eb = beams.cantilever_tip_deflection_m(0.1, 10.0, 2e9, 1e-8 / 12)
    assert eb < ref < 1.01 * eb


def test_refinement_study_flags():
    ok = fea.refine(beam(), MAT, CANTILEVER, fea.MeshOptions(40.0),
                    measure=fea.Measure.LOAD_DISPLACEMENT, tolerance=0.01, levels=3)
    assert len(ok.results) == 3
    assert [r.max_volume_mm3 for r in ok.results] == [40.0, 20.0, 10.0]
    assert ok.results[0].n_elements < ok.results[1].n_elements < ok.results[2].n_elements
    assert ok.converged and ok.relative_change < 0.01
    # the clamp edge is a stress singularity: the quadrature-point peak keeps growing
    bad = fea.refine(beam(), MAT, CANTILEVER, fea.MeshOptions(40.0),
                     measure=fea.Measure.MAX_VON_MISES, tolerance=0.005, levels=3)
    assert not bad.converged and bad.relative_change > 0.005
    # the second study reused the cached solutions (no per-element fields)
    assert all(r.fields is None for r in bad.results)
    assert [r.summary() for r in bad.results] == [r.summary() for r in ok.results]


def test_cache_key_changes_with_load_and_geometry():
    v, f = fea.surface_mm(beam())
    opts = fea.MeshOptions(40.0)
    k = stresscache.key_for(v, f, MAT, CANTILEVER, opts)
    other = fea.LoadCase(CANTILEVER.fixed, CANTILEVER.loaded, (0.0, -11.0, 0.0))
    assert stresscache.key_for(v, f, MAT, other, opts) != k
    assert stresscache.key_for(v * 1.001, f, MAT, CANTILEVER, opts) != k
    assert stresscache.key_for(v, f, MAT, CANTILEVER, fea.MeshOptions(20.0)) != k
    assert stresscache.key_for(v, f, MAT, CANTILEVER, opts) == k


@pytest.mark.slow
def test_bore_region_selection_and_load():
    # 40 × 20 × 5 mm plate, Ø6 through-hole at x = 30 mm: fixed at x = 0, pulled by the bore.
    plate = manifold3d.Manifold.cube((40.0, 20.0, 5.0))
    hole = manifold3d.Manifold.cylinder(20.0, 3.0, 3.0, 64).translate((30.0, 10.0, -5.0))
    solid = plate - hole
    bore = fea.CylinderSelector((30.0, 10.0, 2.5), (0.0, 0.0, 1.0), 3.0, 2.5, tolerance_mm=0.05)
    case = fea.LoadCase(fea.PlaneSelector.parse("x=min"), bore, (50.0, 0.0, 0.0))
    r = fea.analyse(solid, MAT, case, fea.MeshOptions(4.0))
    # bore wall of a 64-gon inscribed in r = 3: 64 · 2 r sin(π/64) · 5 mm = 94.17 mm²
    assert r.loaded_area_m2 == pytest.approx(64 * 6.0 * math.sin(math.pi / 64) * 5.0 * 1e-6, rel=1e-6)
    assert r.fixed_area_m2 == pytest.approx(20.0 * 5.0 * 1e-6, rel=1e-9)
    # virtual work with v = x·e_x (zero on the clamp at x = 0, linear so in the P2 space):
    # ∫ σ_xx dV = ∫_bore x t_x dA = F · x̄_bore = 50 N · 0.030 m, exactly for the discrete field
    integral = np.sum(r.fields.stress_mean_pa[:, 0, 0] * r.fields.volumes_m3)
    assert integral == pytest.approx(50.0 * 0.030, rel=1e-6)
    # the net section beside the hole: mean σ = F / ((20 − 6) · 5 mm²) = 0.714 MPa; the peak
    # at the hole is above it
    assert r.max_von_mises_pa > 0.714e6
    sf = fea.selector_for_region(type("R", (), dict(
        name="b", kind=type("K", (), {"value": "bore"})(), centre_mm=(30.0, 10.0, 2.5),
        axis=(0.0, 0.0, 1.0), radius_mm=3.0, extent_mm=5.0))(), tolerance_mm=0.05)
    assert sf == bore
