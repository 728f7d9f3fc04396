"""Shank-geometry parameters: tilted / offset shank-shaft bores (foot, knee piece) and the
lightening window of the inner knee piece. Closed forms: bore axis from the tilt angle,
removed volume = window box volume."""

import math

import manifold3d as m3d
import pytest

from parts import foot, knee_joint_shank
from parts._layout import LegVariant
from parts.registry import build_part, generator, part_regions
from pipeline.core.errors import GeometryError


def _filled(solid, x, y, z, h=0.4):
    probe = m3d.Manifold.cube((h, h, h), True).translate((x, y, z))
    return (solid ^ probe).volume() > 0.5 * h ** 3


def test_foot_bore_follows_offset_and_tilt():
    t = 7.0
    p = foot.FootParams(shaft_offset_x_mm=30.0, shaft_tilt_deg=t, imu_pocket_x_mm=18.0)
    s = build_part("foot", p)
    r = part_regions("foot", p)["shaft_bore_0"]
    tr = math.radians(t)
    assert r.axis == pytest.approx((math.sin(tr), math.cos(tr), 0.0), abs=1e-12)
    x0 = -120.0 * math.sin(0.3662) + 30.0
    y0 = foot.deck_top_y(p)
    assert r.centre_mm[0] == pytest.approx(x0 + 6.0 * math.sin(tr), abs=1e-9)
    # 10 mm down the tilted axis the bore is empty; the same depth straight down, 3.1 mm
    # (the bore radius) further back than the tilted axis, is plastic
    d = 10.0
    xa, ya = x0 + d * math.sin(tr), y0 + d * math.cos(tr)
    assert not _filled(s, xa, ya, 0.5 * p.width_mm)
    assert _filled(s, xa - 3.1 - 0.5, ya, 0.5 * p.width_mm)


def test_knee_piece_bore_axis_points_up_and_back_for_positive_tilt():
    t = 7.0
    p = knee_joint_shank.KneeJointShankParams(shaft_tilt_deg=t, shaft_offset_x_mm=3.0,
                                              body_length_mm=45.0, shaft_bore_depth_mm=31.0)
    s = build_part("knee_joint_shank", p)
    r = part_regions("knee_joint_shank", p)["shaft_bore_0"]
    tr = math.radians(t)
    assert r.axis == pytest.approx((-math.sin(tr), -math.cos(tr), 0.0), abs=1e-12)
    d = 25.0  # along the bore from its mouth (3, 45)
    assert not _filled(s, 3.0 - d * math.sin(tr), 45.0 - d * math.cos(tr), 10.0)
    assert _filled(s, 3.0 + d * math.sin(tr), 45.0 - d * math.cos(tr), 10.0)


def test_inner_knee_core_window_removes_its_box_volume():
    base = knee_joint_shank.KneeJointShankParams(variant=LegVariant.INNER, body_length_mm=45.0)
    win = knee_joint_shank.KneeJointShankParams(variant=LegVariant.INNER, body_length_mm=45.0,
                                                core_window_mm=20.0, core_window_wall_mm=6.0)
    v0 = build_part("knee_joint_shank", base).volume()
    v1 = build_part("knee_joint_shank", win).volume()
    y0, y1 = 0.5 * base.knee_shaft_diameter_mm + 6.0, 45.0 - 6.0
    assert v0 - v1 == pytest.approx(base.width_mm * (y1 - y0) * 20.0, rel=1e-6)


@pytest.mark.parametrize("name, kw, param", [
    ("knee_joint_shank", {"core_window_mm": 10.0}, "core_window_mm"),          # outer piece
    ("knee_joint_shank", {"variant": LegVariant.INNER, "core_window_mm": 30.0}, "core_window_mm"),
    ("foot", {"shaft_tilt_deg": 20.0}, "shaft_tilt_deg"),
    ("foot", {"shaft_offset_x_mm": 34.0, "shaft_tilt_deg": 7.0}, "imu_pocket_x_mm"),  # hits the hub
])
def test_bad_shank_geometry_names_the_parameter(name, kw, param):
    with pytest.raises(GeometryError, match=param):
        build_part(name, generator(name).params_type(**kw))
