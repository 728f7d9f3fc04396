"""The design report (issue 6): numbers equal the pipeline's, a BOM change shows up in
"what changed", missing inputs degrade to "not available", output is deterministic."""

from __future__ import annotations

import json
import math
import re
import shutil
from pathlib import Path

import pytest

from pipeline.design.build import build
from pipeline.report.render import (ReportOptions, collect, diff_values, flatten, render, stress_rows,
                             write_report)

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture()
def workspace(tmp_path, monkeypatch):
    """A copy of bom/ and an empty generated/ in tmp_path; the repo's part cache."""
    monkeypatch.setenv("PDW_CACHE_DIR", str(REPO / ".cache" / "pdw"))
    bom = tmp_path / "bom"
    shutil.copytree(REPO / "bom", bom)
    out = tmp_path / "generated"
    return bom, out


def _opts(bom, out, **kw):
    kw.setdefault("gait", False)
    kw.setdefault("thumbnails", False)
    return ReportOptions(bom_dir=bom, out_dir=out, maps_cache_dir=out.parent / "no-maps-cache",
                         timestamp="TIMESTAMP", **kw)


def _md_table_row(md: str, first_cell: str) -> list[str]:
    for line in md.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("|") and cells[0] == first_cell:
            return cells
    raise AssertionError(f"no table row {first_cell!r}")


def test_numbers_equal_the_pipeline(workspace):
    bom, out = workspace
    r = build(bom, out, progress=False).design
    rep = write_report(_opts(bom, out))
    d = rep.data
    w = r.derivation.walker
    rows = {x["name"]: x for x in d["params"]["rows"]}
    for leg in ("outer", "inner"):
        for name in ("m_U", "I_U", "l_U", "m_B", "I_B", "l_B", "l_BX"):
            v = getattr(w.leg(leg), name)
            assert rows[name][leg] == pytest.approx(v, rel=1e-8)
    # Table 3-2 nominal (FACTS) and the deviation in % and units
    assert rows["m_U"]["nominal"] == 0.42 and rows["l_BX"]["range"] == [0.0167, 0.0287]
    mu = w.leg("outer").m_U
    assert rows["m_U"]["dev_outer"] == pytest.approx(mu - 0.42, rel=1e-8)
    assert rows["m_U"]["dev_pct_outer"] == pytest.approx(100 * (mu - 0.42) / 0.42, rel=1e-8)
    assert rows["m_U"]["mismatch"] == pytest.approx(mu - w.leg("inner").m_U, abs=1e-8)
    # the markdown shows the same numbers
    cells = _md_table_row(rep.md, "m_U")
    assert float(cells[4]) == pytest.approx(mu, rel=1e-4)
    # BOM: each bought line = catalogue/estimate unit mass x quantity from the BOM itself
    lines = {l["name"]: l for l in d["bom"]["lines"]}
    for name, b in r.bom.bought.items():
        assert lines[name]["total_g"] == pytest.approx(1e3 * b.mass_kg * b.quantity, rel=1e-8)
        assert lines[name]["source"] == b.mass_source.value
    assert d["bom"]["robot_g"] == pytest.approx(1e3 * r.derivation.total_mass_kg, rel=1e-8)
    assert sum(s["pct"] for s in d["bom"]["shares"]) == pytest.approx(100.0)
    assert sum(s["mass_g"] for s in d["bom"]["segments"]) == pytest.approx(d["bom"]["robot_g"])
    legs = {l["leg"]: l["mass_g"] for l in d["bom"]["legs"]}
    segs = {s.name.value: 1e3 * s.props.mass_kg for s in r.segments.values()}
    assert legs["outer"] == pytest.approx(segs["outer_thigh"] + segs["outer_shank"])
    # parts: correction factor only where weighed; modelled mass = the FDM prediction
    parts = {p["name"]: p for p in d["parts"]}
    for name, b in r.parts.items():
        assert parts[name]["modelled_g"] == pytest.approx(1e3 * b.fdm.predicted_mass_kg, rel=1e-7)
        assert (parts[name]["correction"] is None) == (b.fdm.weighed_mass_kg is None)
    # every section is present in both outputs
    for title in d["sections"].values():
        assert f"## {title}" in rep.md
        assert title in rep.html


def test_a_bom_change_shows_in_what_changed(workspace):
    bom, out = workspace
    build(bom, out, progress=False)
    first = write_report(_opts(bom, out))
    assert not first.data["changes"]["available"] or first.data["changes"]["rows"] == []
    path = bom / "bought.yaml"
    text = path.read_text()
    m = re.search(r"(  hip_weight:\n(?:    .*\n)*?    mass_g: )([0-9.]+)", text)
    assert m, "hip_weight mass_g not found in bought.yaml"
    old_g = float(m.group(2))
    new_g = old_g + 25.0
    path.write_text(text[:m.start(2)] + f"{new_g:g}" + text[m.end(2):])
    build(bom, out, progress=False)
    second = write_report(_opts(bom, out))
    ch = second.data["changes"]
    assert ch["available"]
    rows = {r["quantity"]: r for r in ch["rows"]}
    row = rows["part hip_weight (one unit)"]
    assert row["old"] == pytest.approx(old_g / 1e3) and row["new"] == pytest.approx(new_g / 1e3)
    qty = second.data["bom"]["lines"][[l["name"] for l in second.data["bom"]["lines"]].index(
        "hip_weight")]["quantity"]
    tot = rows["robot total"]
    assert tot["delta"] == pytest.approx(qty * 25.0 / 1e3, rel=1e-6)
    assert "hip_weight (one unit)" in second.md and "hip_weight (one unit)" in second.html
    # the hip mass parameter moved too
    assert rows["M"]["delta"] == pytest.approx(qty * 25.0 / 1e3, rel=1e-6)
    third = write_report(_opts(bom, out))
    assert third.data["changes"]["rows"] == []
    assert "Nothing changed" in third.md


def test_missing_inputs_say_not_available(workspace):
    bom, out = workspace
    rep = render(collect(_opts(bom, out)))
    assert "not available: stress.json missing" in rep.md
    assert "not available: no previous build" in rep.md
    assert "not available: no cached map" in rep.md
    assert "not available: gait section disabled" in rep.md
    assert rep.data["verdict"]["envelope"] == "UNKNOWN"
    assert rep.data["verdict"]["stress"] == "UNKNOWN"


def test_stale_map_is_flagged_and_used(workspace):
    """A maps.json map computed for another design is shown, marked stale; its margin is
    read from its walk mask (closed form: distance to the nearest failing column)."""
    bom, out = workspace
    build(bom, out, progress=False)
    targets_lo, targets_hi = -3.5, -1.5
    slopes = [math.radians(x) for x in (-1.0, -1.5, -2.5, -3.5, -4.0)]
    values = [10.0 + 0.5 * i for i in range(11)]          # d [N*m*s/rad], design 12.5
    walks = [[v >= 11.5 for _ in slopes] for v in values]  # fails below 11.5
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
    (out / "maps").mkdir(parents=True)
    (out / "maps" / "maps.json").write_text(json.dumps({"maps": {"d": m}}))
    rep = render(collect(_opts(bom, out)))
    margins = {x["parameter"]: x for x in rep.data["maps"]["margins"]}
    assert margins["d"]["stale"] is True
    assert margins["d"]["below"] == pytest.approx(12.5 - 11.0)   # first failing value 11.0
    assert not margins["d"]["above_found"]
    assert rep.data["maps"]["n_stale"] == 1
    assert "stale" in rep.data["maps"]["status"] and "map_d" in rep.figures
    assert targets_lo < targets_hi


def test_stress_json_rows_and_verdict(workspace):
    """stress.json in pipeline/strength/stress.py's layout (rows: part, component, value + unit,
    thesis_mpa, safety_factor, passed) and a stress/<part>.png field picture."""
    from pipeline.report.plots import png_bytes
    import matplotlib.pyplot as plt

    bom, out = workspace
    build(bom, out, progress=False)
    doc = {"required_safety_factor": 2.0, "passed": False, "fall_load_n": 110.0,
           "rows": [{"case": "foot", "part": "foot_outer", "component": "foot (PETG)",
                     "method": "fea", "value": 11.742, "unit": "MPa", "thesis_mpa": 11.742,
                     "strength": 55.0, "safety_factor": 55 / 11.742, "passed": True,
                     "detail": {"converged": True}},
                    {"case": "hip", "part": "hip_shaft", "component": "shaft", "method": "beam",
                     "value": 300.0, "unit": "MPa", "thesis_mpa": 178.073, "strength": 530.0,
                     "safety_factor": 530 / 300.0, "passed": False, "detail": {}}]}
    (out / "stress.json").write_text(json.dumps(doc))
    (out / "stress").mkdir()
    (out / "stress" / "hip_shaft.png").write_bytes(png_bytes(plt.figure(figsize=(1, 1))))
    rows, _ = stress_rows(doc)
    assert [r["von_mises_mpa"] for r in rows] == [11.742, 300.0]
    assert [r["thesis_mpa"] for r in rows] == [11.742, 178.073]
    rep = render(collect(_opts(bom, out)))
    v = rep.data["verdict"]
    assert v["stress"] == "FAIL"
    failed = [c for c in v["failed"] if c["criterion"].startswith("stress")]
    assert failed and "300 MPa" in failed[0]["value"]
    cells = _md_table_row(rep.md, "hip_shaft / shaft / beam")
    assert cells[1:4] == ["300", "178.1", "1.77"]
    assert rep.data["stress"]["images"][0]["path"] == "stress/hip_shaft.png"
    assert "stress_0" in rep.figures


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
    assert flatten(None, None) == {}


def test_deterministic_apart_from_the_timestamp(workspace):
    bom, out = workspace
    build(bom, out, progress=False)
    a = render(collect(_opts(bom, out, thumbnails=True)))
    b = render(collect(ReportOptions(bom_dir=bom, out_dir=out, thumbnails=True, gait=False,
                                     maps_cache_dir=out.parent / "no-maps-cache",
                                     timestamp="OTHER")))
    assert a.figures == b.figures
    da = [l for l in a.html.splitlines() if "TIMESTAMP" not in l]
    db = [l for l in b.html.splitlines() if "OTHER" not in l]
    assert da == db
    assert a.html != b.html
    assert len([k for k in a.figures if k.startswith("part_")]) == len(a.data["parts"])
