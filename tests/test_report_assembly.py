"""The report's assembly section: the committed viewer bundle is the one its manifest and
lock file name, the page requests nothing, the section renders its GLB, picture and
tables (and says why when there is no model), the drawing's decimation and GLB reader."""

from __future__ import annotations

import base64
import hashlib
import json
import re
from html import unescape

import numpy as np
import pytest
import trimesh

from pipeline.report import assembly_view
from pipeline.report.inputs import AssemblyInputs, NotAvailable, ReportTable
from pipeline.report.plots import assembly_figure, decimate, glb_triangles
from pipeline.report.render import assembly_page
from pipeline.report.sections import assembly

URL = re.compile(r"https?://[^\s\"'<>)]*", re.I)


def _box_glb() -> bytes:
    """Two boxes as named nodes with the assembly extras (glTF frame, metres)."""
    scene = trimesh.Scene()
    for k, (name, seg) in enumerate((("outer_thigh/piece", "outer_thigh"),
                                     ("hip/axle", "hip"))):
        box = trimesh.creation.box((0.02, 0.1, 0.03))
        T = np.eye(4)
        T[0, 3] = 0.05 * k
        scene.add_geometry(box, node_name=name, geom_name=name, transform=T,
                           metadata={"part": name.split("/")[1], "mass_g": 12.5 + k,
                                     "mass_source": "estimate", "segment": seg})
    return scene.export(file_type="glb")


TABLE = ReportTable("interference", "Interference pairs",
                    ("part A", "part B", "overlap [mm3]", "ok"),
                    ({"part A": "a|b", "part B": "<c>", "overlap [mm3]": 1.2345678,
                      "ok": False},), note="between parts of different segments")


def test_bundle_matches_manifest_and_lock():
    data = assembly_view.BUNDLE_FILE.read_bytes()
    m = assembly_view.manifest()
    assert hashlib.sha256(data).hexdigest() == m["sha256"] and len(data) == m["bytes"]
    lock = json.loads((assembly_view.VIEWER_DIR / "package-lock.json").read_text())
    pkg = json.loads((assembly_view.VIEWER_DIR / "package.json").read_text())
    assert lock["packages"]["node_modules/three"]["version"] == m["three"] \
        == pkg["dependencies"]["three"]
    assert lock["packages"]["node_modules/esbuild"]["version"] == m["esbuild"] \
        == pkg["devDependencies"]["esbuild"]
    assert assembly_view.bundle_js().startswith("(()=>{")


def test_bundle_mismatch_is_refused(tmp_path, monkeypatch):
    bad = tmp_path / "viewer.bundle.js"
    bad.write_bytes(assembly_view.BUNDLE_FILE.read_bytes() + b"\n")
    monkeypatch.setattr(assembly_view, "BUNDLE_FILE", bad)
    with pytest.raises(assembly_view.ViewerBundleError, match="make viewer"):
        assembly_view.bundle_js()


def test_page_holds_no_request():
    glb = _box_glb()
    data, figs = assembly.section(AssemblyInputs(glb, "test pose", (TABLE,)))
    html = assembly_page(data, figs)
    # the only URIs are namespace identifiers of the bundle, never fetched
    assert set(URL.findall(html)) <= set(assembly_view.NAMESPACE_URIS)
    assert not re.search(r'(src|href)="(?!data:|#)', html)
    csp = re.search(r'<meta http-equiv="Content-Security-Policy" content="([^"]+)">', html)
    assert csp and unescape(csp.group(1)) == assembly_view.CSP
    assert assembly_view.CSP.startswith("default-src 'none';")
    # the GLB is embedded as it was given, next to the viewer it feeds
    m = re.search(r'<script type="application/x-pdw-glb-base64" data-viewer="([^"]+)">'
                  r'([^<]+)</script>', html)
    assert m and base64.b64decode(m.group(2)) == glb and f'id="{m.group(1)}"' in html
    # tables: escaped text, formatted numbers
    assert 'id="assembly-interference"' in html and "&lt;c&gt;" in html
    assert '<td class="n">1.235</td>' in html and "<td>no</td>" in html


def test_section_without_model_says_why_and_keeps_tables():
    data, figs = assembly.section(AssemblyInputs(NotAvailable("no pose computed"),
                                                 tables=(TABLE,)))
    assert not data["available"] and figs == {}
    assert data["status"] == "not available: no pose computed"
    assert data["tables"][0]["rows"] == [["a|b", "<c>", 1.2345678, False]]
    html = assembly_page(data, figs)
    assert "x-pdw-glb-base64" not in html and "assembly-interference" in html
    bad, _ = assembly.section(AssemblyInputs(b"not a glb"))
    assert not bad["available"] and "unreadable" in bad["status"]


def test_glb_nodes_and_triangles():
    glb = _box_glb()
    nodes = assembly.glb_nodes(glb)
    assert [n["name"] for n in nodes] == ["outer_thigh/piece", "hip/axle"]
    assert nodes[0]["extras"] == {"part": "piece", "mass_g": 12.5, "mass_source": "estimate",
                                  "segment": "outer_thigh"}
    tris = {name: (seg, t) for name, seg, t in glb_triangles(glb)}
    seg, t = tris["hip/axle"]
    assert seg == "hip" and t.shape == (12, 3, 3)
    lo, hi = t.reshape(-1, 3).min(axis=0), t.reshape(-1, 3).max(axis=0)
    np.testing.assert_allclose(lo, [0.04, -0.05, -0.015], atol=1e-7)
    np.testing.assert_allclose(hi, [0.06, 0.05, 0.015], atol=1e-7)
    with pytest.raises(ValueError, match="GLB"):
        assembly.glb_nodes(b"glTF\x01\x00\x00\x00" + bytes(12))


def test_decimate():
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=10.0)
    tri = sphere.vertices[sphere.faces]
    assert decimate(tri, 0.0) is tri
    fine = decimate(tri, 0.01)           # cells far below the edge length: nothing merges
    assert len(fine) == len(tri)
    coarse = decimate(tri, 4.0)
    assert 0 < len(coarse) < len(tri) / 4
    # every kept vertex is a cell centre within half a cell diagonal of the surface
    r = np.linalg.norm(coarse.reshape(-1, 3), axis=1)
    assert np.all(np.abs(r - 10.0) <= 0.5 * 4.0 * np.sqrt(3) + 1e-9)
    assert np.array_equal(decimate(tri, 4.0), coarse)


def test_assembly_figure_is_deterministic_png():
    glb = _box_glb()
    png = assembly_figure(glb)
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and png == assembly_figure(glb)
