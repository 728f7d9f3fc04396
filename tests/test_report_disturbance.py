"""The report's disturbance-robustness section renders ``robustness/disturbance.json`` as
``pdw disturb --design`` stored it: the table's numbers are the document's, the sentence
comparing max |λ| with the gait sensitivity norm follows the numbers, a document of another
design says so, a missing one says "not available", and its figures are embedded in the
HTML and referenced by path in the Markdown."""

from __future__ import annotations

import json

import matplotlib.pyplot as plt

from pipeline.report.inputs import (NotAvailable, Provenance, ReportInputs, StoredDisturbance,
                                    provenance, read_disturbance)
from pipeline.report.plots import png_bytes
from pipeline.report.render import SECTION_TITLES, _env, collect, render
from pipeline.report.sections import disturbance
from pipeline.stability.disturbance import (BASIN_PNG, DISTURB_FILE, DOC_VERSION, LIMITS_PNG,
                                            ROUGH_PNG, design_key_of)
from pipeline.stability.envelope import GATE_NOT_RUN, CheckReport


def _entry(slope, lam, gsn, down, up, fwd, back):
    return {"slope_deg": slope, "outcome": "walks", "max_abs_eigenvalue": lam,
            "gait_sensitivity_norm": gsn, "gait_sensitivity_norm_simulated": gsn * 0.999,
            "step_time_norm": 1.0, "step_length_norm": 1.0, "max_step_down": down,
            "max_step_up": up, "max_push_forward": fwd, "max_push_backward": back,
            "survival_steps": 25, "limits": []}


def fake_doc(key="k" * 64, mean_steps=(40.0, 30.0, 12.0, 2.0)) -> dict:
    """A small document of the layout ``design_document`` writes."""
    return {"version": DOC_VERSION, "cache_key": key, "model": "kneed", "source": "test",
            "survival_steps": 25, "return_tol": 2e-3, "push_phase": 0.25,
            "units": {"step": "m", "push": "N s"},
            "inclines": [_entry(-2.5, 0.3125, 21.5, 0.0071, 0.0036, 0.375, 0.75),
                         _entry(-3.0, 0.4375, 17.25, 0.0083, 0.0041, 0.325, 0.8125)],
            "rough_floor": {"slope_deg": -3.0, "sigmas": [0.0005, 0.001, 0.002, 0.004],
                            "mean_steps": list(mean_steps), "survived_fraction": [1, 0.5, 0, 0],
                            "trials": 8, "max_steps": 40, "seed": 7, "steps": []},
            "basin": {"slope_deg": -3.0, "grid": 21, "u_name": "v1 (lambda -0.4)",
                      "v_name": "v2 (lambda 0.05)", "extent": [1.0, 2.0],
                      "returning_fraction": 0.1234, "counts": {"walks": 54}, "shape": {}}}


def _png() -> bytes:
    fig = plt.figure(figsize=(1, 1))
    return png_bytes(fig)


def _md(data: dict) -> str:
    return _env(True).get_template("disturbance.md.j2").render(
        d={"disturbance": data}, sections=SECTION_TITLES)


def _html(data: dict, figs: dict) -> str:
    img = {k: "data:image/png;base64,AAAA" for k in figs}
    return _env(False).get_template("disturbance.html.j2").render(
        d={"disturbance": data}, sections=SECTION_TITLES, img=img)


def _row(md: str, first: str) -> list[str]:
    line = next(ln for ln in md.splitlines() if ln.startswith(f"| {first} |"))
    return [c.strip() for c in line.strip("|").split(" | ")]


def test_table_has_the_documents_numbers():
    png = _png()
    stored = StoredDisturbance(fake_doc(), True, ((LIMITS_PNG, png), (ROUGH_PNG, png),
                                                 (BASIN_PNG, None)))
    data, figs = disturbance.section(stored)
    assert data["available"] and data["fresh"]
    assert [r["incline_deg"] for r in data["rows"]] == [-2.5, -3.0]
    r = data["rows"][1]
    assert (r["max_abs_eigenvalue"], r["gsn"], r["step_down"], r["step_up"],
            r["push_forward"], r["push_backward"]) == (0.4375, 17.25, 8.3, 4.1, 0.325, 0.8125)
    md = _md(data)
    assert _row(md, "-2.5") == ["-2.5", "walks", "0.3125", "21.5 (21.48)", "7.1", "3.6",
                                "0.375", "0.75"]
    assert _row(md, "-3")[2:] == ["0.4375", "17.25 (17.23)", "8.3", "4.1", "0.325", "0.812"]
    # the survival rule, the push phase, the rough floor and the basin, from the document
    assert "survived = 25 steps after the disturbance with no failure and back within " \
           "0.002 of the fixed point" in md
    assert "0.25 of the step time" in md
    assert "drops below half of 40 at σ = 2 mm" in md
    assert "21 × 21 starts" in md and "v1 (lambda -0.4)" in md and "12.3 %" in md
    # figures: referenced by path in the Markdown, embedded in the HTML, a missing one said
    assert f"]({LIMITS_PNG})" in md and f"]({ROUGH_PNG})" in md
    assert f"Figure {BASIN_PNG} not available" in md
    assert set(figs) == {"disturb_limits", "disturb_rough"}
    html = _html(data, figs)
    assert 'id="disturbance-table"' in html and html.count("<img ") == 2
    assert "<td class=\"n\">0.4375</td>" in html and "not available" in html
    assert "stale" not in md and 'id="disturbance-stale"' not in html


def test_comparison_sentence_follows_the_numbers():
    doc = fake_doc()
    data, _ = disturbance.section(StoredDisturbance(doc, True))
    # smallest max |λ| at -2.5 deg, smallest norm at -3 deg
    assert "is not the one with the smallest gait sensitivity norm (-3 deg" in data["comparison"]
    doc["inclines"][1]["gait_sensitivity_norm"] = 30.0
    data, _ = disturbance.section(StoredDisturbance(doc, True))
    assert "also has the smallest gait sensitivity norm" in data["comparison"]


def test_rough_floor_beyond_the_largest_sigma():
    data, _ = disturbance.section(StoredDisturbance(fake_doc(mean_steps=(40, 40, 39, 21)), True))
    assert data["rough"]["half_sigma"] is None
    assert "beyond the largest σ tried (4 mm)" in _md(data)


def test_stale_document_gives_the_freshness_note():
    data, _ = disturbance.section(StoredDisturbance(fake_doc(), False))
    md, html = _md(data), _html(data, {})
    assert "figures are of another design" in md and "run `pdw disturb --design`" in md
    assert 'id="disturbance-stale"' in html
    assert disturbance.values(StoredDisturbance(fake_doc(), False)) == {}


def test_missing_document_gives_not_available():
    why = f"{DISTURB_FILE} missing or unreadable (run `pdw disturb --design`)"
    data, figs = disturbance.section(NotAvailable(why))
    assert not data["available"] and figs == {}
    assert _md(data).strip().endswith(f"not available: {why}")
    assert f"not available: {why}" in _html(data, {})


def test_reader_freshness_and_missing(built, tmp_path):
    assert read_disturbance(built, tmp_path) == NotAvailable(
        "robustness/disturbance.json missing or unreadable (run `pdw disturb --design`)")
    (tmp_path / "robustness").mkdir()
    (tmp_path / DISTURB_FILE).write_text(json.dumps(fake_doc()))
    (tmp_path / LIMITS_PNG).write_bytes(b"png")
    stale = read_disturbance(built, tmp_path)
    assert isinstance(stale, StoredDisturbance) and not stale.fresh
    assert dict(stale.images) == {LIMITS_PNG: b"png", ROUGH_PNG: None, BASIN_PNG: None}
    (tmp_path / DISTURB_FILE).write_text(json.dumps(fake_doc(design_key_of(built))))
    assert read_disturbance(built, tmp_path).fresh
    labels = [lbl for lbl, _ in provenance(built, tmp_path, tmp_path / "maps").inputs]
    assert DISTURB_FILE in labels


def test_report_places_the_section_after_robust(built, tmp_path):
    """The whole report: the section follows section 6, and its fresh figures are flat
    values "what changed" compares."""
    inputs = ReportInputs(
        design=built, check=CheckReport([GATE_NOT_RUN]), maps=(),
        sweep=NotAvailable("off"), comparison=NotAvailable("off"),
        stress=NotAvailable("off"), previous=NotAvailable("off"),
        provenance=Provenance((("bom", "0" * 64),), "1" * 64, {"python": "3"}),
        disturbance=StoredDisturbance(fake_doc(), True), thumbnails=False)
    rep = render(collect(inputs))
    md = rep.md
    i6, i6b, i7 = (md.index(f"## {SECTION_TITLES[k]}") for k in ("robust", "disturbance",
                                                                  "threed"))
    assert i6 < i6b < i7 and "| -3 | walks | 0.4375 |" in md[i6b:i7]
    assert 'id="disturbance"' in rep.html
    v = rep.data["values"]["disturbance: -3 deg largest step down"]
    assert v == {"group": "disturbance", "value": 8.3, "unit": "mm"}


def test_the_map_column_summary_follows_its_cells():
    """The map column's sentence: the walking inclines' range and the smallest and largest
    step down with where they are; a column where nothing walks says so by n_walk 0."""
    from pipeline.report.sections.disturbance import column_summary
    col = [{"slope_deg": -0.5, "max_step_down": None},
           {"slope_deg": -1.0, "max_step_down": 0.004},
           {"slope_deg": -2.0, "max_step_down": 0.009},
           {"slope_deg": -3.0, "max_step_down": 0.006},
           {"slope_deg": -6.0, "max_step_down": None}]
    c = column_summary(col, "mm", 1e3)
    assert (c["n"], c["n_walk"], c["gentlest"], c["steepest"]) == (5, 3, -1.0, -3.0)
    assert (c["smallest"], c["smallest_at"], c["largest"], c["largest_at"]) == (4.0, -1.0, 9.0, -2.0)
    none = column_summary([{"slope_deg": -1.0, "max_step_down": None}], "mm", 1e3)
    assert none["n_walk"] == 0 and "smallest" not in none
    assert column_summary(None, "mm", 1e3) is None
