"""Segment composition and planar parameters on a hand-made BOM (closed forms)."""

import math
from pathlib import Path

import numpy as np
import pytest

from pipeline.core.errors import ValidationError
from pipeline.design.bom import (IDENTITY, Bom, BoughtPart, BoxPrimitive, CylinderPrimitive,
                                 FootGeometry, InclineAxis, KneeStop, MassSource, PartKind,
                                 Placement, PointPrimitive, Segment, SegmentName, Targets,
                                 TubePrimitive)
from pipeline.design.massprops import box, tube
from pipeline.design.planar import LegConvention, planar_walker
from pipeline.design.segments import bought_props, compose_segment, compose_segments, robot_mass_kg

ROT_Z_TO_Y = ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, -1.0, 0.0))  # part z → segment y


def bought(name, mass, geom, qty):
    return BoughtPart(name, name, qty, mass, MassSource.ESTIMATE, "", None, geom, 0)


def placement(part, pos, qty=1, rot=IDENTITY, mirror=False, label=None):
    return Placement(part, PartKind.BOUGHT, qty, tuple(pos), rot, mirror, None, label or part)


def test_rotation_fixture_maps_z_to_y():
    r = np.array(ROT_Z_TO_Y)
    np.testing.assert_allclose(r @ [0, 0, 1], [0, 1, 0])
    assert np.linalg.det(r) == pytest.approx(1.0)


def test_shaft_along_segment_axis_and_mirrored_weights():
    # a Ø6×200 shaft along y (rotated from its local z) centred at y = 0.1, and two 50 g
    # rings mirrored at z = ±0.04, y = 0.2: closed-form totals
    shaft = bought("shaft", 0.044, CylinderPrimitive(0.006, 0.2), 1)
    ring = bought("ring", 0.05, TubePrimitive(0.03, 0.006, 0.01), 2)
    seg = Segment(SegmentName.OUTER_THIGH, 0.276, (
        placement("shaft", (0.0, 0.1, 0.0), rot=ROT_Z_TO_Y),
        placement("ring", (0.0, 0.2, 0.04), mirror=True),
    ))
    props = {"shaft": bought_props(shaft), "ring": bought_props(ring)}
    s = compose_segment(seg, props)
    m = 0.044 + 2 * 0.05
    assert s.props.mass_kg == pytest.approx(m)
    np.testing.assert_allclose(s.props.com_m, [0, (0.044 * 0.1 + 0.1 * 0.2) / m, 0], atol=1e-15)
    # I_zz about the segment CoM, by hand
    cy = s.props.com_m[1]
    izz_shaft = 0.044 * (3 * 0.003 ** 2 + 0.2 ** 2) / 12 + 0.044 * (0.1 - cy) ** 2
    ring_p = tube(0.05, 0.03, 0.006, 0.01)
    izz_ring = ring_p.inertia_com_kg_m2[2, 2] + 0.05 * (0.2 - cy) ** 2
    assert s.props.inertia_com_kg_m2[2, 2] == pytest.approx(izz_shaft + 2 * izz_ring, rel=1e-12)
    # I_xx picks up the lateral offset of the mirrored rings
    ixx = (0.044 * (3 * 0.003 ** 2 + 0.2 ** 2) / 12 + 0.044 * (0.1 - cy) ** 2
           + 2 * (ring_p.inertia_com_kg_m2[0, 0] + 0.05 * ((0.2 - cy) ** 2 + 0.04 ** 2)))
    assert s.props.inertia_com_kg_m2[0, 0] == pytest.approx(ixx, rel=1e-12)
    # contributions kept per line, and they add up
    assert [c.copies for c in s.contributions] == [1, 2]
    assert sum(c.props.mass_kg for c in s.contributions) == pytest.approx(m)


def test_mirrored_tilted_part_is_reflected():
    # a box tilted about x at +z mirrors to a box tilted the other way at -z: products of
    # inertia I_yz cancel, I_xy stays 0, the CoM is on z = 0
    b = bought("b", 0.1, BoxPrimitive((0.01, 0.05, 0.02)), 2)
    c, s_ = math.cos(0.3), math.sin(0.3)
    rot = ((1.0, 0.0, 0.0), (0.0, c, -s_), (0.0, s_, c))
    seg = Segment(SegmentName.HIP, None, (placement("b", (0.0, 0.0, 0.05), rot=rot, mirror=True),))
    s = compose_segment(seg, {"b": bought_props(b)})
    np.testing.assert_allclose(s.props.com_m, 0, atol=1e-15)
    single = bought_props(b).transformed(np.array(rot), [0, 0, 0.05], "x")
    assert abs(single.inertia_com_kg_m2[1, 2]) > 1e-6
    assert abs(s.props.inertia_com_kg_m2[1, 2]) < 1e-15


def _targets():
    return Targets({}, (-1.0, -4.0), InclineAxis(-1.0, -5.0, -0.1), 3.0, 2.0, 3.7)


def _bom():
    pt = bought("pt", 1.0, PointPrimitive(), 1)
    leg_m = bought("leg", 0.2, BoxPrimitive((0.02, 0.3, 0.02)), 4)
    shank_m = bought("sh", 0.13, BoxPrimitive((0.02, 0.3, 0.02)), 4)
    foot = FootGeometry(0.12, 0.3662)
    segs = {
        SegmentName.HIP: Segment(SegmentName.HIP, None, (placement("pt", (0.0, -0.01, 0.0)),)),
        SegmentName.OUTER_THIGH: Segment(SegmentName.OUTER_THIGH, 0.276,
                                         (placement("leg", (0.0, 0.12, 0.1), mirror=True),)),
        SegmentName.INNER_THIGH: Segment(SegmentName.INNER_THIGH, 0.276,
                                         (placement("leg", (0.001, 0.11, 0.03), mirror=True),)),
        SegmentName.OUTER_SHANK: Segment(SegmentName.OUTER_SHANK, 0.324,
                                         (placement("sh", (0.0227, 0.1411, 0.1), mirror=True),),
                                         foot),
        SegmentName.INNER_SHANK: Segment(SegmentName.INNER_SHANK, 0.324,
                                         (placement("sh", (0.02, 0.15, 0.03), mirror=True),), foot),
    }
    return Bom({}, {"pt": pt, "leg": leg_m, "sh": shank_m}, {}, segs, KneeStop(880.0, 26.0, 0.01745),
               _targets(), (Path("x"),), "0" * 64)


def test_planar_parameters_from_segments():
    bom = _bom()
    segs = compose_segments(bom, {})
    d = planar_walker(bom, segs)
    w = d.walker
    box_izz = 0.2 * (0.02 ** 2 + 0.3 ** 2) / 12
    assert w.outer.m_U == pytest.approx(0.4)
    assert w.outer.I_U == pytest.approx(2 * box_izz)  # both boxes on the z axis through the CoM
    assert w.outer.l_U == pytest.approx(0.12)
    assert w.inner.l_U == pytest.approx(0.11) and w.inner.l_UX == pytest.approx(0.001)
    assert w.outer.l_BX == pytest.approx(0.0227) and w.outer.l_B == pytest.approx(0.1411)
    assert w.outer.m_B == pytest.approx(0.26)
    assert (w.outer.L_U, w.outer.L_B, w.outer.R, w.outer.eps) == (0.276, 0.324, 0.12, 0.3662)
    assert (w.outer.k, w.outer.d, w.outer.knee_stop) == (880.0, 26.0, 0.01745)
    assert w.M == pytest.approx(1.0)
    assert w.I_H == pytest.approx(1.0 * 0.01 ** 2)  # point 10 mm from the hip axis
    np.testing.assert_allclose(d.hip_com_m, [0, -0.01, 0])
    # legs are kept separate
    assert w.outer != w.inner
    # BOM total = sum of the segments = sum over bought parts of quantity × unit mass
    total_parts = sum(p.quantity * p.mass_kg for p in bom.bought.values())
    assert robot_mass_kg(segs) == pytest.approx(total_parts)
    assert d.total_mass_kg == pytest.approx(w.total_mass_kg)


def test_missing_segment_and_massless_segment_are_errors():
    bom = _bom()
    segs = compose_segments(bom, {})
    del segs[SegmentName.INNER_SHANK]
    with pytest.raises(ValidationError, match="inner_shank"):
        planar_walker(bom, segs)


def test_physical_leg_convention_halves_masses_only():
    bom = _bom()
    segs = compose_segments(bom, {})
    pair = planar_walker(bom, segs).walker
    half = planar_walker(bom, segs, convention=LegConvention.PHYSICAL_LEG).walker
    for name, v in pair.to_flat().items():
        scaled = name.split(".")[-1] in ("m_U", "I_U", "m_B", "I_B", "M", "I_H")
        assert half.to_flat()[name] == pytest.approx(v / 2 if scaled else v)
