"""FEA against closed forms: bar in tension, Euler–Bernoulli cantilever."""

import numpy as np
import pytest
import trimesh

from pipeline.strength import beams, fea

pytestmark = pytest.mark.fea

E_PA, NU = 2.0e9, 0.3  # PETG-like
MAT = fea.ElasticMaterial(E_PA, NU, "test")
L_MM, H_MM = 100.0, 10.0


def bar():
    """100 × 10 × 10 mm box along x, x ∈ [0, 100] mm, centred on y, z."""
    box = trimesh.creation.box(extents=(L_MM, H_MM, H_MM))
    box.apply_translation((L_MM / 2, 0, 0))
    return box


def plane(text):
    return fea.PlaneSelector.parse(text)


def test_bar_axial_load_uniform_stress():
    # 100 N on a 10 × 10 mm section: σ = F/A = 1.000 MPa away from the clamped end.
    case = fea.LoadCase(plane("x=min"), plane("x=max"), (100.0, 0.0, 0.0))
    r = fea.analyse(bar(), MAT, case, fea.MeshOptions(20.0))
    assert r.loaded_area_m2 == pytest.approx(1e-4, rel=1e-9)
    assert r.volume_m3 == pytest.approx(1e-5, rel=1e-9)
    x = r.fields.centroids_m[:, 0]
    mid = (x > 0.03) & (x < 0.07)
    vm = r.fields.von_mises_mean_pa[mid]
    assert mid.sum() > 50
    assert np.percentile(vm, 99) == pytest.approx(1.0e6, rel=0.01)
    assert vm.min() == pytest.approx(1.0e6, rel=0.01)
    # the whole-part robust peak includes the clamp's Poisson constraint, but stays near F/A
    assert r.p99_von_mises_pa == pytest.approx(1.0e6, rel=0.05)
    # elongation F L / (E A) = 100 · 0.1 / (2e9 · 1e-4) = 0.05 mm (clamp: slightly stiffer)
    assert r.load_displacement_m == pytest.approx(5e-5, rel=0.02)


def test_cantilever_end_load_matches_euler_bernoulli():
    p_n = 10.0
    case = fea.LoadCase(plane("x=min"), plane("x=max"), (0.0, -p_n, 0.0))
    r = fea.analyse(bar(), MAT, case, fea.MeshOptions(10.0))
    i_m4 = (H_MM * 1e-3) ** 4 / 12
    delta = beams.cantilever_tip_deflection_m(L_MM * 1e-3, p_n, E_PA, i_m4)  # 2.000 mm
    assert r.max_displacement_m == pytest.approx(delta, rel=0.05)
    assert r.load_displacement_m == pytest.approx(delta, rel=0.05)
    # root stress M c / I = P L c / I = 6.000 MPa. A load along −y puts the top (y > 0) in
    # tension: σ_xx = P (L − x) y / I. Fit it on elements
    # between 1.5 and 6 depths from the clamp (St-Venant) and extrapolate to the root.
    root = p_n * L_MM * 1e-3 * (H_MM / 2 * 1e-3) / i_m4
    c = r.fields.centroids_m
    sel = (c[:, 0] > 0.015) & (c[:, 0] < 0.06)
    sxx = r.fields.stress_mean_pa[sel, 0, 0]
    slope = np.polyfit(c[sel, 1], sxx / (L_MM * 1e-3 - c[sel, 0]), 1)[0]  # = P / I
    assert slope * L_MM * 1e-3 * H_MM / 2 * 1e-3 == pytest.approx(root, rel=0.05)
    # the vertex-based robust peak sees the root fibre stress
    assert r.p99_vertex_von_mises_pa == pytest.approx(root, rel=0.05)


def test_load_case_rotated_to_z():
    # same cantilever loaded along +z: same deflection by symmetry of the square section
    case = fea.LoadCase(plane("x=min"), plane("x=max"), (0.0, 0.0, 10.0))
    r = fea.analyse(bar(), MAT, case, fea.MeshOptions(20.0))
    delta = beams.cantilever_tip_deflection_m(0.1, 10.0, E_PA, 1e-8 / 12)
    assert r.max_displacement_m == pytest.approx(delta, rel=0.05)
    assert r.fields.displacement_m[:, 2].max() > 0.95 * delta
