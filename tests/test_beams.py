"""Beam-theory shaft formulas against hand-worked numbers."""

import math

import pytest

from pipeline.strength import beams
from pipeline.core.errors import PdwError, ValidationError


def test_axial_110n_on_6mm_shaft_is_3_89_mpa():
    # 110 N axial on a Ø6 shaft: F / A ≈ 3.9 MPa. A = π·3² = 28.274 mm².
    s = beams.axial_stress_pa(110.0, beams.solid_shaft(6e-3))
    assert s / 1e6 == pytest.approx(110.0 / 28.2743, rel=1e-4)
    assert round(s / 1e6, 2) == 3.89


def test_simply_supported_centre_load_mc_over_i():
    # Ø6 shaft, span 40 mm, 110 N at mid-span.
    # M = P L / 4 = 110 · 0.040 / 4 = 1.1 N·m; I = π 6⁴/64 = 63.617 mm⁴; c = 3 mm
    # σ = 1.1 · 3e-3 / 63.617e-12 = 51.87 MPa.
    sec = beams.solid_shaft(6e-3)
    assert sec.second_moment_m4 == pytest.approx(63.617e-12, rel=1e-4)
    loads = beams.simply_supported_point_load(0.040, 110.0, 0.020)
    assert loads.max_moment_nm == pytest.approx(1.1)
    assert loads.max_shear_n == pytest.approx(55.0)
    assert beams.bending_stress_pa(loads.max_moment_nm, sec) / 1e6 == pytest.approx(51.87, rel=1e-3)
    # τ = 4/3 · 55 / 28.274 mm² = 2.594 MPa; σ_vm = sqrt(51.87² + 3·2.594²) = 52.07 MPa
    r = beams.shaft_stress(sec, 530e6, loads=loads)
    assert r.shear_pa / 1e6 == pytest.approx(2.594, rel=1e-3)
    assert r.von_mises_pa / 1e6 == pytest.approx(52.07, rel=1e-3)
    assert r.safety_factor == pytest.approx(530 / 52.07, rel=1e-3)


def test_off_centre_point_load():
    # a = 10, b = 30 mm, L = 40 mm, P = 100 N: M = 100·0.01·0.03/0.04 = 0.75 N·m, V = 75 N.
    loads = beams.simply_supported_point_load(0.040, 100.0, 0.010)
    assert loads.max_moment_nm == pytest.approx(0.75)
    assert loads.max_shear_n == pytest.approx(75.0)


def test_cantilever_hip_shaft_order_of_table_4_1():
    # Ø6 cantilever, 110 N at 34 mm: M = 3.74 N·m, σ = M / (π d³/32) = 3.74 / 21.206e-9 = 176.4 MPa
    # (Table 4-1 hip shaft, outer leg flying: 178.1 MPa).
    sec = beams.solid_shaft(6e-3)
    assert sec.section_modulus_m3 == pytest.approx(math.pi * 6e-3 ** 3 / 32)
    loads = beams.cantilever_end_load(0.034, 110.0)
    assert beams.bending_stress_pa(loads.max_moment_nm, sec) / 1e6 == pytest.approx(176.4, rel=1e-3)


def test_combined_axial_and_bending():
    sec = beams.solid_shaft(6e-3)
    loads = beams.cantilever_end_load(0.010, 20.0)  # M = 0.2 N·m → 9.431 MPa
    r = beams.shaft_stress(sec, 530e6, axial_n=-110.0, loads=loads)
    assert r.axial_pa / 1e6 == pytest.approx(3.8905, rel=1e-4)
    assert r.bending_pa / 1e6 == pytest.approx(0.2 / (math.pi * 6e-3 ** 3 / 32) / 1e6, rel=1e-9)
    tau = 4 / 3 * 20 / sec.area_m2
    assert r.von_mises_pa == pytest.approx(math.sqrt((r.axial_pa + r.bending_pa) ** 2 + 3 * tau ** 2))


def test_tube_section_and_shear_limits():
    # carbon tube 12.7 / 10: I = π (12.7⁴ − 10⁴) / 64 = 786.3 mm⁴
    t = beams.tube(12.7e-3, 10e-3)
    assert t.second_moment_m4 == pytest.approx(math.pi * (12.7 ** 4 - 10 ** 4) / 64 * 1e-12)
    assert beams.solid_shaft(6e-3).shear_factor == pytest.approx(4 / 3)
    thin = beams.tube(10.0e-3, 9.98e-3)
    assert beams.shear_stress_pa(10.0, thin) == pytest.approx(
        beams.thin_tube_shear_stress_pa(10.0, thin), rel=1e-3)


def test_stresses_scale_with_the_load():
    sec = beams.solid_shaft(6e-3)
    unit = beams.shaft_stress(sec, 530e6, axial_n=-0.5, loads=beams.cantilever_end_load(0.01, 1.0))
    direct = beams.shaft_stress(sec, 530e6, axial_n=-55.0,
                                loads=beams.cantilever_end_load(0.01, 110.0))
    scaled = unit.scaled(110.0)
    for k in ("axial_pa", "bending_pa", "shear_pa", "von_mises_pa", "safety_factor"):
        assert getattr(scaled, k) == pytest.approx(getattr(direct, k), rel=1e-12), k
    assert scaled.safety_factor == pytest.approx(530e6 / (110.0 * unit.von_mises_pa), rel=1e-12)
    m = beams.cantilever_end_load(0.01, 1.0).scaled(110.0)
    assert (m.max_moment_nm, m.max_shear_n) == pytest.approx((1.1, 110.0), rel=1e-12)


def test_deflections():
    # 100 × 10 × 10 mm, E = 2 GPa, 10 N: δ = 10 · 0.1³ / (3 · 2e9 · 8.333e-10) = 2.000 mm
    i = 0.01 ** 4 / 12
    assert beams.cantilever_tip_deflection_m(0.1, 10.0, 2e9, i) == pytest.approx(2.0e-3)
    assert beams.simply_supported_centre_deflection_m(0.1, 10.0, 2e9, i) == pytest.approx(2.0e-3 / 16)


@pytest.mark.parametrize("call", [
    lambda: beams.solid_shaft(-6e-3),
    lambda: beams.tube(6e-3, 6e-3),
    lambda: beams.simply_supported_point_load(0.04, 110.0, 0.05),
    lambda: beams.cantilever_end_load(0.0, 110.0),
    lambda: beams.shaft_stress(beams.solid_shaft(6e-3), 0.0),
    lambda: beams.cantilever_end_load(0.034, 110.0).scaled(-1.0),
])
def test_bad_input_is_a_validation_error(call):
    with pytest.raises(ValidationError) as e:
        call()
    assert isinstance(e.value, PdwError)
    assert "not allowed" in str(e.value) or "must" in str(e.value)
