"""3D clearances: closed forms on simple solids, the criteria, the targets' keys and the
default design's rows."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import manifold3d as m3d
import numpy as np
import pytest

from pipeline.assembly.clearance import (FOOT_CLEARANCE_CRITERION, LEG_CLEARANCE_CRITERION,
                                         SEARCH_MM, SEARCH_STAGES_MM, ClearanceReport,
                                         ClearanceRow, Clearances, FootGap, LegGap, SolidSet,
                                         clearance_criteria, clearance_report,
                                         hinted_search_mm, search_stages_mm, set_gap)
from pipeline.assembly.motion import gait_motions, required_inclines_deg
from pipeline.assembly.pose import robot_pose
from pipeline.core.errors import ValidationError
from pipeline.design.bom import SegmentName, load_bom
from pipeline.design.geometry import design_solids

BOM = Path(__file__).resolve().parents[1] / "bom"
L_MM, W_MM = 300.0, 10.0


def _leg(z_mm: float):
    """A straight square bar W×W×L hanging from the joint axis, centred on plane z."""
    bar = m3d.Manifold.cube((W_MM, L_MM, W_MM), True).translate((0.0, L_MM / 2, z_mm))
    return [("bar", bar)]


def test_two_straight_legs_at_an_angle_give_the_closed_form_distance():
    # both bars from the same hip axis, lateral planes 40 mm apart: the nearest points are
    # the facing faces (gap 40 - W) wherever the angle; now offset one hip along x
    a, b = SolidSet.of(_leg(0.0)), SolidSet.of(_leg(40.0))
    T = np.eye(4)
    T[:3, :3] = [[math.cos(0.3), -math.sin(0.3), 0], [math.sin(0.3), math.cos(0.3), 0], [0, 0, 1]]
    assert set_gap(a, b, T, 50.0).distance_mm == pytest.approx(40.0 - W_MM, abs=1e-6)
    # coplanar bars; b turned 90 deg about z and placed so it points along -x from
    # x = 400 (its end face at x = 400 - L = 100): gap to a's front face x = W/2
    a, b = SolidSet.of(_leg(0.0)), SolidSet.of(_leg(0.0))
    c, s = math.cos(math.pi / 2), math.sin(math.pi / 2)
    T = np.eye(4)
    T[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    T[:3, 3] = (400.0, 150.0, 0.0)       # b points along -x from x = 400: ends at x = 100
    assert set_gap(a, b, T, 200.0).distance_mm == pytest.approx(100.0 - W_MM / 2, abs=1e-6)
    assert set_gap(a, b, T, 30.0).capped


def test_a_leg_moved_onto_the_other_gives_zero_and_fails(built):
    c = Clearances(built.walker, {})
    c.sets[SegmentName.INNER_THIGH] = SolidSet.of(_leg(0.0))
    c.sets[SegmentName.OUTER_THIGH] = SolidSet.of(_leg(40.0))
    q = np.array([0.0, 0.6, 0.1, 0.0, -0.2, 0.0])
    assert c.leg_gap(0.0, "outer", q).distance_mm == pytest.approx(30.0, abs=1e-6)
    c.sets[SegmentName.OUTER_THIGH] = SolidSet.of(_leg(5.0))   # overlaps laterally
    g = c.leg_gap(0.0, "outer", q)
    assert g.distance_mm == pytest.approx(0.0, abs=1e-9) and not g.capped
    row = ClearanceRow(0.0, g, FootGap(10.0, "inner", 0.5, 10.0, (0.3, 0.8)), 1)
    crit = clearance_criteria(ClearanceReport((row,)), built.bom.targets)
    assert crit[0].name == LEG_CLEARANCE_CRITERION and crit[0].passed is False
    c.sets[SegmentName.OUTER_THIGH] = SolidSet.of(_leg(12.0))  # 2 mm apart
    assert c.leg_gap(0.0, "outer", q).distance_mm == pytest.approx(2.0, abs=1e-6)


def test_the_ground_clearance_of_a_foot_held_at_a_known_height(built):
    """A 20 mm cube as the inner shank, straight down, its centre 200 mm down the shank,
    the hip placed so that its lowest face is 37 mm above the slope (slope frame: the
    shank points along the normal, so the face is parallel to the slope)."""
    a = math.radians(-3.0)
    cube = m3d.Manifold.cube((20.0, 20.0, 20.0), True).translate((0.0, 200.0, 0.0))
    c = Clearances(built.walker, {SegmentName.INNER_SHANK: [("cube", cube)]})
    L_U = built.walker.leg("inner").L_U
    yH = L_U + 0.210 + 0.037
    got = c.foot_heights(a, "outer", np.array([[0.0, yH, 0.0, 0.0, 0.0, 0.0]]))[0]
    assert got == pytest.approx(37.0, abs=1e-9)
    assert robot_pose(built.walker, a, "outer", np.zeros(6)).ground.slope_rad == a


def test_required_inclines(built):
    assert required_inclines_deg(built.bom.targets) == (-2.5, -3.0, -3.5)


def test_criteria_pass_and_fail(built):
    class T:
        min_leg_clearance_mm = 2.0
        min_foot_ground_clearance_mm = 3.0
    row = ClearanceRow(-3.0, LegGap(1.5, "outer", 0.2, "a", "b", False),
                       FootGap(5.0, "inner", 0.55, 5.0, (0.3, 0.8)), 10)
    crit = {c.name: c for c in clearance_criteria(ClearanceReport((row,)), T)}
    assert crit[LEG_CLEARANCE_CRITERION].passed is False
    assert crit[FOOT_CLEARANCE_CRITERION].passed is True
    assert crit[LEG_CLEARANCE_CRITERION].to_dict()["limit"] == ">= 2 mm"

    class N:
        min_leg_clearance_mm = None
        min_foot_ground_clearance_mm = None
    assert all(c.passed is None for c in clearance_criteria(ClearanceReport((row,)), N))
    assert all(c.passed is False for c in clearance_criteria(ClearanceReport(()), T))


def test_targets_clearance_keys_are_read_and_checked(tmp_path):
    t = load_bom(BOM).targets
    assert t.min_leg_clearance_mm == 2.0 and t.min_foot_ground_clearance_mm == 3.0
    d = tmp_path / "bom"
    shutil.copytree(BOM, d)
    p = d / "targets.yaml"
    text = p.read_text().replace("min_leg_clearance_mm: 2", "min_leg_clearance_mm: -2")
    p.write_text(text)
    line = next(i for i, l in enumerate(text.splitlines(), 1) if l.startswith("min_leg_cl"))
    with pytest.raises(ValidationError) as e:
        load_bom(d)
    assert f"targets.yaml:{line}" in str(e.value) and "min_leg_clearance_mm" in str(e.value)


@pytest.mark.slow
def test_the_default_design_has_finite_rows_on_every_required_incline(built):
    r = clearance_report(built)
    assert [row.incline_deg for row in r.rows] == list(required_inclines_deg(built.bom.targets))
    for row in r.rows:
        assert math.isfinite(row.leg.distance_mm) and not row.leg.capped
        assert row.leg.inner_part.split("/")[0] in ("inner_thigh", "inner_shank")
        assert row.leg.outer_part.split("/")[0] in ("outer_thigh", "outer_shank")
        assert math.isfinite(row.foot.clearance_mm) and row.foot.clearance_mm > 0
        # the sole is the foot circle: the 3D and planar clearances agree to its facets
        assert row.foot.clearance_mm == pytest.approx(row.foot.planar_mm, abs=0.2)
        assert row.foot.window[0] < row.foot.phase < row.foot.window[1]
    assert all(c.passed for c in clearance_criteria(r, built.bom.targets))
    assert r.to_dict() == clearance_report(built).to_dict()


def test_search_stages_start_near_the_hint_and_keep_the_larger_stages():
    assert search_stages_mm(None) == SEARCH_STAGES_MM
    assert search_stages_mm(math.nan) == SEARCH_STAGES_MM
    first = hinted_search_mm(6.0)
    assert first > 6.0 and search_stages_mm(6.0) == (first,) + tuple(
        s for s in SEARCH_STAGES_MM if s > first)
    assert search_stages_mm(SEARCH_MM) == (SEARCH_MM,)


def test_a_hinted_search_finds_the_same_nearest_pair_as_the_stages(built):
    """The hint changes where the search starts, never what it finds: at gait
    configurations of the default design, any hint (too small, right, too large) gives the
    stages' distance and parts exactly."""
    c = Clearances(built.walker, design_solids(built))
    m = gait_motions(built.walker, math.radians(-3.0))[0]
    for phase in (0.0, 0.37, 0.81):
        q = m.q_at(phase)
        ref = c.leg_gap(m.slope_rad, m.stance, q, phase)
        assert not ref.capped
        for near in (0.0, 0.5 * ref.distance_mm, ref.distance_mm, 1.5 * ref.distance_mm,
                     2.0 * SEARCH_MM):
            assert c.leg_gap(m.slope_rad, m.stance, q, phase, near) == ref
