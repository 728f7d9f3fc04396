"""Margins and the check criteria against synthetic walk masks with known answers, the
bisection search on the simplest walker's known stable range, and the locked-leg
alignment against a hand computation."""

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from pipeline.model import thesis_leg
from pipeline.stability.envelope import (CheckReport, Criterion, FirstHit, Gate, MarginJob,
                                         ProbeResult, StoredMaps, Verdict, bisect_margin,
                                         locked_leg_alignment, margin_from_mask,
                                         required_columns_ok, run_margin_job, stress_row)
from pipeline.stability.maps import MapCache, MapOptions, classify_slopes
from simplest_spec import SimplestSpec

VALUES = np.round(np.arange(0.0, 1.0001, 0.1), 10)   # 0, 0.1, ..., 1.0


def test_margin_nearest_failing_cell_both_sides():
    ok = np.array([0, 0, 1, 1, 1, 1, 1, 1, 0, 1, 1], dtype=bool)   # fails at 0.1 and 0.8
    m = margin_from_mask("p", "kg", VALUES, ok, 0.5, 1.0, 0.25)
    assert m.below == pytest.approx(0.4) and m.above == pytest.approx(0.3)
    assert m.below_found and m.above_found
    assert m.margin == pytest.approx(0.3) and m.share == pytest.approx(0.3)
    assert m.passed
    assert "0.8" in m.reason
    assert not margin_from_mask("p", "kg", VALUES, ok, 0.5, 1.0, 0.35).passed


def test_margin_lower_bound_when_nothing_fails_and_zero_when_design_fails():
    ok = np.ones(11, dtype=bool)
    m = margin_from_mask("p", "kg", VALUES, ok, 0.3, 1.0, 0.1)
    assert m.below == pytest.approx(0.3) and m.above == pytest.approx(0.7)
    assert not m.below_found and not m.above_found
    ok[3] = False
    m0 = margin_from_mask("p", "kg", VALUES, ok, 0.3, 1.0, 0.1)
    assert m0.margin == 0 and not m0.passed


def test_required_columns_use_only_the_required_inclines():
    slopes = np.radians([0.0, -1.0, -2.0, -3.0, -4.0])
    mask = np.array([[1, 1, 1, 1, 0],     # walks on [-1, -3]: ok
                     [0, 1, 1, 0, 1],     # fails at -3: not ok
                     [0, 1, 1, 1, 1]], dtype=bool)
    ok = required_columns_ok(mask, slopes, (math.radians(-1.0), math.radians(-3.0)))
    assert ok.tolist() == [True, False, True]
    with pytest.raises(ValueError):
        required_columns_ok(mask, slopes, (math.radians(-5.5), math.radians(-6.0)))


def test_bisection_finds_a_known_boundary():
    calls = []

    def probe(v):
        calls.append(v)
        return ProbeResult(v < 0.537, "falls")
    d, found, reason = bisect_margin(probe, 0.2, 1, 0.05, 1.0, 1e-3)
    assert found and reason == "falls"
    assert 0.337 <= d <= 0.337 + 1e-3
    assert len(calls) < 20
    d, found, _ = bisect_margin(lambda v: ProbeResult(True), 0.2, -1, 0.05, 0.2, 1e-3)
    assert d == pytest.approx(0.2) and not found


@pytest.mark.parametrize("boundary", [0.013, 0.25, 0.3372, 0.79, 5.0])
@pytest.mark.parametrize("guess", [None, 0.3, 0.34, 0.337, 0.6, math.inf, 0.001])
@pytest.mark.parametrize("direction", [1, -1])
def test_a_guess_changes_the_probes_not_the_margin(boundary, guess, direction):
    """With a guess of where the boundary is (the released design's), the margin is the
    one without it to within the tolerance, found or not found alike, and the required
    margin (``start``) is still probed first; a close guess takes fewer probes."""
    tol, start, reach = 1e-3, 0.05, 0.8

    def counted():
        calls = []

        def probe(v):
            calls.append(v)
            return ProbeResult(direction * (v - 0.2) < boundary, "falls")
        return probe, calls
    p0, c0 = counted()
    d0, f0, _ = bisect_margin(p0, 0.2, direction, start, reach, tol)
    p1, c1 = counted()
    d1, f1, _ = bisect_margin(p1, 0.2, direction, start, reach, tol, guess)
    assert f1 == f0 == (boundary <= reach)
    assert abs(d1 - d0) <= tol and (not f1 or boundary <= d1 <= boundary + tol)
    assert c1[0] == pytest.approx(0.2 + direction * start)
    if guess is not None and f0 and abs(guess - boundary) < 4 * tol:
        assert len(c1) < len(c0)


@pytest.mark.slow
def test_bisection_margin_of_the_simplest_walker():
    """Walks iff 0 < γ + c < 0.0151 at both γ = 0.004 and 0.008: c in (-0.004, 0.0071)."""
    spec = SimplestSpec()
    slopes, opts = (0.004, 0.008), MapOptions(confirm_steps=4)
    # seeds: the design's own gaits, as check_design passes them
    gaits, cells = classify_slopes(spec.model(), slopes, [(1, spec.guess(0.008))], spec.guess,
                                   opts)
    assert all(c.walks for c in cells)
    seeds = [(j, g.state) for j, g in enumerate(gaits)]
    job = MarginJob(spec, "slope_offset", "rad", 0.0, 0.02, 0.002, slopes, seeds, opts, None,
                    4e-4)
    m = run_margin_job(job)
    assert m.below_found and m.above_found
    assert m.below == pytest.approx(0.004, abs=5e-4)
    assert m.above == pytest.approx(0.0151 - 0.008, abs=6e-4)
    assert m.passed


def test_locked_leg_alignment_hand_computation():
    leg = thesis_leg()
    al = locked_leg_alignment(leg)
    t = leg.knee_stop
    knee = np.array([0.0, leg.L_U])
    ex, ey = np.array([math.cos(t), -math.sin(t)]), np.array([math.sin(t), math.cos(t)])
    cb = knee + leg.l_BX * ex + leg.l_B * ey
    com = (leg.m_U * np.array([0.0, leg.l_U]) + leg.m_B * cb) / (leg.m_U + leg.m_B)
    foot = knee + 0.12 * math.sin(0.3662) * ex + (0.324 - 0.12 * math.cos(0.3662)) * ey
    # perpendicular distance by the 2-D cross product
    off = (com[0] * foot[1] - com[1] * foot[0]) / np.linalg.norm(foot)
    assert al.offset_m == pytest.approx(off, rel=1e-12)
    assert al.foot_centre_m[0] == pytest.approx(foot[0])
    # a leg whose CoM lies on the line has zero offset
    on = replace(leg, l_BX=0.0, l_B=0.0, m_B=1e-9, l_UX=0.0, knee_stop=0.0, eps=0.0)
    assert abs(locked_leg_alignment(on).offset_m) < 1e-9


def test_report_lists_every_failed_criterion():
    r = CheckReport([Criterion("a", "1", "2", True), Criterion("b", "1", "2", False, "why"),
                     Criterion("c", "1", "-", None), Criterion("d", "0", "1", False)])
    assert [c.name for c in r.failed] == ["b", "d"] and not r.passed
    text = r.table()
    assert "FAIL" in text and "b: why" in text and "info" in text
    assert r.to_dict()["failed"] == ["b", "d"]


def test_verdict_per_gate():
    """A gate fails with one failed criterion, is unknown with an undecided one or none, and
    passes otherwise; the efficiency rows never decide."""
    walks = Criterion("walks", "1/1", "all", True)
    eff = Criterion("efficiency", "1 mm", "0", None, gate=Gate.EFFICIENCY)
    ok = CheckReport([walks, stress_row("min SF 3", ">= 2", True), eff])
    assert ok.verdict(Gate.ENVELOPE) is Verdict.PASS and ok.verdict(Gate.STRESS) is Verdict.PASS
    bad = CheckReport([walks, Criterion("margin k", "0", ">= 1", False),
                       stress_row("not available", "-", None)])
    assert bad.verdict(Gate.ENVELOPE) is Verdict.FAIL
    assert bad.verdict(Gate.STRESS) is Verdict.UNKNOWN
    assert CheckReport([eff]).verdict(Gate.ENVELOPE) is Verdict.UNKNOWN
    assert [c.name for c in bad.failed] == ["margin k"]


def test_stored_maps_match_by_key_only(tmp_path):
    entry = {"cache_key": "k1", "labels": [["walks"]]}
    (tmp_path / "maps.json").write_text(json.dumps({"maps": {"m_U": entry}}))
    stored = StoredMaps(tmp_path / "maps.json")
    assert stored.get("k1") == entry and stored.get("k2") is None
    assert StoredMaps(tmp_path / "missing.json").get("k1") is None
    (tmp_path / "bad.json").write_text("{not json")
    assert StoredMaps(tmp_path / "bad.json").get("k1") is None
    cache = MapCache(tmp_path / "cache")
    cache.put("k2", {"cache_key": "k2"})
    both = FirstHit(cache, stored)
    assert both.get("k2") == {"cache_key": "k2"} and both.get("k1") == entry
    assert both.get("k3") is None


def test_released_guesses_are_the_stored_maps_boundaries():
    """The guesses of an edited design's margin search are the committed map's boundaries
    seen from the new design value: at the map's own design value they are its margins,
    and a design value moved by delta moves them by -delta / +delta."""
    from pathlib import Path

    from pipeline.stability.envelope import margin_from_map, released_guesses
    from pipeline.stability.maps import MapResult
    maps = Path(__file__).resolve().parents[1] / "generated" / "maps" / "maps.json"
    cache = FirstHit(StoredMaps(maps))
    opts = MapOptions()
    interval = (math.radians(-3.5), math.radians(-2.5))
    m = margin_from_map(MapResult.from_dict(cache.named("m_U"), opts), interval, 0.02)
    assert m.below_found or m.above_found
    below, above = released_guesses(cache, "m_U", m.design, interval, 0.02, opts)
    for got, dist, found in ((below, m.below, m.below_found), (above, m.above, m.above_found)):
        assert got == (pytest.approx(dist) if found else math.inf)
    delta = 0.004
    b2, a2 = released_guesses(cache, "m_U", m.design + delta, interval, 0.02, opts)
    if m.below_found:
        assert b2 == pytest.approx(m.below + delta)
    if m.above_found:
        assert a2 == pytest.approx(m.above - delta)
    assert released_guesses(cache, "no_such_parameter", 0.0, interval, 0.02, opts) == (None, None)
