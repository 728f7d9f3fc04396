"""Stability-map machinery on Garcia's simplest walker, whose stable period-one gait exists
for 0 < γ < 0.0151 (Garcia, Chatterjee, Ruina, Coleman 1998: the long-period gait loses
stability in a period-doubling at γ ≈ 0.0151). The map parameters of ``SimplestSpec``
shift / scale the slope, so the expected walking region of every cell is known."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from pipeline.dynamics.outcomes import CELL_OUTCOMES, Outcome
from pipeline.model import thesis_nominal
from pipeline.stability.maps import (CellResult, KneedSpec, Legs, MapCache, MapOptions,
                                     MapRequest, Method, ParameterAxis, axis_values,
                                     classify_slopes, compute_maps, map_key, maps_document,
                                     parameter_axis, predict_jacobian, requests_from_targets)
from simplest_spec import OffsetSimplest, SimplestSpec

COMMITTED_MAPS = Path(__file__).resolve().parents[1] / "generated" / "maps" / "maps.json"

GARCIA_MAX = 0.0151
OPTS = MapOptions(confirm_steps=6)
SLOPES = tuple(round(0.002 * i, 6) for i in range(10))        # 0 .. 0.018
OFFSETS = (-0.002, 0.0, 0.004)


def _axis(name="slope_offset", values=OFFSETS, design=0.0):
    return ParameterAxis(name, "rad", tuple(values), design, design, 0.01,
                         (min(values), max(values)), 0.002)


def _expected(eff: float) -> bool | None:
    """True/False where the published range decides; None within 0.0005 of a boundary."""
    if abs(eff) < 5e-4 or abs(eff - GARCIA_MAX) < 5e-4:
        return None
    return 0.0 < eff < GARCIA_MAX


@pytest.fixture(scope="module")
def offset_map():
    return compute_maps(SimplestSpec(), [MapRequest(_axis(), SLOPES, (0.009,))], OPTS)[
        "slope_offset"]


def test_map_matches_published_stable_range(offset_map):
    mask = offset_map.walk_mask()
    assert mask.shape == (len(OFFSETS), len(SLOPES))
    checked = 0
    for i, c in enumerate(OFFSETS):
        for j, s in enumerate(SLOPES):
            exp = _expected(s + c)
            if exp is not None:
                assert mask[i, j] == exp, (c, s, offset_map.cells[i][j])
                checked += 1
    assert checked >= 25


def test_cells_carry_outcomes_and_metrics(offset_map):
    for i, c in enumerate(OFFSETS):
        for j, s in enumerate(SLOPES):
            cell = offset_map.cells[i][j]
            eff = s + c
            if cell.walks:
                assert 0 < cell.max_abs_eigenvalue < 1
                # the simplest walker's step length 2 sin θ*, θ* ≈ 0.2 (γ/0.009)^(1/3)
                th = 0.2003 * (eff / 0.009) ** (1 / 3)
                assert cell.step_length == pytest.approx(2 * math.sin(th), rel=0.08)
                assert cell.speed > 0
            elif eff > GARCIA_MAX + 5e-4:
                # past the period doubling the period-one gait exists but is unstable
                assert cell.max_abs_eigenvalue is None or cell.max_abs_eigenvalue >= 1
            elif eff < -5e-4:
                assert cell.label is Outcome.FALL or cell.label is Outcome.NO_GAIT


@pytest.mark.slow
def test_scale_parameter_map():
    """Walks iff 0 < k·γ < 0.0151: a column with k = 2 stops walking at γ ≈ 0.0075."""
    axis = _axis("slope_scale", (1.0, 2.0), 1.0)
    r = compute_maps(SimplestSpec(), [MapRequest(axis, SLOPES, (0.009,))], OPTS)["slope_scale"]
    for i, k in enumerate(axis.values):
        for j, s in enumerate(SLOPES):
            exp = _expected(k * s)
            if exp is not None:
                assert r.cells[i][j].walks == exp, (k, s)


def test_thesis_method_walks_from_a_fixed_state():
    """The thesis method walks N steps from one state: from Garcia's γ = 0.009 gait it
    walks at 0.009 and falls far outside the stable range."""
    axis = _axis(values=(0.0,))
    opts = MapOptions(method=Method.THESIS, confirm_steps=8)
    r = compute_maps(SimplestSpec(), [MapRequest(axis, (-0.02, 0.009), ())], opts)["slope_offset"]
    assert r.cells[0][1].walks
    assert r.cells[0][1].max_abs_eigenvalue is None
    assert not r.cells[0][0].walks and r.cells[0][0].label is Outcome.FALL


def test_cache_hit_and_one_map_recomputed(tmp_path):
    cache = MapCache(tmp_path)
    spec = SimplestSpec()
    slopes = (0.004, 0.009)
    reqs = [MapRequest(_axis(values=(0.0, 0.002)), slopes, (0.009,)),
            MapRequest(_axis("slope_scale", (1.0,), 1.0), slopes, (0.009,))]
    first = compute_maps(spec, reqs, OPTS, cache=cache)
    assert not any(r.cached for r in first.values())
    assert len(list((tmp_path / "maps").glob("*.json"))) == 2
    second = compute_maps(spec, reqs, OPTS, cache=cache)
    assert all(r.cached for r in second.values())
    for n in first:
        assert [[c.label for c in col] for col in first[n].cells] == \
               [[c.label for c in col] for col in second[n].cells]
    # change one map's range: only that one is recomputed
    reqs2 = [MapRequest(_axis(values=(0.0, 0.002, 0.004)), slopes, (0.009,)), reqs[1]]
    third = compute_maps(spec, reqs2, OPTS, cache=cache)
    assert not third["slope_offset"].cached and third["slope_scale"].cached
    # a different option is a different key
    assert map_key(spec, reqs[0], OPTS) != map_key(spec, reqs[0], MapOptions(confirm_steps=7))


def test_maps_json_document(offset_map):
    doc = json.loads(json.dumps(maps_document({"slope_offset": offset_map})))
    m = doc["maps"]["slope_offset"]
    assert m["parameter"]["values"] == list(OFFSETS)
    assert len(m["labels"]) == len(OFFSETS) and len(m["labels"][0]) == len(SLOPES)
    assert set(doc["labels"]) == {l.value for l in CELL_OUTCOMES}


def test_unreached_cells_are_classified_by_a_walk():
    """With no seed at all, every cell is classified (walk from the guess, then Newton)."""
    model = OffsetSimplest(0.0)
    slopes = (-0.01, 0.009)
    gaits, cells = classify_slopes(model, slopes, [], SimplestSpec().guess, OPTS)
    assert cells[1].walks and gaits[1] is not None
    assert cells[0].label is Outcome.FALL and gaits[0] is None


def test_axis_values_and_design_centring():
    assert axis_values(0.0, 1.0, 0.25, 0.0) == (0.0, 0.25, 0.5, 0.75, 1.0)
    # design-centred axis keeps the design value on the grid
    v = axis_values(0.3 - 0.1, 0.3 + 0.1, 0.05, 0.3)
    assert 0.3 in [round(x, 12) for x in v] and len(v) == 5
    with pytest.raises(ValueError):
        axis_values(1.0, 0.0, 0.1, 0.0)


def test_kneed_axis_centred_on_design_and_shifted_at_zero():
    w = thesis_nominal().with_values({"outer.m_U": 0.40, "inner.m_U": 0.44, "I_H": 0.01})
    spec = KneedSpec(w)
    ax = parameter_axis(spec, "m_U", (0.32, 0.52), 0.005, 0.42, MapOptions(), 0.0)
    assert ax.design == pytest.approx(0.42)
    assert min(ax.values) == pytest.approx(0.32) and max(ax.values) == pytest.approx(0.52)
    # both legs move by the same amount: the mismatch is kept
    a = spec.assignment("m_U", 0.45, Legs.BOTH)
    assert a["outer.m_U"] == pytest.approx(0.43) and a["inner.m_U"] == pytest.approx(0.47)
    assert spec.assignment("m_U", 0.45, Legs.OUTER) == {"outer.m_U": 0.45}
    # I_H in [0, 1] centred on 0.01 would go negative: the window is shifted to start at 0
    ih = parameter_axis(spec, "I_H", (0.0, 1.0), 0.05, 0.0, MapOptions(), 0.0)
    assert min(ih.values) >= 0 and max(ih.values) == pytest.approx(0.96)
    assert any(abs(x - 0.01) < 1e-12 for x in ih.values)


def test_cell_roundtrip():
    c = CellResult(Outcome.WALKS, 0.5, 0.3, 0.4, 30, "")
    assert CellResult.from_dict(c.to_dict()) == c


def test_newton_start_jacobian_is_linear_in_the_slope():
    """predict_jacobian extrapolates the last two cells' Jacobians linearly in the slope
    (exact on J(s) = J0 + s J1) and falls back to the neighbour's with fewer than two."""
    J0 = np.array([[0.3, 0.1], [-0.2, 0.5]])
    J1 = np.array([[1.0, -2.0], [0.5, 3.0]])
    cells = [(-0.02, J0 - 0.02 * J1), (-0.03, J0 - 0.03 * J1)]
    assert np.allclose(predict_jacobian(cells, -0.045, None), J0 - 0.045 * J1, atol=1e-14)
    fb = np.eye(2)
    assert predict_jacobian(cells[:1], -0.045, fb) is fb
    assert predict_jacobian([], -0.045, None) is None
    # a cell whose multipliers failed carries no Jacobian
    assert predict_jacobian([(-0.02, None), cells[1]], -0.045, fb) is fb


def test_cache_lives_in_the_pipeline_store(tmp_path, monkeypatch):
    """The default map cache is ``Store("maps")`` under ``$PDW_CACHE_DIR``; ``None``
    holds nothing."""
    monkeypatch.setenv("PDW_CACHE_DIR", str(tmp_path))
    cache = MapCache()
    cache.put("abc", {"cache_key": "abc"})
    assert json.loads((tmp_path / "maps" / "abc.json").read_text()) == {"cache_key": "abc"}
    assert cache.get("abc") == {"cache_key": "abc"} and cache.get("other") is None
    (tmp_path / "maps" / "torn.json").write_text('{"cache_key": ')
    assert cache.get("torn") is None
    empty = MapCache(None)
    empty.put("abc", {"cache_key": "abc"})
    assert empty.get("abc") is None


def test_committed_maps_match_the_default_design(built):
    """Every map in the committed ``generated/maps/maps.json`` carries the key computed now
    for the default design with ``pdw maps``'s default options: ``pdw check`` reuses a
    committed map only when they match, so a change of the key (or of the design without
    recomputing the maps) fails here."""
    committed = json.loads(COMMITTED_MAPS.read_text())["maps"]
    spec, opts = KneedSpec(built.derivation.walker), MapOptions()
    reqs = requests_from_targets(spec, built.bom.targets, opts)
    assert sorted(committed) == sorted(r.axis.name for r in reqs)
    for r in reqs:
        assert committed[r.axis.name]["cache_key"] == map_key(spec, r, opts), r.axis.name
