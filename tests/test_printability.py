"""Printability (pipeline.fabrication.printability), the printer declaration of
printed.yaml and ``pdw print``: overhangs, bed fit and filament against closed forms, thin
walls found where they are, bad printer declarations named by file, line and key."""

from __future__ import annotations

import dataclasses
import json
import math
import shutil
from pathlib import Path

import manifold3d as m3d
import numpy as np
import pytest

from parts.fits import MIN_WALL_MM, SHAFT_CLEARANCE_MM
from parts.mesh import to_trimesh
from parts.registry import GENERATORS, build_part
from pipeline.cli import main
from pipeline.core.errors import ValidationError
from pipeline.core.store import Store
from pipeline.design.bom import DEFAULT_PRINTER, Printer, PrintSettings, load_bom
from pipeline.fabrication import printability as pr

BOM = Path(__file__).resolve().parents[1] / "bom"
SETTINGS = PrintSettings(perimeters=3, line_width_m=0.45e-3, layer_height_m=0.2e-3,
                         top_layers=4, bottom_layers=4, infill_fraction=0.2)


def box(x0, y0, z0, x1, y1, z1) -> m3d.Manifold:
    return m3d.Manifold.cube([x1 - x0, y1 - y0, z1 - z0]).translate([x0, y0, z0])


# --------------------------------------------------------------------------- overhangs
def wedge(theta_deg: float, width: float = 20.0, length: float = 30.0) -> m3d.Manifold:
    """A post on the bed carrying a wedge whose underside rises at ``theta_deg`` from the
    horizontal over ``width`` (x), ``length`` long (y); the rest is vertical or up-facing."""
    rise = width * math.tan(math.radians(theta_deg))
    section = m3d.CrossSection([[(0.0, 0.0), (5.0, 0.0), (5.0 + width, rise),
                                 (5.0 + width, rise + 5.0), (0.0, rise + 5.0)]])
    # extruded along z, then turned so the section's y is the print direction z
    return section.extrude(length).rotate([90.0, 0.0, 0.0])


@pytest.mark.parametrize("theta_deg, needs_support",
                         [(30.0, True), (60.0, False), (44.0, True), (46.0, False)])
def test_overhang_wedge_against_closed_form(theta_deg, needs_support):
    width, length = 20.0, 30.0
    mesh = to_trimesh(wedge(theta_deg, width, length))
    area = pr.overhang_area_mm2(mesh)
    # the underside is width / cos(theta) wide: its normal is theta from -z
    underside = length * width / math.cos(math.radians(theta_deg))
    assert area == pytest.approx(underside if needs_support else 0.0, abs=1e-6)


def test_bed_faces_and_vertical_walls_need_no_support_but_bridges_do():
    assert pr.overhang_area_mm2(to_trimesh(box(0, 0, 0, 10, 20, 30))) == pytest.approx(0.0)
    # a T: 10 x 10 column, a 30 x 10 x 5 top: two 10 x 10 horizontal undersides above the bed
    tee = box(10, 0, 0, 20, 10, 20) + box(0, 0, 20, 30, 10, 25)
    assert pr.overhang_area_mm2(to_trimesh(tee)) == pytest.approx(200.0, rel=1e-9)
    # the threshold is a named constant: at 10 deg from -z the same wedge needs none
    assert pr.overhang_area_mm2(to_trimesh(wedge(30.0)), angle_deg=10.0) == 0.0


# --------------------------------------------------------------------------- bed
def test_a_part_larger_than_the_bed_fails_and_one_fits_turned():
    printer = Printer(name="narrow", bed_m=(0.220, 0.250, 0.200), nozzle_m=0.4e-3,
                      filament_diameter_m=1.75e-3, print_speed_m_s=0.06, margin_m=0.005)
    long_x = np.array([[0, 0, 0], [230.0, 100.0, 10.0]])      # usable 210 x 240 x 200
    fit = pr.bed_fit(long_x, printer)
    assert fit.fits and fit.turned
    assert fit.size_mm == pytest.approx((230.0, 100.0, 10.0))
    assert fit.usable_mm == pytest.approx((210.0, 240.0, 200.0))
    assert not pr.bed_fit(np.array([[0, 0, 0], [230.0, 230.0, 10.0]]), printer).fits
    assert not pr.bed_fit(np.array([[0, 0, 0], [50.0, 50.0, 201.0]]), printer).fits
    straight = pr.bed_fit(np.array([[-5, -5, 0], [205.0, 100.0, 200.0]]), printer)
    assert straight.fits and not straight.turned          # exactly the usable width fits
    assert not pr.bed_fit(np.array([[0, 0, 0], [211.0, 241.0, 5.0]]), printer).fits


# --------------------------------------------------------------------------- walls
def u_part(left: float, right: float) -> m3d.Manifold:
    """A 30 x 20 x 3 base with two 12 mm high walls along y: ``left`` thick at x = 0 and
    ``right`` thick at x = 30 (mm)."""
    return (box(0, 0, 0, 30, 20, 3) + box(0, 0, 3, left, 20, 15)
            + box(30 - right, 0, 3, 30, 20, 15))


def test_a_half_millimetre_wall_is_found_where_it_is_and_a_2mm_one_is_not():
    walls = pr.wall_thickness(to_trimesh(u_part(0.5, 2.0)), SETTINGS)
    assert walls.side_limit_mm == pytest.approx(2 * 0.45)
    assert walls.thin, "the 0.5 mm wall was not found"
    assert walls.thinnest_mm == pytest.approx(0.5, abs=1e-6)
    for t in walls.thin:
        x, y, z = t.location_mm
        assert t.kind is pr.WallKind.SIDE
        assert t.thickness_mm == pytest.approx(0.5, abs=1e-6)
        assert x == pytest.approx(0.25, abs=1e-6)                # the middle of the wall
        assert 0 <= y <= 20 and 3 <= z <= 15
    # the reported places are distinct
    locs = np.array([t.location_mm for t in walls.thin])
    d = np.linalg.norm(locs[:, None] - locs[None], axis=2) + np.eye(len(locs)) * 1e9
    assert d.min() >= pr.THIN_CLUSTER_MM
    # both walls 2 mm: nothing is thin, and the thinnest wall is 2 mm
    thick = pr.wall_thickness(to_trimesh(u_part(2.0, 2.0)), SETTINGS)
    assert thick.thin == ()
    assert thick.thinnest_mm == pytest.approx(2.0, abs=1e-6)


def test_a_stored_wall_check_is_read_back_exactly_and_keyed_by_mesh_and_settings(
        tmp_path, monkeypatch):
    """The wall check of a mesh is written to the store and read back equal (thin places,
    kinds, floats); the same mesh and settings cast no ray again, another mesh or line width
    is another entry, and a store that holds nothing (--no-cache) writes nothing."""
    mesh = to_trimesh(u_part(0.5, 2.0))
    stl = mesh.export(file_type="stl")
    store = Store(pr.WALLS_KIND, tmp_path)
    first = pr.stored_walls(stl, mesh, SETTINGS, store)
    assert first == pr.wall_thickness(mesh, SETTINGS) and first.thin
    assert pr.walls_of(json.loads(json.dumps(pr.walls_document(first)))) == first
    assert len(list((tmp_path / pr.WALLS_KIND).glob("*.json"))) == 1

    def no_rays(*a, **k):
        raise AssertionError("the rays were cast again")
    monkeypatch.setattr(pr, "wall_thickness", no_rays)
    assert pr.stored_walls(stl, mesh, SETTINGS, store) == first
    wider = PrintSettings(perimeters=3, line_width_m=0.6e-3, layer_height_m=0.2e-3,
                          top_layers=4, bottom_layers=4, infill_fraction=0.2)
    other = to_trimesh(u_part(2.0, 2.0))
    for m, st in ((mesh, wider), (other, SETTINGS)):
        assert pr.walls_key(m.export(file_type="stl"), st) != pr.walls_key(stl, SETTINGS)
        with pytest.raises(AssertionError, match="cast again"):
            pr.stored_walls(m.export(file_type="stl"), m, st, store)
    monkeypatch.undo()
    nothing = Store(pr.WALLS_KIND, None)
    assert pr.stored_walls(stl, mesh, SETTINGS, nothing) == first
    assert len(list((tmp_path / pr.WALLS_KIND).glob("*.json"))) == 1
    # a torn entry is a miss: computed again, the same
    entry = next((tmp_path / pr.WALLS_KIND).glob("*.json"))
    entry.write_text('{"thin": [')
    assert pr.stored_walls(stl, mesh, SETTINGS, store) == first


def test_the_design_printability_reads_its_wall_checks_after_a_mass_edit(built, tmp_path,
                                                                         monkeypatch):
    """The default design's printability, then the same parts with other masses: the
    wall checks come from the store (no ray cast), the filament follows the new mass."""
    monkeypatch.setenv("PDW_CACHE_DIR", str(tmp_path))
    first = pr.printability(built)
    monkeypatch.setattr(pr, "wall_thickness", lambda *a, **k: pytest.fail("rays cast"))
    again = pr.printability(built)
    assert again == first
    heavier = {n: dataclasses.replace(
        b, fdm=dataclasses.replace(b.fdm, props=dataclasses.replace(
            b.fdm.props, mass_kg=2 * b.fdm.props.mass_kg))) for n, b in built.parts.items()}
    edited = pr.printability(dataclasses.replace(built, parts=heavier))
    assert all(edited[n].walls == first[n].walls for n in first)
    assert all(edited[n].filament.mass_kg == pytest.approx(2 * first[n].filament.mass_kg)
               for n in first)


def test_a_spacer_at_the_generators_minimum_wall_is_thinner_than_two_lines():
    # parts/fits.py allows 0.8 mm walls (two 0.4 mm lines); two 0.45 mm lines need 0.9 mm
    params = GENERATORS["spacer"].params_type(inner_diameter_mm=6.0, length_mm=10.0,
                                              outer_diameter_mm=6.0 + SHAFT_CLEARANCE_MM
                                              + 2 * MIN_WALL_MM + 0.02)
    walls = pr.wall_thickness(to_trimesh(build_part("spacer", params)), SETTINGS)
    assert walls.thin and all(t.kind is pr.WallKind.SIDE for t in walls.thin)
    r_bore, r_out = (6.0 + SHAFT_CLEARANCE_MM) / 2, params.outer_diameter_mm / 2
    for t in walls.thin:          # the 0.81 mm tube wall (faceted), midway between its faces
        assert t.thickness_mm == pytest.approx(MIN_WALL_MM + 0.01, abs=0.01)
        assert math.hypot(*t.location_mm[:2]) == pytest.approx((r_bore + r_out) / 2, abs=0.02)


def test_a_skin_thinner_than_a_layer_is_thin_and_the_rays_are_deterministic():
    # a 0.1 mm plate on a post: thinner than one 0.2 mm layer
    plate = box(0, 0, 0, 5, 5, 10) + box(-20, -20, 10, 25, 25, 10.1)
    walls = pr.wall_thickness(to_trimesh(plate), SETTINGS)
    skins = [t for t in walls.thin if t.kind is pr.WallKind.SKIN]
    assert skins and all(t.thickness_mm == pytest.approx(0.1, abs=1e-6) for t in skins)
    assert all(t.location_mm[2] == pytest.approx(10.05, abs=1e-6) for t in skins)
    assert pr.wall_thickness(to_trimesh(plate), SETTINGS) == walls


def test_first_hit_against_a_hand_made_triangle():
    tri = np.array([[[0.0, 0.0, 5.0], [10.0, 0.0, 5.0], [0.0, 10.0, 5.0]]])
    origins = np.array([[1.0, 1.0, 0.0], [9.0, 9.0, 0.0], [1.0, 1.0, 6.0]])
    up = np.array([[0.0, 0.0, 1.0]] * 3)
    t, idx = pr.first_hit(origins, up, tri)
    assert t[0] == pytest.approx(5.0) and idx[0] == 0
    assert math.isinf(t[1]) and idx[1] == -1          # outside the triangle
    assert math.isinf(t[2]) and idx[2] == -1          # behind the ray
    t, _ = pr.first_hit(origins, up, tri, max_distance=4.0)
    assert math.isinf(t[0])                           # beyond max_distance


# --------------------------------------------------------------------------- filament
def test_filament_length_and_rough_time_against_closed_form():
    f = pr.filament_use(10e-3, 1270.0, DEFAULT_PRINTER, SETTINGS)
    volume_mm3 = 10.0 / 1.270 * 1000.0                     # 10 g at 1.27 g/cm^3
    area_mm2 = math.pi * 1.75 ** 2 / 4
    assert f.volume_m3 * 1e9 == pytest.approx(volume_mm3, rel=1e-12)
    assert f.length_m * 1e3 == pytest.approx(volume_mm3 / area_mm2, rel=1e-12)   # 3.27 m
    assert f.rough_time_s == pytest.approx(volume_mm3 / (0.45 * 0.2 * 60.0), rel=1e-12)
    assert f.times(3).length_m == pytest.approx(3 * f.length_m)


# --------------------------------------------------------------------------- the design
def test_every_part_of_the_default_design(built):
    results = pr.printability(built)
    assert set(results) == set(built.bom.printed)
    assert pr.not_fitting(results) == []
    spacer = built.bom.printed["spacer_id6_l10"].params
    wall = (spacer.outer_diameter_mm - spacer.inner_diameter_mm - SHAFT_CLEARANCE_MM) / 2
    assert results["spacer_id6_l10"].walls.thinnest_mm == pytest.approx(wall, abs=0.02)
    assert results["spacer_id6_l10"].overhang_mm2 == pytest.approx(0.0)
    r = results["foot_outer"]
    assert r.quantity == built.bom.printed["foot_outer"].quantity
    assert r.filament.mass_kg == pytest.approx(built.parts["foot_outer"].fdm.props.mass_kg)
    doc = pr.printability_document(results, built.bom.printer)
    json.dumps(doc, allow_nan=False)
    assert doc["filament_total"]["mass_g"] == pytest.approx(
        sum(x.total.mass_kg for x in results.values()) * 1e3, rel=1e-5)


# --------------------------------------------------------------------------- printer of the BOM
def _copy(tmp_path: Path) -> Path:
    d = tmp_path / "bom"
    shutil.copytree(BOM, d)
    return d


def _edit(d: Path, old: str, new: str) -> int:
    path = d / "printed.yaml"
    text = path.read_text()
    assert old in text, old
    line = text[: text.index(old)].count("\n") + 1
    path.write_text(text.replace(old, new, 1))
    return line


def _one_problem(d: Path, *must: str) -> str:
    with pytest.raises(ValidationError) as exc:
        load_bom(d)
    hits = [p for p in exc.value.problems if all(m in p for m in must)]
    assert len(hits) == 1, (must, exc.value.problems)
    return hits[0]


def test_the_printer_of_the_bom_in_si():
    p = load_bom(BOM).printer
    assert p.bed_m == pytest.approx((0.220, 0.220, 0.250))
    assert p.nozzle_m == pytest.approx(0.4e-3)
    assert p.filament_diameter_m == pytest.approx(1.75e-3)
    assert p.print_speed_m_s == pytest.approx(0.060)
    assert p.margin_m == pytest.approx(0.005)


def test_no_printer_declared_gives_the_default(tmp_path):
    d = _copy(tmp_path)
    text = (d / "printed.yaml").read_text()
    start, end = text.index("printer:\n"), text.index("print_profiles:")
    (d / "printed.yaml").write_text(text[:start] + text[end:])
    assert load_bom(d).printer == DEFAULT_PRINTER


@pytest.mark.parametrize("old, new, key, phrase", [
    ("  nozzle_mm: 0.4\n", "  nozle_mm: 0.4\n", "printer.nozle_mm", "did you mean 'nozzle_mm'"),
    ("  nozzle_mm: 0.4\n", "  nozzle_mm: .nan\n", "printer.nozzle_mm", "finite number"),
    ("  print_speed_mm_s: 60\n", "  print_speed_mm_s: 0\n", "printer.print_speed_mm_s",
     "(0, 1000]"),
    ("  bed_mm: [220, 220, 250]\n", "  bed_mm: [220, 220]\n", "printer.bed_mm",
     "list of 3 finite numbers"),
    ("  bed_mm: [220, 220, 250]\n", "  bed_mm: [220, -220, 250]\n", "printer.bed_mm", "> 0"),
    ("  filament_diameter_mm: 1.75\n", "  filament_diameter_mm: 1.75\n  margin_mm: 110\n",
     "printer.margin_mm", "[0, 100]"),
    ("  filament_diameter_mm: 1.75\n", "  filament_diameter_mm: 175\n",
     "printer.filament_diameter_mm", "(0, 5]"),
])
def test_bad_printer_declarations_are_named(tmp_path, old, new, key, phrase):
    d = _copy(tmp_path)
    line = _edit(d, old, new)
    if "margin_mm" in new:
        line += 1
    msg = _one_problem(d, f"printed.yaml:{line}:", key)
    assert phrase in msg, msg


def test_a_margin_leaving_no_bed_is_named(tmp_path):
    d = _copy(tmp_path)
    _edit(d, "  bed_mm: [220, 220, 250]\n", "  bed_mm: [150, 220, 250]\n")
    line = _edit(d, "  filament_diameter_mm: 1.75\n",
                 "  filament_diameter_mm: 1.75\n  margin_mm: 80\n") + 1
    msg = _one_problem(d, f"printed.yaml:{line}:", "printer.margin_mm")
    assert "twice the margin" in msg and "150 x 220" in msg


def test_a_line_width_the_nozzle_cannot_lay_is_named(tmp_path):
    d = _copy(tmp_path)
    _edit(d, "  nozzle_mm: 0.4\n", "  nozzle_mm: 0.2\n")
    text = (d / "printed.yaml").read_text()
    at = text.index("  petg_structural:")
    line = text[:text.index("    line_width_mm: 0.45", at)].count("\n") + 1
    msg = _one_problem(d, f"printed.yaml:{line}:", "print_profiles.petg_structural.line_width_mm")
    assert "[0.15, 0.4] mm" in msg and "0.2 mm nozzle" in msg


def test_a_printer_missing_a_key_is_named(tmp_path):
    d = _copy(tmp_path)
    line = _edit(d, "printer:\n", "printer:\n")
    _edit(d, "  nozzle_mm: 0.4\n", "")
    msg = _one_problem(d, f"printed.yaml:{line}:", "printer")
    assert "missing key 'nozzle_mm'" in msg


def test_a_printer_that_is_not_a_mapping_is_named(tmp_path):
    d = _copy(tmp_path)
    text = (d / "printed.yaml").read_text()
    start, end = text.index("printer:\n"), text.index("print_profiles:")
    (d / "printed.yaml").write_text(text[:start] + "printer: prusa\n\n" + text[end:])
    line = text[:start].count("\n") + 1
    msg = _one_problem(d, f"printed.yaml:{line}:", "printer")
    assert "expected a printer mapping" in msg


# --------------------------------------------------------------------------- pdw print
def test_pdw_print_json(capsys, tmp_path):
    assert main(["print", "--json", "--out", str(tmp_path / "out")]) == 0
    captured = capsys.readouterr()
    doc = json.loads(captured.out)
    assert doc["not_fitting"] == []
    assert set(doc["parts"]) == set(load_bom(BOM).printed)
    assert doc["printer"]["bed_mm"] == [220, 220, 250]
    assert sum(len(v) for v in doc["plates"].values()) == sum(
        p["quantity"] for p in doc["parts"].values())
    assert "missing or differ" in captured.err           # nothing in the new --out yet


def test_pdw_print_exits_1_naming_a_part_too_large_for_the_bed(capsys, tmp_path):
    d = _copy(tmp_path)
    _edit(d, "  bed_mm: [220, 220, 250]\n", "  bed_mm: [100, 100, 250]\n")
    assert main(["print", "--bom", str(d), "--out", str(tmp_path / "out")]) == 1
    captured = capsys.readouterr()
    assert "part 'foot_outer'" in captured.err and "does not fit the bed" in captured.err
    assert "part 'spacer_id6_l10'" not in captured.err
    assert "foot_outer" in captured.out and " NO " in captured.out
