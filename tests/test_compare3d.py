"""3D vs planar comparison (pipeline/sim3d/compare3d.py) and its report section."""

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from pipeline.cli import main
from pipeline.core.atomic import dumps_json
from pipeline.design.build import Design
from pipeline.dynamics.gait import find_gait
from pipeline.dynamics.kneed import KneedWalker
from pipeline.report.inputs import NotAvailable
from pipeline.report.sections import threed
from pipeline.sim3d import compare3d

pytestmark = pytest.mark.mujoco

SLOPE_DEG = -3.0
OPTS = compare3d.CompareOptions(slopes_deg=(SLOPE_DEG,), steps=3, ramps=(3,))


# The 3D comparison takes several seconds: every test that uses it is marked slow.
@pytest.fixture(scope="module")
def result(built):
    doc, png = compare3d.compare(built, OPTS)
    return doc, png, built.bom.hash


def test_options_reject_bad_values():
    with pytest.raises(ValueError, match="at least one"):
        compare3d.CompareOptions(slopes_deg=())
    with pytest.raises(ValueError, match="steps"):
        compare3d.CompareOptions(steps=0)
    with pytest.raises(ValueError, match="finite"):
        compare3d.CompareOptions(slopes_deg=(math.nan,))
    with pytest.raises(ValueError, match="unknown ramp"):
        compare3d.CompareOptions(ramps=(4,))


# How far apart the hip masses of the ramp-3 ensemble are [relative]: far below the scale's
# 0.1 g in 1.7 kg (6e-5), at the level of one rounding of the mass properties
ENSEMBLE_REL = 1e-12


@pytest.fixture(scope="module")
def ramp3_ensemble(built, result):
    """Ramp 3's plateaus (slope_deg → settle steps) for the design and four more starts:
    the planar gait the ramp starts from computed with the hip mass ``ENSEMBLE_REL`` ×
    ±1, ±2 apart."""
    runs = [result[0]["ramps"][0]]
    d = built.derivation
    for k in (1, -1, 2, -2):
        w = replace(d.walker, M=d.walker.M * (1 + k * ENSEMBLE_REL))
        doc, _ = compare3d.compare(replace(built, derivation=replace(d, walker=w)), OPTS)
        runs.append(doc["ramps"][0])
    return [{p["slope_deg"]: p["settle_steps"] for p in r["plateaus"]} for r in runs]


@pytest.mark.slow
def test_ramp_3_like_the_thesis(result, ramp3_ensemble):
    """Ramp 3 (-2 ... -5 deg by -0.5, 10 m plateaus) in 3D: the thesis's Adams model walked
    to -4.7 deg and settled within 3-4 steps of each change; ours walks every plateau from
    -2 deg to at least -4 deg, the transient of every change up to -4 deg ends within 8
    steps, and it ends with a named outcome.

    The settle count of one run is not a property of the design: starts whose hip masses
    differ by 1e-12 (one rounding; an AVX-512 host's mass properties differ from an AVX2
    host's by as much) settle at -4 deg after 5 to 13 steps, because the 3D contacts'
    steady jitter (0.2-3 mm) is of the order of the 2 mm settle band. The 8-step bound is
    therefore held by the median of an ensemble of five such starts (ramp3_ensemble)."""
    (r,) = result[0]["ramps"]
    assert r["ramp"] == 3 and r["walked_deg"][0] == -2.0
    assert r["walked_deg"][1] <= -4.0
    changes = [d for d in sorted(ramp3_ensemble[0]) if -4.0 <= d <= -2.5]
    assert len(changes) == 4
    for d in changes:
        counts = [run[d] for run in ramp3_ensemble]
        assert None not in counts, (d, counts)
        assert float(np.median(counts)) <= 8, (d, counts)
    assert r["outcome"] in ("walked",) or r["outcome"].startswith("fall")
    if r["fell_at_deg"] is not None:
        assert r["fell_at_deg"] < r["walked_deg"][1]
    walked = [p for p in r["plateaus"] if p["status"] == "walked"]
    speeds = [p["speed_m_s"] for p in walked]
    assert all(a < b for a, b in zip(speeds, speeds[1:]))   # steeper: faster


@pytest.mark.slow
@pytest.mark.parametrize("convention", ["unilateral", "bilateral"])
def test_planar_rows_are_the_design_gaits(result, built, convention):
    doc = result[0]
    row = doc["rows"][0]
    w = KneedWalker(built.derivation.walker, heel_strike=convention)
    s = math.radians(SLOPE_DEG)
    g = find_gait(w, s, w.default_guess(s))
    b = row[f"planar_{convention}"]
    assert b["walks"] is bool(g.stable) is True
    assert b["max_abs_eigenvalue"] == pytest.approx(g.max_abs_eigenvalue, rel=1e-6)
    # a period-one stride of two legs: the mean of the two steps is the gait's step length
    legs = b["legs"]
    mean = 0.5 * (legs["outer"]["step_length_m"] + legs["inner"]["step_length_m"])
    assert mean == pytest.approx(g.step_length, rel=1e-6)
    # the legs differ (leg mismatch), so the two steps differ
    assert legs["outer"]["step_length_m"] != pytest.approx(legs["inner"]["step_length_m"],
                                                           rel=1e-4)


@pytest.mark.slow
def test_3d_walks_the_planar_gait(result):
    """Started on the planar (unilateral) fixed point, the 3D model walks every step, and
    each leg's steps match the planar gait's within 1 cm and 20 ms: the leg mismatch (the
    two legs' different steps) is the same in both models."""
    doc = result[0]
    row = doc["rows"][0]
    m, u = row["mujoco"], row["planar_unilateral"]
    assert u["walks"]
    assert m["walks"] and m["steps"] == OPTS.steps and m["outcome"] == "steps_done"
    for leg in ("outer", "inner"):
        assert m["legs"][leg]["step_length_m"] == pytest.approx(u["legs"][leg]["step_length_m"],
                                                                abs=0.01)
        assert m["legs"][leg]["period_s"] == pytest.approx(u["legs"][leg]["period_s"], abs=0.02)


@pytest.mark.slow
def test_document_is_deterministic_and_ranges_consistent(result, built):
    doc, png, sha = result
    doc2, png2 = compare3d.compare(built, OPTS)
    assert dumps_json(doc) == dumps_json(doc2)
    assert png == png2 and png[:8] == b"\x89PNG\r\n\x1a\n"
    walks = [r["slope_deg"] for r in doc["rows"] if r["mujoco"]["walks"]]
    assert doc["mujoco_range_deg"] == (None if not walks else [max(walks), min(walks)])
    assert doc["thesis_adams_range_deg"] == [-0.9, -4.7]


@pytest.mark.slow
def test_key_depends_on_design_and_options(result, built):
    doc, _, sha = result
    w = built.derivation.walker
    assert doc["key"] == compare3d.comparison_key(w, sha, OPTS)
    heavier = w.with_values({"outer.m_U": w.outer.m_U + 0.01})
    assert compare3d.comparison_key(heavier, sha, OPTS) != doc["key"]
    assert compare3d.comparison_key(w, sha, compare3d.CompareOptions((SLOPE_DEG,), 4)) != doc["key"]
    assert compare3d.comparison_key(w, "other", OPTS) != doc["key"]


@pytest.mark.slow
def test_report_section_fresh_stale_missing(result, built, tmp_path):
    """compare3d.load: missing, fresh for the design it was computed for, stale for another
    (a stiffer knee stop); the report's section shows the stored rows."""
    doc, png, sha = result
    missing = compare3d.load(tmp_path, built)
    assert isinstance(missing, str) and "pdw compare3d" in missing
    data, figs = threed.section(NotAvailable(missing))
    assert not data["available"] and "pdw compare3d" in data["status"] and not figs
    compare3d.write(doc, png, tmp_path)
    fresh = compare3d.load(tmp_path, built)
    assert fresh.fresh and fresh.png == png and fresh.steps == OPTS.steps
    data, figs = threed.section(fresh)
    r = data["rows"][0]
    assert data["available"] and data["fresh"] and figs == {"threed": png}
    assert r["mujoco_steps"] == doc["rows"][0]["mujoco"]["steps"]
    assert r["bilateral_lambda"] == doc["rows"][0]["planar_bilateral"]["max_abs_eigenvalue"]
    assert r["unilateral_lambda"] == doc["rows"][0]["planar_unilateral"]["max_abs_eigenvalue"]
    w = built.walker
    other = Design(built.bom, built.parts, built.unit_props, built.segments,
                   replace(built.derivation, walker=w.with_values({"k": w.outer.k * 1.1})))
    stale = compare3d.load(tmp_path, other)
    assert not stale.fresh
    data, _ = threed.section(stale)
    assert data["available"] and not data["fresh"] and "stale" in data["status"]


@pytest.mark.slow
def test_cli_writes_files_and_rejects_bad_steps(tmp_path, capsys):
    rc = main(["compare3d", "--slopes-deg", "-8", "--steps", "2", "--ramps", "--out",
               str(tmp_path), "--json"])
    assert rc == 0
    doc = json.loads(capsys.readouterr().out)
    assert (tmp_path / compare3d.COMPARE_FILE).is_file()
    assert (tmp_path / compare3d.COMPARE_PNG).is_file()
    row = doc["rows"][0]
    assert not row["mujoco"]["walks"] and row["mujoco"]["outcome"] != "steps_done"
    assert np.isclose(row["slope_deg"], -8.0)
    assert main(["compare3d", "--steps", "0", "--out", str(tmp_path / "x")]) != 0
    assert main(["compare3d", "--ramps", "7", "--out", str(tmp_path / "x")]) != 0
    assert not (tmp_path / "x").exists()
