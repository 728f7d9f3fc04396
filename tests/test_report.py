"""The design report renders the typed results of the other stages: its numbers equal the
pipeline's, a BOM change shows up in "what changed", missing inputs degrade to "not
available", it computes nothing itself, its verdict is ``pdw check``'s, and the same
inputs give byte-identical files."""

from __future__ import annotations

import json
import math
import pickle
import re
import shutil
from pathlib import Path
from types import MappingProxyType

import matplotlib.pyplot as plt
import pytest

from pipeline.cli import main
from pipeline.design import build as build_module
from pipeline.design.bom import load_bom
from pipeline.report.inputs import (NotAvailable, Provenance, ReportInputs, read_previous,
                                    read_stress)
from pipeline.report.plots import png_bytes
from pipeline.report.render import HTML_FILE, MD_FILE, collect, render, write_report
from pipeline.report.sections.changes import diff_values
from pipeline.stability.envelope import (STRESS_NOT_CHECKED, CheckReport, FirstHit, StoredMaps,
                                         check_design, stored_maps, stress_row)
from pipeline.stability.maps import KneedSpec, MapCache, MapOptions
from pipeline.stability.sweep import gait_sweep

REPO = Path(__file__).resolve().parents[1]
COMMITTED_MAPS = REPO / "generated" / "maps"
PROVENANCE = Provenance((("bom", "0" * 64),), "1" * 64, {"python": "3"}, {"gate": "test"})


@pytest.fixture(scope="module")
def check(built) -> CheckReport:
    """The gate of the default design for the k margin only, from the committed k map."""
    return check_design(built.walker, built.bom.targets, options=MapOptions(),
                        cache=FirstHit(StoredMaps(COMMITTED_MAPS / "maps.json")), only=["k"],
                        stress=stress_row("min SF 2.54 (outer_knee_shaft)", ">= 2", True))


@pytest.fixture(scope="module")
def sweep(built):
    """The design's gait at 2 deg spacing (0.5 deg on the required inclines), short walks."""
    return gait_sweep(built.walker, built.bom.targets, 2.0, walk_steps=2)


def _inputs(design, check, out: Path, **kw) -> ReportInputs:
    kw.setdefault("maps", stored_maps(design.walker, design.bom.targets, MapOptions(),
                                      MapCache(None), out / "maps"))
    kw.setdefault("sweep", NotAvailable("gait section disabled (--no-gait)"))
    kw.setdefault("comparison", NotAvailable("no compare3d.json (run `pdw compare3d`)"))
    kw.setdefault("stress", read_stress(out))
    kw.setdefault("previous", read_previous(out))
    kw.setdefault("thumbnails", False)
    return ReportInputs(design=design, check=check, provenance=PROVENANCE, **kw)


def _md_table_row(md: str, first_cell: str) -> list[str]:
    """The cells of the Markdown table row whose first cell is ``first_cell`` (``\\|`` is
    a pipe inside a cell)."""
    for line in md.splitlines():
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip().strip("|"))]
        if line.startswith("|") and cells[0] == first_cell:
            return cells
    raise AssertionError(f"no table row {first_cell!r}")


def _failed_in_md(md: str) -> list[str]:
    """The criteria named in the report's "Failed criteria" list."""
    return re.findall(r"^- FAIL (.+?): ", md, flags=re.M)


@pytest.mark.slow
def test_numbers_equal_the_pipeline(built, check, tmp_path):
    rep = write_report(_inputs(built, check, tmp_path), tmp_path)
    d = rep.data
    w = built.walker
    rows = {x["name"]: x for x in d["params"]["rows"]}
    for leg in ("outer", "inner"):
        for name in ("m_U", "I_U", "l_U", "m_B", "I_B", "l_B", "l_BX"):
            assert rows[name][leg] == pytest.approx(getattr(w.leg(leg), name), rel=1e-8)
    # Table 3-2 nominal (bom/targets.yaml) and the deviation in % and units
    assert rows["m_U"]["nominal"] == 0.42 and rows["l_BX"]["range"] == [0.0167, 0.0287]
    mu = w.leg("outer").m_U
    assert rows["m_U"]["dev_outer"] == pytest.approx(mu - 0.42, rel=1e-8)
    assert rows["m_U"]["dev_pct_outer"] == pytest.approx(100 * (mu - 0.42) / 0.42, rel=1e-8)
    assert rows["m_U"]["mismatch"] == pytest.approx(mu - w.leg("inner").m_U, abs=1e-8)
    cells = _md_table_row(rep.md, "m_U")
    assert float(cells[4]) == pytest.approx(mu, rel=1e-4)
    # BOM: each bought line = catalogue/estimate unit mass x quantity from the BOM itself
    lines = {l["name"]: l for l in d["bom"]["lines"]}
    for name, b in built.bom.bought.items():
        assert lines[name]["total_g"] == pytest.approx(1e3 * b.mass_kg * b.quantity, rel=1e-8)
        assert lines[name]["source"] == b.mass_source.value
    assert d["bom"]["robot_g"] == pytest.approx(1e3 * built.total_mass_kg, rel=1e-8)
    assert sum(s["pct"] for s in d["bom"]["shares"]) == pytest.approx(100.0)
    assert sum(s["mass_g"] for s in d["bom"]["segments"]) == pytest.approx(d["bom"]["robot_g"])
    legs = {l["leg"]: l["mass_g"] for l in d["bom"]["legs"]}
    segs = {s.name.value: 1e3 * s.props.mass_kg for s in built.segments.values()}
    assert legs["outer"] == pytest.approx(segs["outer_thigh"] + segs["outer_shank"])
    # parts: correction factor only where weighed; modelled mass = the FDM prediction
    parts = {p["name"]: p for p in d["parts"]}
    for name, b in built.parts.items():
        assert parts[name]["modelled_g"] == pytest.approx(1e3 * b.fdm.predicted_mass_kg, rel=1e-7)
        assert (parts[name]["correction"] is None) == (b.fdm.weighed_mass_kg is None)
    # the locked-leg alignment is the gate's
    al = {a["leg"]: a for a in d["alignment"]}
    assert al["outer"]["offset_mm"] == 1e3 * check.alignments["outer"].offset_m
    for title in d["sections"].values():
        assert f"## {title}" in rep.md
        assert title in rep.html
    assert (tmp_path / MD_FILE).read_text() == rep.md


@pytest.mark.slow
def test_the_verdict_is_the_gates(built, check, tmp_path):
    """Every criterion row is the CheckReport's, in its order, with its words; the margin
    table is the gate's margins."""
    rep = render(collect(_inputs(built, check, tmp_path)))
    v = rep.data["verdict"]
    assert v["criteria"] == [c.to_dict() for c in check.criteria]
    assert v["envelope"] == "PASS" and v["stress"] == "PASS"
    assert [m["parameter"] for m in rep.data["maps"]["margins"]] == ["k"]
    assert rep.data["maps"]["margins"][0] == check.margins[0].to_dict()
    for c in check.criteria:
        assert _md_table_row(rep.md, c.name.replace("|", "\\|"))[1] == c.value.replace("|", "\\|")
    failing = CheckReport([*check.criteria[:1],
                           stress_row("min SF 1.2 (hip)", ">= 2", False, "hip SF 1.2")],
                          check.margins, alignments=check.alignments)
    rep = render(collect(_inputs(built, failing, tmp_path)))
    assert rep.data["verdict"]["stress"] == "FAIL"
    assert _failed_in_md(rep.md) == ["stress (fall load)"]


@pytest.mark.slow
def test_a_bom_change_shows_in_what_changed(built, check, tmp_path):
    out = tmp_path / "out"
    first = write_report(_inputs(built, check, out), out)
    assert not first.data["changes"]["available"]
    bom = tmp_path / "bom"
    shutil.copytree(REPO / "bom", bom)
    path = bom / "bought.yaml"
    text = path.read_text()
    m = re.search(r"(  hip_weight:\n(?:    .*\n)*?    mass_g: )([0-9.]+)", text)
    assert m, "hip_weight mass_g not found in bought.yaml"
    old_g = float(m.group(2))
    new_g = old_g + 25.0
    path.write_text(text[:m.start(2)] + f"{new_g:g}" + text[m.end(2):])
    heavier = built.rebuilt(load_bom(bom))
    second = write_report(_inputs(heavier, check, out), out)
    ch = second.data["changes"]
    assert ch["available"]
    rows = {r["quantity"]: r for r in ch["rows"]}
    row = rows["part hip_weight (one unit)"]
    assert row["old"] == pytest.approx(old_g / 1e3) and row["new"] == pytest.approx(new_g / 1e3)
    qty = heavier.bom.bought["hip_weight"].quantity
    assert rows["robot total"]["delta"] == pytest.approx(qty * 25.0 / 1e3, rel=1e-6)
    assert rows["M"]["delta"] == pytest.approx(qty * 25.0 / 1e3, rel=1e-6)
    assert "hip_weight (one unit)" in second.md and "hip_weight (one unit)" in second.html
    third = write_report(_inputs(heavier, check, out), out)
    assert third.data["changes"]["rows"] == []
    assert "Nothing changed" in third.md


def test_missing_inputs_say_not_available(built, tmp_path):
    no_stress = CheckReport([STRESS_NOT_CHECKED])
    rep = render(collect(_inputs(built, no_stress, tmp_path)))
    assert "not available: stress.json missing" in rep.md
    assert "not available: no previous report" in rep.md
    assert "not available: no cached map" in rep.md
    assert "not available: gait section disabled" in rep.md
    assert "not available: no compare3d.json" in rep.md
    assert rep.data["verdict"]["envelope"] == "UNKNOWN"   # no envelope criterion at all
    assert rep.data["verdict"]["stress"] == "UNKNOWN"
    (tmp_path / "stress.json").write_text('{"rows": [{"case": "x"}]}')
    bad = read_stress(tmp_path)
    assert isinstance(bad, NotAvailable) and "unreadable" in bad.reason


@pytest.mark.slow
def test_stale_map_is_shown_but_the_margins_are_the_gates(built, check, tmp_path):
    """A maps.json map computed for another design is shown, marked stale, with its figure;
    it gives no margin (the gate's margins come from fresh maps or bisection only)."""
    slopes = [math.radians(x) for x in (-1.0, -1.5, -2.5, -3.5, -4.0)]
    values = [10.0 + 0.5 * i for i in range(11)]          # d [N*m*s/rad]
    walks = [[v >= 11.5 for _ in slopes] for v in values]
    m = {"parameter": {"name": "d", "unit": "N*m*s/rad", "values": values, "design": 12.5,
                       "nominal": 26.0, "width": 20.0, "target_range": [16.0, 36.0],
                       "step": 0.5},
         "incline": {"slope_rad": slopes, "incline_deg": [math.degrees(s) for s in slopes]},
         "options": {}, "cache_key": "not-the-current-key",
         "labels": [["walks" if w else "fall" for w in col] for col in walks],
         "walks": walks, "max_abs_eigenvalue": [[0.5] * len(slopes)] * len(values),
         "step_length": [[0.2] * len(slopes)] * len(values),
         "speed": [[0.3] * len(slopes)] * len(values),
         "walk_steps": [[30] * len(slopes)] * len(values),
         "detail": [[""] * len(slopes)] * len(values)}
    (tmp_path / "maps").mkdir(parents=True)
    (tmp_path / "maps" / "maps.json").write_text(json.dumps({"maps": {"d": m}}))
    maps = stored_maps(built.walker, built.bom.targets, MapOptions(), MapCache(None),
                       tmp_path / "maps")
    d = next(x for x in maps if x.name == "d")
    assert d.fresh is False and "(stale)" in d.source and d.cells == 55 and d.cells_walk == 40
    assert all(x.fresh is None for x in maps if x.name != "d")
    rep = render(collect(_inputs(built, check, tmp_path, maps=maps)))
    assert rep.data["maps"]["n_stale"] == 1 and "map_d" in rep.figures
    assert [x["parameter"] for x in rep.data["maps"]["margins"]] == ["k"]
    assert "- map d: generated/maps/maps.json (stale), 40/55 cells walk" in rep.md
    assert rep.data["maps"]["design_range_deg"] is None   # no fresh map


@pytest.mark.slow
def test_stress_rows_and_table_4_1_come_from_stress_json(built, check, tmp_path):
    """stress.json in pipeline/strength/stress.py's layout; the thesis column and Table 4-1
    are its rows' thesis_mpa; the field picture it lists is shown."""
    row = {"case": "hip", "part": "hip joint", "component": "shaft", "method": "beam",
           "value": 300.0, "unit": "MPa", "thesis_mpa": 178.1, "strength": 530.0,
           "safety_factor": 530 / 300.0, "required_safety_factor": 2.0, "passed": False,
           "detail": {}}
    foot = {"case": "foot", "part": "outer shank", "component": "foot (PETG)",
            "method": "fea", "value": 0.6261, "unit": "MPa", "thesis_mpa": 11.74,
            "strength": 33.0, "safety_factor": 52.7, "required_safety_factor": 2.0,
            "passed": True, "detail": {"converged": True, "relative_change": 0.025,
                                       "peak_mpa": 2.35, "max_displacement_mm": 0.00437}}
    doc = {"required_safety_factor": 2.0, "passed": False, "fall_load_n": 108.9,
           "total_mass_kg": 3.7, "fall_load_factor": 3.0, "rows": [foot, row],
           "images": ["stress/foot_outer.png"]}
    (tmp_path / "stress.json").write_text(json.dumps(doc))
    (tmp_path / "stress").mkdir()
    (tmp_path / "stress" / "foot_outer.png").write_bytes(png_bytes(plt.figure(figsize=(1, 1))))
    rep = render(collect(_inputs(built, check, tmp_path)))
    st = rep.data["stress"]
    assert [r["von_mises_mpa"] for r in st["rows"]] == [0.6261, 300.0]
    assert st["thesis"] == [{"part": "outer shank", "component": "foot (PETG)", "mpa": 11.74},
                            {"part": "hip joint", "component": "shaft", "mpa": 178.1}]
    cells = _md_table_row(rep.md, "hip joint")
    assert cells[1:8] == ["shaft", "beam", "300", "178.1", "530 MPa", "1.77", "FAIL"]
    assert _md_table_row(rep.md, "outer shank")[8] == "yes (2.5%)"
    assert st["images"][0]["path"] == "stress/foot_outer.png" and "stress_0" in rep.figures
    assert rep.data["values"]["stress: hip joint / shaft / beam"]["value"] == 300.0


def test_diff_values_closed_form():
    old = {"a: x": {"group": "a", "value": 1.0, "unit": "kg"},
           "a: same": {"group": "a", "value": 2.0, "unit": "kg"},
           "a: gone": {"group": "a", "value": 3.0, "unit": ""}}
    new = {"a: x": {"group": "a", "value": 1.5, "unit": "kg"},
           "a: same": {"group": "a", "value": 2.0, "unit": "kg"},
           "a: new": {"group": "a", "value": "text", "unit": ""}}
    rows = {r["quantity"]: r for r in diff_values(old, new)}
    assert set(rows) == {"x", "gone", "new"}
    assert rows["x"]["delta"] == 0.5 and rows["x"]["delta_pct"] == 50.0
    assert rows["gone"]["status"] == "removed" and rows["new"]["status"] == "added"
    assert diff_values({}, new) == []      # a group the old record lacks is not "added"


@pytest.mark.slow
def test_collect_computes_nothing(built, check, sweep, tmp_path, monkeypatch):
    """With every part build and every gait computation disabled, the report still renders
    the sweep and the gate it was handed."""
    def refuse(*a, **k):
        raise AssertionError("the report computed something")

    inputs = _inputs(built, check, tmp_path, sweep=sweep)
    monkeypatch.setattr(build_module, "build_parts", refuse)
    monkeypatch.setattr(build_module, "compose_segment", refuse)
    monkeypatch.setattr(KneedSpec, "__init__", refuse)
    rep = render(collect(inputs))
    assert [r["incline_deg"] for r in rep.data["gait"]["rows"]] == \
        [r.incline_deg for r in sweep.rows]
    assert rep.data["verdict"]["range_deg"] == list(sweep.range_deg)
    assert "gait_vs_incline" in rep.figures


@pytest.mark.slow
def test_gait_sweep_rows(sweep, built):
    """The sweep's inclines: 2 deg apart, every 0.5 deg on the required interval (ends
    included); the design walks on the required inclines with |λ| < 1 there."""
    deg = [round(r.incline_deg, 6) for r in sweep.rows]
    lo, hi = sorted(built.bom.targets.walk_incline_deg)
    assert deg == sorted(deg)
    assert {lo, 0.5 * (lo + hi), hi} <= set(deg)
    assert all(abs(d / 2 - round(d / 2)) < 1e-6 or lo - 1e-9 <= d <= hi + 1e-9 for d in deg)
    req = sweep.required_rows
    assert req and all(r.walks and r.max_abs_eigenvalue < 1 for r in req)
    rng = sweep.range_deg
    assert rng[1] <= lo and rng[0] >= hi
    assert all(w.walk is not None and w.walk.n_steps == 2 for w in sweep.walks)


@pytest.mark.slow
def test_deterministic_no_clock_no_path(built, check, sweep, tmp_path):
    """The same inputs give byte-identical report files, with no date, time or path."""
    a, b = tmp_path / "a", tmp_path / "b"
    ra = write_report(_inputs(built, check, a, sweep=sweep, thumbnails=True), a)
    rb = write_report(_inputs(built, check, b, sweep=sweep, thumbnails=True), b)
    for name in (HTML_FILE, MD_FILE, "report_data.json"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    assert len([k for k in ra.figures if k.startswith("part_")]) == len(ra.data["parts"])
    for text in (ra.md, ra.html):
        assert not re.search(r"\b20\d\d-\d\d-\d\d\b|\d\d:\d\d:\d\d", text)
        assert str(tmp_path) not in text and str(REPO) not in text
    assert ra.figures == rb.figures


def _short_shank_bom(tmp_path: Path) -> Path:
    bom = tmp_path / "bom"
    shutil.copytree(REPO / "bom", bom)
    p = bom / "assembly.yaml"
    text = p.read_text()
    assert text.count("length_mm: 324") == 2
    p.write_text(text.replace("length_mm: 324", "length_mm: 304"))   # both shanks -20 mm
    return bom


@pytest.mark.slow
def test_check_and_report_give_the_same_verdict(tmp_path, capsys, monkeypatch):
    """A design whose shanks are 20 mm short does not walk on the required inclines: `pdw
    check` and `pdw report` fail it with the same criteria."""
    bom = _short_shank_bom(tmp_path)
    gate = ["--jobs", "1", "--steps", "5", "--no-cache"]
    assert main(["check", "--bom", str(bom), "--json", *gate]) == 1
    doc = json.loads(capsys.readouterr().out)
    assert "walks on the required inclines" in doc["failed"]
    out = tmp_path / "out"
    assert main(["report", "--bom", str(bom), "--out", str(out), "--no-gait", "--no-thumbnails",
                 *gate]) == 0
    md = (out / MD_FILE).read_text()
    assert _failed_in_md(md) == doc["failed"]
    assert "- walking envelope: **FAIL**" in md
    criteria = [c["criterion"] for c in doc["criteria"]]
    table = [r for r in criteria if f"| {r.replace('|', chr(92) + '|')} |" in md]
    assert table == criteria


def test_the_gait_section_rendered_in_another_process_is_the_same(built):
    """`pdw parts --report` renders the gait section in a process of its own while the gate
    runs: the design crosses to it whole (its read-only mappings included) and the data and
    PNG bytes that come back are the section rendered here."""
    from concurrent.futures import ProcessPoolExecutor
    from pipeline.cli.report import design_gait, rendered_gait
    from pipeline.report.inputs import RenderedGait
    from pipeline.report.sections import gait as gait_section

    bom = pickle.loads(pickle.dumps(built.bom))
    assert bom.hash == built.bom.hash and bom.targets == built.bom.targets
    assert isinstance(bom.segments, MappingProxyType)               # read-only still
    args = (built.walker, built.bom.targets, 2.0)
    with ProcessPoolExecutor(max_workers=1) as pool:
        there = pool.submit(rendered_gait, *args).result()
    here = gait_section.section(design_gait(*args))
    assert isinstance(there, RenderedGait) and there.figures
    assert (there.data, there.figures) == here
    assert gait_section.section(there) == here                  # handed on unchanged
    off = rendered_gait(*args, no_gait=True)
    assert off.data["rows"] == [] and "--no-gait" in off.data["status"]
