"""Mass properties against closed forms (the manifold → trimesh path the printed parts use)."""

import math

import manifold3d as m3d
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pipeline.core.units import MM
from pipeline.design.bom import PrintSettings
from pipeline.design.massprops import (MassProps, box, cylinder, fdm_props, point_mass,
                                       solid_props, total, tube)

RHO = 1270.0  # kg/m^3 (PETG-like)


def regular_prism_closed_form(n: int, r_m: float, length_m: float, rho: float):
    """Regular n-gon prism (circumradius r), axis z, centred: (mass, Ixx, Izz) about the CoM.

    The n-gon is n triangles (0, a, b), |a| = |b| = r, angle θ = 2π/n between them; the polar
    moment of each about the apex is A_t (|a|² + |b|² + a·b) / 6, so
    J = n r⁴ sin θ (2 + cos θ) / 12, and a regular polygon's in-plane inertia is isotropic.
    """
    th = 2 * math.pi / n
    area = n * r_m * r_m * math.sin(th) / 2
    polar = n * r_m ** 4 * math.sin(th) * (2 + math.cos(th)) / 12
    mass = rho * area * length_m
    return mass, rho * length_m * polar / 2 + mass * length_m ** 2 / 12, rho * length_m * polar


def test_box_matches_closed_form():
    a, b, c = 40.0, 25.0, 12.0  # mm
    got = solid_props(m3d.Manifold.cube((a, b, c)).translate((5.0, -3.0, 2.0)), RHO)
    mass = RHO * a * b * c * MM ** 3
    want = box(mass, (a * MM, b * MM, c * MM))
    assert got.mass_kg == pytest.approx(mass, rel=1e-9)
    np.testing.assert_allclose(got.com_m, [(5 + a / 2) * MM, (b / 2 - 3) * MM, (2 + c / 2) * MM],
                               rtol=1e-9)
    np.testing.assert_allclose(got.inertia_com_kg_m2, want.inertia_com_kg_m2, rtol=1e-6,
                               atol=1e-6 * want.inertia_com_kg_m2.max())


@pytest.mark.parametrize("n", [16, 96, 512])
def test_polygonal_cylinder_matches_polygon_closed_form(n):
    r, h = 10.0, 30.0
    got = solid_props(m3d.Manifold.cylinder(h, r, r, n, True), RHO)
    mass, ixx, izz = regular_prism_closed_form(n, r * MM, h * MM, RHO)
    assert got.mass_kg == pytest.approx(mass, rel=1e-6)
    np.testing.assert_allclose(got.com_m, 0.0, atol=1e-12)
    np.testing.assert_allclose(np.diag(got.inertia_com_kg_m2), [ixx, ixx, izz], rtol=1e-6)


def test_fine_cylinder_matches_true_cylinder_within_tessellation_error():
    # A 512-gon's area is short of the circle's by 1 - sin(2π/n) n / (2π) ≈ (2π²/3)/n² = 2.5e-5;
    # its polar moment by ≈ 4π²/(3 n²) = 5.0e-5. Allow 1.2x the larger.
    n, r, h = 512, 10.0, 30.0
    got = solid_props(m3d.Manifold.cylinder(h, r, r, n, True), RHO)
    mass = RHO * math.pi * (r * MM) ** 2 * h * MM
    want = cylinder(mass, 2 * r * MM, h * MM)
    tol = 1.2 * 4 * math.pi ** 2 / (3 * n * n)
    assert got.mass_kg == pytest.approx(mass, rel=tol)
    np.testing.assert_allclose(np.diag(got.inertia_com_kg_m2), np.diag(want.inertia_com_kg_m2),
                               rtol=tol)
    # and it is *not* exact: the test would notice a change to a true circle
    assert abs(got.mass_kg / mass - 1) > 1e-6


def test_tube_matches_polygon_closed_form():
    n, ro, ri, h = 256, 12.0, 7.0, 20.0
    solid = m3d.Manifold.cylinder(h, ro, ro, n, True) - m3d.Manifold.cylinder(h + 2, ri, ri, n, True)
    got = solid_props(solid, RHO)
    mo, ixo, izo = regular_prism_closed_form(n, ro * MM, h * MM, RHO)
    mi, ixi, izi = regular_prism_closed_form(n, ri * MM, h * MM, RHO)
    assert got.mass_kg == pytest.approx(mo - mi, rel=1e-6)
    np.testing.assert_allclose(np.diag(got.inertia_com_kg_m2), [ixo - ixi, ixo - ixi, izo - izi],
                               rtol=1e-6)
    # the primitive formula agrees with the true-circle limit within tessellation error
    prim = tube(got.mass_kg, 2 * ro * MM, 2 * ri * MM, h * MM)
    np.testing.assert_allclose(np.diag(got.inertia_com_kg_m2), np.diag(prim.inertia_com_kg_m2),
                               rtol=2e-4)


def test_parallel_axis_two_points():
    m1, m2, d = 2.0, 3.0, 0.5
    a = point_mass(m1).transformed(np.eye(3), [0, 0, 0])
    b = point_mass(m2).transformed(np.eye(3), [d, 0, 0])
    s = a + b
    assert s.mass_kg == 5.0
    np.testing.assert_allclose(s.com_m, [m2 * d / 5, 0, 0])
    red = m1 * m2 / (m1 + m2) * d * d  # reduced-mass formula
    np.testing.assert_allclose(np.diag(s.inertia_com_kg_m2), [0, red, red], atol=1e-15)
    np.testing.assert_allclose(s.about([0, 0, 0])[2, 2], m2 * d * d)


def test_two_half_boxes_compose_to_the_box():
    mass, (a, b, c) = 4.0, (0.3, 0.2, 0.1)
    half = box(mass / 2, (a / 2, b, c))
    whole = half.transformed(np.eye(3), [-a / 4, 0, 0]) + half.transformed(np.eye(3), [a / 4, 0, 0])
    assert whole.isclose(box(mass, (a, b, c)), rtol=1e-12)
    assert sum([half, half]).mass_kg == mass  # sum() works (0 + MassProps)


def test_subtraction_hollow_box():
    outer, inner = box(8.0, (0.2, 0.2, 0.2)), box(1.0, (0.1, 0.1, 0.1))
    hollow = outer - inner
    assert hollow.mass_kg == pytest.approx(7.0)
    want = 8.0 * (0.04 + 0.04) / 12 - 1.0 * (0.01 + 0.01) / 12
    np.testing.assert_allclose(np.diag(hollow.inertia_com_kg_m2), want, rtol=1e-12)
    with pytest.raises(ValueError):
        inner - outer


@pytest.mark.parametrize("seed", range(5))
def test_rotation_invariance_and_against_rotated_mesh(seed):
    rot = Rotation.random(random_state=seed).as_matrix()
    t = np.random.default_rng(seed).normal(size=3) * 0.05
    body = (m3d.Manifold.cube((30.0, 20.0, 8.0), True)
            + m3d.Manifold.cylinder(25.0, 4.0, 4.0, 64).translate((10.0, 0.0, 0.0)))
    mp = solid_props(body, RHO)
    moved = mp.transformed(rot, t)
    np.testing.assert_allclose(moved.principal()[0], mp.principal()[0], rtol=1e-10)
    assert moved.mass_kg == pytest.approx(mp.mass_kg, rel=1e-12)
    # independent: rotate the mesh itself (mm), compute again
    affine = np.hstack([rot, (t / MM)[:, None]])
    direct = solid_props(body.transform(affine), RHO)
    assert direct.isclose(moved, rtol=1e-7, atol=1e-13)


def test_mirror_z_flips_products():
    body = solid_props(m3d.Manifold.cube((10.0, 20.0, 30.0)).translate((1.0, 2.0, 3.0)), RHO)
    rot = Rotation.from_euler("xyz", [0.3, 0.2, 0.1]).as_matrix()
    tilted = body.transformed(rot, [0, 0, 0])
    mirrored = tilted.transformed(np.diag([1.0, 1.0, -1.0]), [0, 0, 0])
    np.testing.assert_allclose(mirrored.com_m[2], -tilted.com_m[2])
    i, j = tilted.inertia_com_kg_m2, mirrored.inertia_com_kg_m2
    np.testing.assert_allclose([j[0, 2], j[1, 2], j[0, 1]], [-i[0, 2], -i[1, 2], i[0, 1]])
    with pytest.raises(ValueError):
        body.transformed(np.diag([2.0, 1.0, 1.0]), [0, 0, 0])


def test_frames_must_match():
    with pytest.raises(ValueError):
        point_mass(1.0, "a") + point_mass(1.0, "b")
    assert total([], "x").mass_kg == 0.0


# -- FDM --------------------------------------------------------------------------------
SETTINGS = PrintSettings(perimeters=2, line_width_m=0.45e-3, layer_height_m=0.2e-3,
                         top_layers=4, bottom_layers=3, infill_fraction=0.2)


def test_fdm_box_matches_closed_form():
    a, b, c = 40.0, 30.0, 10.0
    r = fdm_props(m3d.Manifold.cube((a, b, c)), RHO, SETTINGS)
    tw, h = 0.9, 0.2
    inner = ((a - 2 * tw) * MM, (b - 2 * tw) * MM, (c - 7 * h) * MM)  # 3 bottom + 4 top layers
    solid = box(RHO * a * b * c * MM ** 3, (a * MM, b * MM, c * MM)).transformed(
        np.eye(3), [a / 2 * MM, b / 2 * MM, c / 2 * MM])
    missing = box(RHO * 0.8 * math.prod(inner), inner).transformed(
        np.eye(3), [a / 2 * MM, b / 2 * MM, (3 * h + (c - 7 * h) / 2) * MM])
    want = solid - missing
    assert r.infill_volume_m3 == pytest.approx(math.prod(inner), rel=1e-9)
    assert r.props.isclose(want, rtol=1e-7, atol=1e-14)
    assert r.layers == 50


def test_fdm_mass_between_shell_and_solid_and_full_infill_is_solid():
    part = (m3d.Manifold.cylinder(20.0, 15.0, 15.0, 96)
            - m3d.Manifold.cylinder(50.0, 3.0, 3.0, 48).translate((0.0, 0.0, -5.0))
            + m3d.Manifold.cube((40.0, 8.0, 6.0)).translate((-5.0, -4.0, 0.0)))
    r = fdm_props(part, RHO, SETTINGS)
    assert r.shell is not None
    assert r.shell.mass_kg < r.props.mass_kg < r.solid.mass_kg
    # the infill share is exactly what is missing from the solid
    assert r.solid.mass_kg - r.props.mass_kg == pytest.approx(0.8 * RHO * r.infill_volume_m3,
                                                              rel=1e-9)
    full = fdm_props(part, RHO, PrintSettings(2, 0.45e-3, 0.2e-3, 4, 3, 1.0))
    assert full.props.isclose(r.solid, rtol=1e-12)
    empty = fdm_props(part, RHO, PrintSettings(2, 0.45e-3, 0.2e-3, 4, 3, 0.0))
    assert empty.props.isclose(r.shell, rtol=1e-9, atol=1e-15)


def test_fdm_thin_part_is_solid():
    # 1.2 mm wall ring: thinner than two walls, nothing is infill
    ring = m3d.Manifold.cylinder(5.0, 4.0, 4.0, 64) - m3d.Manifold.cylinder(12.0, 2.8, 2.8, 64).translate((0, 0, -1))
    r = fdm_props(ring, RHO, SETTINGS)
    assert r.infill_volume_m3 == 0.0
    assert r.props.isclose(r.solid)


def test_fdm_calibration_scales_density():
    part = m3d.Manifold.cube((20.0, 20.0, 20.0))
    r = fdm_props(part, RHO, SETTINGS)
    cal = fdm_props(part, RHO, SETTINGS, weighed_mass_kg=1.1 * r.props.mass_kg)
    assert cal.correction == pytest.approx(1.1)
    assert cal.props.mass_kg == pytest.approx(1.1 * r.props.mass_kg)
    np.testing.assert_allclose(cal.props.com_m, r.props.com_m)
    np.testing.assert_allclose(cal.props.inertia_com_kg_m2, 1.1 * r.props.inertia_com_kg_m2)
    with pytest.raises(ValueError):
        fdm_props(part, RHO, SETTINGS, weighed_mass_kg=-1.0)


def test_bad_settings_rejected():
    with pytest.raises(ValueError):
        PrintSettings(2, 0.45e-3, 0.2e-3, 4, 3, 1.5)
    with pytest.raises(ValueError):
        MassProps(-1.0, np.zeros(3), np.zeros((3, 3)))
    with pytest.raises(ValueError):
        MassProps(1.0, np.zeros(2), np.zeros((3, 3)))
