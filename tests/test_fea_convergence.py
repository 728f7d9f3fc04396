"""Mesh convergence, refinement studies, region selection, linearity in the load and the
unit-load result cache."""

import math

import manifold3d
import numpy as np
import pytest
import trimesh

from pipeline.core.errors import ValidationError
from pipeline.strength import beams, fea, stresscache

pytestmark = pytest.mark.fea

MAT = fea.ElasticMaterial(2e9, 0.3)


@pytest.fixture(scope="module", autouse=True)
def private_cache(tmp_path_factory):
    """One cache for the module: a solution another test made is reused, not solved again."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("PDW_CACHE_DIR", str(tmp_path_factory.mktemp("fea-cache")))
        yield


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


def test_cache_key_sees_direction_and_geometry_not_magnitude():
    v, f = fea.surface_mm(beam())
    opts = fea.MeshOptions(40.0)
    k = stresscache.key_for(v, f, MAT, CANTILEVER.unit(), opts)
    heavier = fea.LoadCase(CANTILEVER.fixed, CANTILEVER.loaded, (0.0, -11.0, 0.0))
    assert heavier.unit() == CANTILEVER.unit()
    assert stresscache.key_for(v, f, MAT, heavier.unit(), opts) == k
    sideways = fea.LoadCase(CANTILEVER.fixed, CANTILEVER.loaded, (0.0, -10.0, 1.0))
    assert stresscache.key_for(v, f, MAT, sideways.unit(), opts) != k
    other_clamp = fea.LoadCase(fea.PlaneSelector.parse("y=min"), CANTILEVER.loaded,
                               CANTILEVER.force_n)
    assert stresscache.key_for(v, f, MAT, other_clamp.unit(), opts) != k
    assert stresscache.key_for(v * 1.001, f, MAT, CANTILEVER.unit(), opts) != k
    assert stresscache.key_for(v, f, MAT, CANTILEVER.unit(), fea.MeshOptions(20.0)) != k
    assert stresscache.key_for(v, f, fea.ElasticMaterial(2e9, 0.35), CANTILEVER.unit(),
                               opts) != k


def test_solution_at_a_load_is_the_unit_solution_times_the_load():
    """Linear elasticity: every result at F = 10 N equals the 1 N solution × 10 (round-off)."""
    opts = fea.MeshOptions(40.0)
    at_f = fea.analyse(beam(), MAT, CANTILEVER, opts)
    unit = fea.analyse(beam(), MAT, CANTILEVER.unit(), opts)
    assert CANTILEVER.magnitude_n == 10.0
    scaled = unit.scaled(CANTILEVER.magnitude_n)
    for k in fea.SUMMARY_KEYS:
        expected = getattr(at_f, k)
        if k in fea.LOAD_LINEAR_KEYS:
            assert getattr(unit, k) == pytest.approx(expected / 10.0, rel=1e-9), k
            assert getattr(scaled, k) == pytest.approx(expected, rel=1e-12, abs=0), k
        else:
            assert getattr(scaled, k) == expected, k
    # the robust peak (99th percentile) is that of the scaled field
    assert scaled.p99_vertex_von_mises_pa == pytest.approx(
        np.percentile(at_f.fields.von_mises_vertex_max_pa, 99), rel=1e-12)
    for name in ("von_mises_mean_pa", "von_mises_vertex_max_pa", "stress_mean_pa",
                 "displacement_m"):
        a, b = getattr(at_f.fields, name), getattr(scaled.fields, name)
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-12 * np.abs(a).max(), err_msg=name)
    np.testing.assert_array_equal(scaled.fields.centroids_m, at_f.fields.centroids_m)
    with pytest.raises(ValidationError, match="load scale"):
        unit.scaled(-1.0)


def test_cached_analysis_and_refinement_scale_with_the_load(monkeypatch):
    opts = fea.MeshOptions(40.0)
    direct = fea.analyse(beam(), MAT, CANTILEVER, opts)
    cached = fea.analyse_cached(beam(), MAT, CANTILEVER, opts)   # solves at 1 N, scales
    for k in fea.SUMMARY_KEYS:
        assert getattr(cached, k) == pytest.approx(getattr(direct, k), rel=1e-12), k
    light = fea.refine(beam(), MAT, CANTILEVER, opts, measure=fea.Measure.P99_VERTEX_VON_MISES,
                       tolerance=0.05, levels=2)

    def no_solve(*args, **kwargs):
        raise AssertionError("another magnitude must reuse the unit-load solutions")

    monkeypatch.setattr(fea, "solve_mesh", no_solve)
    heavy_case = fea.LoadCase(CANTILEVER.fixed, CANTILEVER.loaded, (0.0, -250.0, 0.0))
    heavy = fea.refine(beam(), MAT, heavy_case, opts, measure=fea.Measure.P99_VERTEX_VON_MISES,
                       tolerance=0.05, levels=2)
    for a, b in zip(light.results, heavy.results):
        assert b.p99_vertex_von_mises_pa == pytest.approx(25 * a.p99_vertex_von_mises_pa,
                                                          rel=1e-12)
        assert b.max_displacement_m == pytest.approx(25 * a.max_displacement_m, rel=1e-12)
        assert b.n_elements == a.n_elements
    # the refinement check is a ratio: the same verdict at any load
    assert heavy.relative_change == pytest.approx(light.relative_change, rel=1e-9)
    assert heavy.converged == light.converged


@pytest.mark.slow
def test_bore_region_selection_and_load():
    # 40 × 20 × 5 mm plate, Ø6 through-hole at x = 30 mm: fixed at x = 0, pulled by the bore.
    plate = manifold3d.Manifold.cube((40.0, 20.0, 5.0))
    hole = manifold3d.Manifold.cylinder(20.0, 3.0, 3.0, 64).translate((30.0, 10.0, -5.0))
    solid = plate - hole
    bore = fea.CylinderSelector((30.0, 10.0, 2.5), (0.0, 0.0, 1.0), 3.0, 2.5, tolerance_mm=0.05)
    case = fea.LoadCase(fea.PlaneSelector.parse("x=min"), bore, (50.0, 0.0, 0.0))
    # the surface triangles kept as the boundary (-Y): the identities below hold on any mesh,
    # and without it the 64-gon bore refines the mesh 30-fold
    r = fea.analyse(solid, MAT, case, fea.MeshOptions(4.0, preserve_surface=True))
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
