"""3MF plates (pipeline.fabrication.threemf): read back with trimesh, every copy on the bed
without overlap, both slicers' per-object settings equal to the BOM's profile, the same
bytes on every call, and plates split when a bed is full."""

from __future__ import annotations

import io
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
import trimesh

from pipeline.design.bom import Printer, PrintSettings
from pipeline.fabrication import threemf as t3
from pipeline.fabrication.printability import mesh_from_stl

PRINTER = Printer(name="test", bed_m=(0.220, 0.220, 0.250), nozzle_m=0.4e-3,
                  filament_diameter_m=1.75e-3, print_speed_m_s=0.06, margin_m=0.005)


@pytest.fixture(scope="module")
def files(built):
    return t3.threemf_files(built)


def _profile_of(path: str) -> str:
    stem = path.removeprefix("print/").removesuffix(".3mf")
    base, _, number = stem.rpartition("-")
    return base if number.isdigit() else stem


def _copies_by_profile(built) -> dict[str, int]:
    out: dict[str, int] = {}
    for name, part in built.bom.printed.items():
        out[part.print_profile] = out.get(part.print_profile, 0) + part.quantity
    return out


def test_every_copy_of_every_profile_is_read_back_by_trimesh(built, files):
    assert all(p.startswith("print/") and p.endswith(".3mf") for p in files)
    read: dict[str, int] = {}
    names: set[str] = set()
    for path, data in files.items():
        scene = trimesh.load(io.BytesIO(data), file_type="3mf")
        nodes = scene.graph.nodes_geometry
        read[_profile_of(path)] = read.get(_profile_of(path), 0) + len(nodes)
        boxes = []
        for node in nodes:
            transform, geometry = scene.graph[node]
            mesh = scene.geometry[geometry].copy().apply_transform(transform)
            names.add(geometry)
            part = geometry.rsplit("-", 1)[0]
            # the copy is the part's mesh, moved and maybe turned: same volume, on the bed
            assert mesh.volume == pytest.approx(
                mesh_from_stl(built.parts[part].stl).volume, rel=1e-6)
            lo, hi = mesh.bounds
            assert lo[2] == pytest.approx(0.0, abs=1e-4)
            assert np.all(lo[:2] >= 5.0 - 1e-4) and np.all(hi[:2] <= 215.0 + 1e-4)
            assert hi[2] <= 250.0
            boxes.append((lo, hi))
        for i in range(len(boxes)):                # no two copies' boxes overlap
            for j in range(i):
                (a0, a1), (b0, b1) = boxes[i], boxes[j]
                apart = np.any((a1[:2] + t3.GAP_MM - 1e-4 <= b0[:2])
                               | (b1[:2] + t3.GAP_MM - 1e-4 <= a0[:2]))
                assert apart, (path, i, j)
    assert read == _copies_by_profile(built)
    want = {f"{n}-{k}" for n, p in built.bom.printed.items() for k in range(1, p.quantity + 1)}
    assert names == want


def _settings(root: ET.Element, with_type: bool) -> dict[str, dict[str, str]]:
    out = {}
    for obj in root.findall("object"):
        meta = {m.get("key"): m.get("value") for m in obj.findall("metadata")
                if not with_type or m.get("type") == "object"}
        out[meta.pop("name")] = meta
    return out


def _profile_from_prusa(d: dict[str, str]) -> PrintSettings:
    w = float(d["extrusion_width"]) * 1e-3
    assert float(d["perimeter_extrusion_width"]) * 1e-3 == pytest.approx(w)
    assert float(d["external_perimeter_extrusion_width"]) * 1e-3 == pytest.approx(w)
    assert d["top_solid_min_thickness"] == d["bottom_solid_min_thickness"] == "0"
    return PrintSettings(perimeters=int(d["perimeters"]), line_width_m=w,
                         layer_height_m=float(d["layer_height"]) * 1e-3,
                         top_layers=int(d["top_solid_layers"]),
                         bottom_layers=int(d["bottom_solid_layers"]),
                         infill_fraction=float(d["fill_density"].rstrip("%")) / 100)


def _profile_from_orca(d: dict[str, str]) -> PrintSettings:
    w = float(d["line_width"]) * 1e-3
    assert float(d["outer_wall_line_width"]) * 1e-3 == pytest.approx(w)
    assert float(d["inner_wall_line_width"]) * 1e-3 == pytest.approx(w)
    assert d["top_shell_thickness"] == d["bottom_shell_thickness"] == "0"
    return PrintSettings(perimeters=int(d["wall_loops"]), line_width_m=w,
                         layer_height_m=float(d["layer_height"]) * 1e-3,
                         top_layers=int(d["top_shell_layers"]),
                         bottom_layers=int(d["bottom_shell_layers"]),
                         infill_fraction=float(d["sparse_infill_density"].rstrip("%")) / 100)


def _same(a: PrintSettings, b: PrintSettings) -> bool:
    return (a.perimeters, a.top_layers, a.bottom_layers) == (b.perimeters, b.top_layers,
                                                             b.bottom_layers) and np.allclose(
        [a.line_width_m, a.layer_height_m, a.infill_fraction],
        [b.line_width_m, b.layer_height_m, b.infill_fraction], rtol=1e-9, atol=0)


def test_both_slicers_settings_are_the_profile_of_the_bom(built, files):
    seen = 0
    for path, data in files.items():
        z = zipfile.ZipFile(io.BytesIO(data))
        model = ET.fromstring(z.read(t3.MODEL_FILE))
        ns = {"m": t3.CORE_NS}
        objects = {o.get("id"): o for o in model.findall("m:resources/m:object", ns)}
        prusa_root = ET.fromstring(z.read(t3.PRUSA_CONFIG_FILE))
        orca_root = ET.fromstring(z.read(t3.ORCA_CONFIG_FILE))
        prusa, orca = _settings(prusa_root, True), _settings(orca_root, False)
        assert set(prusa) == set(orca) == {o.get("name") for o in objects.values()}
        for obj in prusa_root.findall("object"):      # ids and triangle ranges of the model
            mesh_obj = objects[obj.get("id")]
            n = len(mesh_obj.findall("m:mesh/m:triangles/m:triangle", ns))
            (vol,) = obj.findall("volume")
            assert (vol.get("firstid"), vol.get("lastid")) == ("0", str(n - 1))
        for obj in orca_root.findall("object"):       # each part is the object's own mesh
            (part,) = obj.findall("part")
            assert part.get("id") == obj.get("id") and part.get("subtype") == "normal_part"
        for name in prusa:
            want = built.bom.printed[name.rsplit("-", 1)[0]].print
            assert _same(_profile_from_prusa(prusa[name]), want), (path, name)
            assert _same(_profile_from_orca(orca[name]), want), (path, name)
            seen += 1
    assert seen == sum(p.quantity for p in built.bom.printed.values())


def test_the_same_design_gives_the_same_bytes(built, files):
    again = t3.threemf_files(built)
    assert again == files
    for data in files.values():
        z = zipfile.ZipFile(io.BytesIO(data))
        assert [i.filename for i in z.infolist()] == [
            t3.CONTENT_TYPES_FILE, t3.RELS_FILE, t3.MODEL_FILE, t3.PRUSA_CONFIG_FILE,
            t3.ORCA_CONFIG_FILE]
        assert {i.date_time for i in z.infolist()} == {t3.ZIP_DATE_TIME}


# --------------------------------------------------------------------------- packing
def _bounds(x: float, y: float, z: float = 10.0) -> np.ndarray:
    return np.array([[-x / 2, 0.0, 0.0], [x / 2, y, z]])


def test_copies_overflowing_a_bed_go_to_numbered_plates():
    # 100 x 100 footprints: two fit in a 210 mm row, two rows a bed: 4 a plate
    plates = t3.pack("p", {"block": (_bounds(100, 100), 9)}, PRINTER)
    assert [len(p.copies) for p in plates] == [4, 4, 1]
    assert [p.number for p in plates] == [1, 2, 3]
    assert [t3.plate_path("p", p.number, len(plates)) for p in plates] == [
        "print/p-1.3mf", "print/p-2.3mf", "print/p-3.3mf"]
    assert t3.plate_path("p", 1, 1) == "print/p.3mf"
    assert t3.plate_path("foot:inline", 1, 1) == "print/foot-inline.3mf"
    first = plates[0].copies
    assert [c.translation_mm[:2] for c in first] == [(55.0, 5.0), (159.0, 5.0), (55.0, 109.0),
                                                     (159.0, 109.0)]


def test_a_part_is_turned_to_lie_along_x_and_the_transform_says_so():
    (plate,) = t3.pack("p", {"long": (np.array([[0, 0, 0], [20.0, 150.0, 5.0]]), 1)}, PRINTER)
    (c,) = plate.copies
    assert c.turned
    # (x, y, z) -> (-y, x, z), then moved so the box starts at the margin: x' = -y + 155
    assert t3.transform_text(c) == "0 1 0 -1 0 0 0 0 1 155 5 0"
    mesh = trimesh.creation.box(bounds=[[0, 0, 0], [20.0, 150.0, 5.0]])
    mesh.apply_transform(np.vstack([np.column_stack([c.rotation, c.translation_mm]),
                                    [0, 0, 0, 1]]))
    np.testing.assert_allclose(mesh.bounds, [[5, 5, 0], [155, 25, 5]], atol=1e-9)


def test_a_part_larger_than_the_bed_is_an_error_naming_it():
    with pytest.raises(t3.ThreeMFError, match="part 'huge'.*does not fit the bed"):
        t3.pack("p", {"huge": (_bounds(230, 230), 1)}, PRINTER)
