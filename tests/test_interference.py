"""Interference and declared fits of the assembled robot (pipeline/assembly/interference):
closed-form volumes, fits measured on a bore of known size, and the default assembly with a
part moved into its neighbour."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import manifold3d as m3d
import numpy as np
import pytest

from parts.fits import FIT_CLEARANCE_MM, FitKind
from pipeline.assembly import interference as I
from pipeline.cli import main
from pipeline.core.errors import ValidationError
from pipeline.design.bom import (BoughtPart, CylinderPrimitive, MassSource, PartKind,
                                 SegmentName, load_bom)
from pipeline.design.geometry import PlacedSolid, primitive_solid_mm

BOM = Path(__file__).resolve().parents[1] / "bom"


def test_two_overlapping_boxes_intersect_by_the_closed_form_volume():
    a = m3d.Manifold.cube((10.0, 20.0, 30.0))
    b = m3d.Manifold.cube((10.0, 20.0, 30.0)).translate((4.0, 5.0, 6.0))
    assert I.intersection_volume_mm3(a, b) == pytest.approx(6.0 * 15.0 * 24.0, rel=1e-9)
    far = b.translate((20.0, 0.0, 0.0))
    assert I.intersection_volume_mm3(a, far) == 0.0


def _rotation_z_mm(angle_rad: float, offset_mm=(0.0, 0.0, 0.0)) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:3, 3] = offset_mm
    return T


def _placed(segment, label, solid):
    return PlacedSolid(segment, label, label, PartKind.PRINTED, 1, False, np.eye(4), solid,
                       0.01, "weighed")


def test_placed_boxes_contain_each_moved_solid_and_are_exact_for_a_translation():
    """The boxes found without moving the meshes hold the moved meshes' own boxes (a
    rotated rod's is larger, a translated block's the same), so the pair search that
    starts from them misses no pair the exact boxes would give."""
    block = m3d.Manifold.cube((10.0, 40.0, 6.0)).translate((-5.0, 0.0, -3.0))
    rod = m3d.Manifold.cylinder(30.0, 3.0, 3.0, 48).translate((2.0, 1.0, -15.0))
    solids = I.assembled({SegmentName.HIP: [_placed(SegmentName.HIP, "rod", rod)],
                          SegmentName.OUTER_THIGH: [_placed(SegmentName.OUTER_THIGH, "block",
                                                            block)]},
                         {SegmentName.HIP: _rotation_z_mm(0.7, (1.0, 2.0, 3.0)),
                          SegmentName.OUTER_THIGH: _rotation_z_mm(0.0, (0.0, 35.0, 0.0))})
    boxes = I.placed_boxes_mm(solids)
    exact = [np.asarray(s.solid_mm.bounding_box()) for s in solids]
    for b, e in zip(boxes, exact):
        assert np.all(b[:3] <= e[:3] + 1e-9) and np.all(e[3:] <= b[3:] + 1e-9)
    grown = (boxes[0][3:] - boxes[0][:3]) - (exact[0][3:] - exact[0][:3])
    assert grown[0] > 1.0 and grown[1] > 1.0 and abs(grown[2]) < 1e-9
    assert np.allclose(boxes[1], exact[1], atol=1e-9)


def test_the_pair_search_keeps_every_pair_whose_exact_boxes_meet_in_the_old_order():
    """:func:`interference` at a rotated pose visits the pairs the exhaustive search over
    the exact boxes visits, in the same order (the same intersections and count)."""
    cube = m3d.Manifold.cube((10.0, 10.0, 10.0), True)
    segs = [SegmentName.HIP, SegmentName.OUTER_THIGH, SegmentName.INNER_THIGH]
    placed = {seg: [_placed(seg, f"c{k}", cube.translate((12.0 * k, 0.0, 0.0)))
                    for k in range(3)] for seg in segs}
    T = {SegmentName.HIP: np.eye(4), SegmentName.OUTER_THIGH: _rotation_z_mm(0.5, (3.0, 4.0, 0.0)),
         SegmentName.INNER_THIGH: _rotation_z_mm(-1.1, (9.0, -2.0, 1.0))}
    solids = I.assembled(placed, T)
    bom = type("B", (), {"bought": {}})()
    for across in (False, True):
        exhaustive = []
        for i, a in enumerate(solids):
            for j in range(i + 1, len(solids)):
                b = solids[j]
                if (a.line != b.line and I._boxes_overlap(a.solid_mm.bounding_box(),
                                                          b.solid_mm.bounding_box())
                        and not (across and a.placed.segment is b.placed.segment)):
                    exhaustive.append((i, j))
        found, _, pairs = I.interference(bom, solids, (), across_segments_only=across)
        assert pairs == len(exhaustive) > 0
        assert [(x.a, x.b) for x in found] == [
            (solids[i].name, solids[j].name) for i, j in exhaustive
            if I.intersection_volume_mm3(solids[i].solid_mm, solids[j].solid_mm)
            > I.INTERFERENCE_VOLUME_MM3]
        assert found


def _shaft_in_bore(clearance_mm: float, shaft_d_mm: float = 6.0):
    """A Ø6 × 40 bought shaft along z in a printed block with a bore of Ø6 + clearance."""
    shaft = BoughtPart("shaft", "test shaft", 1, 0.01, MassSource.ESTIMATE, "", None,
                       CylinderPrimitive(shaft_d_mm * 1e-3, 0.040))
    bom = type("B", (), {"bought": {"shaft": shaft}})()
    solid = primitive_solid_mm(shaft)
    placed = PlacedSolid(SegmentName.HIP, "shaft", "shaft", PartKind.BOUGHT, 1, False, np.eye(4),
                         solid, 0.01, "estimate")
    inner = I.AssembledSolid(placed, np.eye(4), solid)
    bore_d = shaft_d_mm + clearance_mm
    block = (m3d.Manifold.cube((20.0, 20.0, 30.0), True)
             - m3d.Manifold.cylinder(40.0, 0.5 * bore_d, 0.5 * bore_d, 256, True))
    return inner, block, bom


@pytest.mark.parametrize("clearance", [0.3, 0.1, -0.1, -0.3])
def test_a_fit_is_measured_as_its_diametral_clearance(clearance):
    inner, block, bom = _shaft_in_bore(clearance)
    measured = I.fit_clearance_mm(inner, block, bom)
    # the bore's 256-gon sits 0.5 * D * (1 - cos(pi/256)) inside its circle: < 1 µm
    assert measured == pytest.approx(clearance, abs=2 * I.FIT_RESOLUTION_MM)


def test_a_slip_fit_accepts_0p1_mm_and_rejects_a_0p3_mm_interference():
    lo, hi = FIT_CLEARANCE_MM[FitKind.SLIP]
    for clearance, ok in ((0.1, True), (-0.3, False)):
        inner, block, bom = _shaft_in_bore(clearance)
        c = I.fit_clearance_mm(inner, block, bom)
        assert (lo <= c <= hi) is ok
    # the interference is also seen as an intersection of the two solids
    inner, block, _ = _shaft_in_bore(-0.3)
    assert I.intersection_volume_mm3(inner.solid_mm, block) > I.INTERFERENCE_VOLUME_MM3
    inner, block, _ = _shaft_in_bore(0.1)
    assert I.intersection_volume_mm3(inner.solid_mm, block) == pytest.approx(0.0, abs=1e-6)


def test_a_shaft_far_from_the_bore_is_no_fit():
    inner, block, bom = _shaft_in_bore(6.0)         # Ø12 bore: 3 mm radial gap
    assert I.fit_clearance_mm(inner, block, bom) is None


def _fits_yaml(tmp_path: Path, text: str) -> Path:
    d = tmp_path / "bom"
    shutil.copytree(BOM, d)
    asm = d / "assembly.yaml"
    src = asm.read_text()
    head, sep, rest = src.partition("\nfits:\n")
    assert sep, "bom/assembly.yaml has a fits: list"
    body_end = rest.index("\nsegments:")
    asm.write_text(head + sep + text + rest[body_end:])
    return d


@pytest.mark.parametrize("entry, expected", [
    ("  - {inner: outer_shank/knee axel, outer: outer_shank/knee piece, kind: press}\n",
     "'outer_shank/knee axel' is not a placement of the assembly (did you mean "
     "'outer_shank/knee axle'?)"),
    ("  - {inner: outer_shank/knee axle, outer: outer_shank/knee piece, kind: pres}\n",
     "unknown fit kind 'pres'"),
    ("  - {inner: outer_shank/knee axle, outer: outer_shank/knee axle, kind: press}\n",
     "a fit needs two different placements"),
    ("  - {inner: outer_shank/knee axle, kind: press}\n", "missing key 'outer'"),
])
def test_a_bad_fit_declaration_names_its_line(tmp_path, entry, expected):
    d = _fits_yaml(tmp_path, entry)
    with pytest.raises(ValidationError) as e:
        load_bom(d)
    text = "\n".join(e.value.problems)
    assert expected in text
    assert "assembly.yaml:" in text and "fits[0]" in text


def test_a_label_used_twice_in_a_segment_is_an_error(tmp_path):
    d = tmp_path / "bom"
    shutil.copytree(BOM, d)
    asm = d / "assembly.yaml"
    asm.write_text(asm.read_text().replace("label: upper hub front,", "label: upper hub rear,", 1))
    with pytest.raises(ValidationError) as e:
        load_bom(d)
    assert "label 'upper hub rear' is already used by placement" in "\n".join(e.value.problems)


def _assembly_json(bom_dir: Path, capsys) -> tuple[int, dict]:
    rc = main(["assembly", "--bom", str(bom_dir), "--json", "--no-clearance"])
    return rc, json.loads(capsys.readouterr().out)


@pytest.mark.slow
def test_the_default_fits_pass_and_a_moved_part_is_named(tmp_path, capsys):
    rc, doc = _assembly_json(BOM, capsys)
    assert doc["fits"] and all(f["passed"] for f in doc["fits"])
    pairs = {(x["a"], x["b"]) for x in doc["intersections"]}
    # the retaining collar moved onto the hip weight's disc
    d = tmp_path / "bom"
    shutil.copytree(BOM, d)
    asm = d / "assembly.yaml"
    old = "label: hip-weight retaining collars, position_mm: [0, 0, 82.8]"
    assert old in asm.read_text()
    asm.write_text(asm.read_text().replace(old, "label: hip-weight retaining collars, "
                                                "position_mm: [0, 0, 62]"))
    rc2, moved = _assembly_json(d, capsys)
    assert rc2 == 1
    new = {(x["a"], x["b"]): x["volume_mm3"] for x in moved["intersections"]}
    added = set(new) - pairs
    assert len(added) == 2, added
    # the collar now sits in the bearings it retained (both poses), named with them
    assert added == {("hip/hip-weight bearings", "hip/hip-weight retaining collars"),
                     ("hip/hip-weight bearings (mirrored)",
                      "hip/hip-weight retaining collars (mirrored)")}
    assert all(new[p] > 50.0 for p in added)


@pytest.mark.slow
def test_default_design_assembles():
    """The default design in bom/ passes `pdw assembly`: no undeclared intersection at the
    zero pose and every declared fit in its band (exit 0)."""
    assert main(["assembly"]) == 0


def test_at_the_stop_holds_only_a_knee_past_its_stop():
    stop = 0.0175
    q = np.array([0.1, 0.6, 0.2, stop + 0.003, -0.3, -0.4])
    held = I.at_the_stop(q, stop)
    assert held[3] == stop and held[5] == -0.4
    assert np.array_equal(held[[0, 1, 2, 4]], q[[0, 1, 2, 4]])
    assert q[3] == stop + 0.003                         # the input is not changed


def _posed(design, knee_rad: float):
    """The design's solids with the outer knee at ``knee_rad`` (hyperextension > 0)."""
    from pipeline.assembly.pose import robot_pose
    from pipeline.design.geometry import design_solids
    q = np.array([0.0, 0.6, 0.0, knee_rad, 0.0, 0.0])
    pose = robot_pose(design.walker, 0.0, "outer", q)
    placed = design_solids(design)
    return I.assembled(placed, {s: pose.T(s) for s in placed})


@pytest.mark.slow
def test_the_knee_stop_pad_meets_the_shank_at_the_stop_angle(tmp_path):
    """The pads turned by the stop's 1 deg: no overlap up to the stop, an overlap past it;
    the pads laid flat (as first placed) overlap the shank at the stop by ~48 mm^3."""
    from pipeline.design.build import compute
    design = compute(BOM, progress=False)
    stop = design.bom.knee_stop.hyperextension_rad
    pairs = {}
    for knee in (0.0, stop, stop + np.radians(0.25)):
        found, _, _ = I.interference(design.bom, _posed(design, knee), design.bom.fits,
                                     across_segments_only=True)
        pairs[knee] = {(x.a, x.b): x.volume_mm3 for x in found}
    assert pairs[0.0] == {} and pairs[stop] == {}
    past = pairs[stop + np.radians(0.25)]
    assert past.get(("outer_thigh/knee stop pad", "outer_shank/knee piece"), 0.0) > 5.0
    d = tmp_path / "bom"
    shutil.copytree(BOM, d)
    asm = d / "assembly.yaml"
    asm.write_text(asm.read_text().replace(
        "label: knee stop pad, position_mm: [16.399, 298.717, 129.5], rotation_deg: [0, -90, -1]",
        "label: knee stop pad, position_mm: [16, 299, 129.5], rotation_deg: [0, -90, 0]"))
    flat = compute(d, progress=False)
    found, _, _ = I.interference(flat.bom, _posed(flat, stop), flat.bom.fits,
                                 across_segments_only=True)
    got = {(x.a, x.b): x.volume_mm3 for x in found}
    assert got.get(("outer_thigh/knee stop pad", "outer_shank/knee piece"), 0.0) > 40.0


@pytest.mark.parametrize("clearance", [0.3, 0.1, -0.1, -1.9])
def test_a_hinted_fit_search_gives_the_bisections_result(clearance, monkeypatch):
    """The hint's grid cell, when it holds the onset of touching, is the cell the bisection
    ends in: the same clearance from two intersections; a wrong hint, or one outside the
    search, falls back to the bisection (the same clearance again)."""
    inner, block, bom = _shaft_in_bore(clearance)
    calls = []
    volume = I.intersection_volume_mm3
    monkeypatch.setattr(I, "intersection_volume_mm3",
                        lambda a, b: calls.append(1) or volume(a, b))
    plain = I.fit_clearance_mm(inner, block, bom)
    n_plain = len(calls)
    assert n_plain == 13           # both ends, then eleven halvings of the 4 mm search
    # a hint above the onset touches at both ends of its cell (two intersections tell),
    # one below at neither (one tells); then the bisection
    for hint, evaluations in ((plain, 2), (plain + 0.5, 2 + n_plain),
                              (plain - 0.05, 1 + n_plain), (-2.0, n_plain),
                              (3.0, n_plain), (None, n_plain)):
        calls.clear()
        assert I.fit_clearance_mm(inner, block, bom, hint) == plain, hint
        assert len(calls) == evaluations, (hint, len(calls))
