"""Tests of the printed-part generators (parts/): validity, closed-form volumes, fits, errors."""

import dataclasses
import math
from enum import Enum

import manifold3d as m3d
import numpy as np
import pytest

import parts.registry as reg
from parts import foot, imu_counterweight, knee_joint_thigh, knee_stop, sole, spacer
from parts.mesh import to_trimesh
from parts.registry import GENERATORS, Generator, build_part, part_regions
from parts.regions import Fit, RegionKind
from pipeline.core.errors import GeometryError


def _variants(gen: Generator):
    """Default params plus one per value of each Enum field."""
    p0 = gen.params_type()
    out = [p0]
    for f in dataclasses.fields(p0):
        v = getattr(p0, f.name)
        if isinstance(v, Enum):
            out += [dataclasses.replace(p0, **{f.name: e}) for e in type(v) if e is not v]
    return out


ALL = [(name, p) for name, g in GENERATORS.items() for p in _variants(g)]
IDS = [f"{n}-{'-'.join(str(getattr(p, f.name).value) for f in dataclasses.fields(p) if isinstance(getattr(p, f.name), Enum)) or 'default'}" for n, p in ALL]


def test_registry_has_every_family():
    assert set(GENERATORS) == {"foot", "knee_joint_thigh", "knee_joint_shank", "hip_joint_thigh",
                               "clamp", "idler_base", "imu_base", "imu_counterweight", "spacer",
                               "sole", "clamping_ring", "knee_stop"}
    for g in GENERATORS.values():
        p = g.params_type()
        assert dataclasses.is_dataclass(p)
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(p, dataclasses.fields(p)[0].name, 1)
        for f in dataclasses.fields(p):
            v = getattr(p, f.name)
            assert isinstance(v, (float, int, bool, Enum)), (g.name, f.name)
            if isinstance(v, Enum):
                assert isinstance(v.value, str)


@pytest.mark.parametrize("name,params", ALL, ids=IDS)
def test_builds_valid_single_watertight_solid(name, params):
    m = build_part(name, params)
    assert m.status() == m3d.Error.NoError
    assert len(m.decompose()) == 1
    assert m.volume() > 0
    tm = to_trimesh(m)
    assert tm.is_watertight and tm.is_winding_consistent
    assert tm.volume == pytest.approx(m.volume(), rel=1e-9)
    assert tm.edges_unique_length.min() > 1e-4  # no slivers from coincident cut faces
    lo = m.bounding_box()
    assert lo[2] == pytest.approx(0.0, abs=1e-9)  # lies on the bed z = 0


def _probe(region, diameter, shrink=0.02):
    """Cylinder of ``diameter`` along the region axis, covering (1 - shrink) of its extent."""
    L = region.extent_mm * (1 - shrink)
    c = m3d.Manifold.cylinder(L, 0.5 * diameter, 0.5 * diameter, 128).translate((0, 0, -0.5 * L))
    a = region.axis_array()
    z = np.array([0.0, 0.0, 1.0])
    v, cth = np.cross(z, a), float(np.dot(z, a))
    if np.linalg.norm(v) < 1e-12:
        R = np.eye(3) if cth > 0 else np.diag([1.0, -1.0, -1.0])
    else:
        k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
        R = np.eye(3) + k + k @ k / (1 + cth)
    M = np.hstack([R, region.centre_array().reshape(3, 1)])
    return c.transform(M)


@pytest.mark.parametrize("name,params", ALL, ids=IDS)
def test_bores_fit_the_bought_parts(name, params):
    m = build_part(name, params)
    regs = part_regions(name, params)
    checked = 0
    for r in regs.values():
        if r.kind not in (RegionKind.BORE, RegionKind.SEAT) or r.mate_diameter_mm is None:
            continue
        if r.radius_mm is None or r.name.startswith(("nut_trap", "imu.nut_trap")):
            continue  # hexagonal pockets: radius is across-flats/2, tested via volume elsewhere
        if r.fit is Fit.CLEARANCE:
            fitting = (m ^ _probe(r, r.mate_diameter_mm)).volume()
            assert fitting < 1e-6, (r.name, fitting)
        else:  # press fit: the bought part overlaps the plastic
            assert r.fit is Fit.PRESS and 2 * r.radius_mm < r.mate_diameter_mm
            assert (m ^ _probe(r, r.mate_diameter_mm)).volume() > 0, r.name
            assert (m ^ _probe(r, 2 * r.radius_mm - 0.1)).volume() < 1e-6, r.name
        over = (m ^ _probe(r, 2 * r.radius_mm + 0.4)).volume()
        assert over > 0, (r.name, "oversized probe does not touch the part: region misplaced")
        checked += 1
    has_mates = any(r.mate_diameter_mm is not None for r in regs.values())
    assert checked >= 1 or not has_mates


def test_region_axes_are_unit_and_names_unique():
    for name, g in GENERATORS.items():
        regs = part_regions(name)
        assert all(k == r.name for k, r in regs.items())
        for r in regs.values():
            n = np.linalg.norm(r.axis_array())
            assert (r.kind is RegionKind.POINT and n == 0) or n == pytest.approx(1.0)


@pytest.mark.parametrize("inner,length", [(4.0, 3.45), (4.0, 21.0), (6.0, 2.0), (6.0, 3.45),
                                          (6.0, 10.0), (6.0, 11.0), (6.0, 21.0), (6.0, 34.0)])
def test_spacer_volume_is_annulus_times_length(inner, length):
    p = spacer.SpacerParams(inner_diameter_mm=inner, length_mm=length,
                            outer_diameter_mm=inner + 4.0, segments=1024)
    v = build_part("spacer", p).volume()
    ri, ro = 0.5 * (inner + p.clearance_mm), 0.5 * (inner + 4.0)
    assert v == pytest.approx(math.pi * (ro ** 2 - ri ** 2) * length, rel=1e-3)


def test_sole_volume_is_annular_sector():
    p = sole.SoleParams(segments=4096)
    R, r, a = p.radius_mm, p.radius_mm - p.thickness_mm, p.arc_half_angle_rad
    assert build_part("sole", p).volume() == pytest.approx(a * (R * R - r * r) * p.width_mm, rel=1e-3)


def test_foot_outline_is_circular_segment_plus_deck():
    p = foot.FootParams(segments=4096)
    rl, a = foot.lip_radius(p), p.arc_half_angle_rad
    segment = 0.5 * rl * rl * (2 * a - math.sin(2 * a))
    deck = 2 * rl * math.sin(a) * p.deck_height_mm
    area = m3d.CrossSection([foot.profile(p)]).area()
    assert area == pytest.approx(segment + deck, rel=1e-4)
    # a slice through a lip (no groove, no pocket, no hub holes at this z) has that area too
    s = build_part("foot", p).slice(0.5 * p.sole_lip_width_mm)
    assert s.area() == pytest.approx(segment + deck, rel=1e-3)


def test_foot_shank_end_and_contact_arc_follow_R_and_eps():
    p = foot.FootParams()
    regs = part_regions("foot", p)
    x, y, _ = regs["foot.shank_end"].centre_mm
    assert math.hypot(x, y) == pytest.approx(120.0)
    assert math.atan2(-x, y) == pytest.approx(0.3662)       # eps behind the lowest point
    assert -x == pytest.approx(43.0, abs=0.1)                # R sin eps ≈ 43 mm
    # the solid reaches the seat radius on the arc but not beyond the lip radius
    bb = build_part("foot", p).bounding_box()
    rl = foot.lip_radius(p)
    assert rl * math.cos(2 * math.pi / p.segments) <= bb[4] <= rl + 1e-9
    assert regs["foot.contact_arc"].radius_mm == 120.0


def test_knee_stop_face_is_rotated_by_hyperextension():
    p = knee_joint_thigh.KneeJointThighParams()
    n = np.array(part_regions("knee_joint_thigh", p)["knee.stop_face"].axis)
    assert math.degrees(math.acos(-n[0])) == pytest.approx(1.0)
    assert n[1] > 0  # the face turns towards the shank's lower end (y > 0) side
    # the face itself: solid just behind the face point, empty just in front
    m = build_part("knee_joint_thigh", p)
    c = np.array(part_regions("knee_joint_thigh", p)["knee.stop_face"].centre_mm)
    inside = m3d.Manifold.cube((0.2, 0.2, 0.2), center=True).translate(tuple(c - 0.3 * n))
    outside = m3d.Manifold.cube((0.2, 0.2, 0.2), center=True).translate(tuple(c + 0.3 * n))
    assert (m ^ inside).volume() == pytest.approx(0.008, rel=1e-6)
    assert (m ^ outside).volume() == 0.0


def test_knee_stop_and_counterweight_closed_forms():
    k = knee_stop.KneeStopParams()
    assert build_part("knee_stop", k).volume() == pytest.approx(k.length_mm * k.width_mm * k.thickness_mm)
    c = imu_counterweight.ImuCounterweightParams(segments=1024)
    hole = math.pi * (0.5 * 2.9) ** 2 * c.thickness_mm
    expect = c.length_mm * c.width_mm * c.thickness_mm - 4 * hole
    assert build_part("imu_counterweight", c).volume() == pytest.approx(expect, rel=1e-4)


@pytest.mark.parametrize("name,change,param", [
    ("spacer", {"length_mm": -1.0}, "length_mm"),
    ("spacer", {"inner_diameter_mm": 10.0}, "inner_diameter_mm"),
    ("spacer", {"outer_diameter_mm": float("nan")}, "outer_diameter_mm"),
    ("sole", {"thickness_mm": 130.0}, "thickness_mm"),
    ("foot", {"eps_rad": 0.6}, "eps_rad"),
    ("foot", {"imu_pocket_height_mm": 40.0}, "imu_pocket_height_mm"),
    ("foot", {"segments": 2}, "segments"),
    ("knee_joint_thigh", {"width_mm": 40.0}, "width_mm"),
    ("knee_joint_thigh", {"bearing_od_mm": 30.0}, "bearing_od_mm"),
    ("knee_joint_shank", {"shaft_tilt_deg": 40.0}, "shaft_tilt_deg"),
    ("hip_joint_thigh", {"cf_offset_y_mm": -10.0}, "cf_offset_y_mm"),
    ("clamp", {"channel_diameter_mm": 40.0}, "channel_diameter_mm"),
    ("idler_base", {"axle_pitch_mm": 30.0}, "axle_pitch_mm"),
    ("imu_base", {"thickness_mm": 5.0}, "thickness_mm"),
    ("clamping_ring", {"outer_diameter_mm": 13.0}, "outer_diameter_mm"),
    ("knee_stop", {"thickness_mm": 0.0}, "thickness_mm"),
])
def test_bad_params_raise_geometry_error_naming_the_param(name, change, param):
    p = dataclasses.replace(GENERATORS[name].params_type(), **change)
    with pytest.raises(GeometryError, match=rf"'{name}'.*{param}"):
        build_part(name, p)


def test_build_part_rejects_unknown_name_and_wrong_params_type():
    with pytest.raises(GeometryError, match="unknown part generator"):
        build_part("no_such_part")
    with pytest.raises(GeometryError, match="SpacerParams"):
        build_part("spacer", sole.SoleParams())


def _fake(monkeypatch, solid):
    g = dataclasses.replace(reg.GENERATORS["knee_stop"], build=lambda p: solid,
                            suspect_params=("length_mm",))
    monkeypatch.setitem(reg.GENERATORS, "knee_stop", g)


def test_build_part_detects_several_pieces(monkeypatch):
    two = m3d.Manifold.cube((1, 1, 1)) + m3d.Manifold.cube((1, 1, 1)).translate((5, 0, 0))
    _fake(monkeypatch, two)
    with pytest.raises(GeometryError, match=r"2 pieces.*length_mm"):
        build_part("knee_stop")


def test_build_part_detects_empty(monkeypatch):
    c = m3d.Manifold.cube((1, 1, 1))
    _fake(monkeypatch, c - c)
    with pytest.raises(GeometryError, match="empty"):
        build_part("knee_stop")


def test_hole_cut_that_splits_a_part_is_caught():
    # a real generator: a spacer whose clearance makes the bore exceed the outer diameter
    with pytest.raises(GeometryError, match="inner_diameter_mm"):
        build_part("spacer", spacer.SpacerParams(clearance_mm=1.9, outer_diameter_mm=8.0))
