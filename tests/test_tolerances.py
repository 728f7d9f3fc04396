"""Tests of pipeline/design/tolerances.py: bom/tolerances.yaml loads and is validated
(file:line:key), the sampled designs are the designs ``Design.rebuilt`` builds, copies of a
batch line move together, and the samples are deterministic."""

from __future__ import annotations

import math
import shutil
from dataclasses import replace
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pytest
from scipy.stats import truncnorm

from pipeline.core.errors import ValidationError
from pipeline.design.bom import MassSource, SegmentName
from pipeline.design.tolerances import (Correlation, Distribution, InputKind, Spread,
                                        load_tolerances, lhs_points, parse_sigma,
                                        tolerance_model, zero_tolerances)
from pipeline.model import LEG_NAMES

REPO = Path(__file__).resolve().parents[1]
TOL = REPO / "bom" / "tolerances.yaml"


@pytest.fixture(scope="module")
def tol(built):
    return load_tolerances(TOL, built.bom)


def _flat_close(a, b, rtol=1e-11):
    fa, fb = a.to_flat(), b.to_flat()
    assert fa.keys() == fb.keys()
    for k in fa:
        assert fa[k] == pytest.approx(fb[k], rel=rtol, abs=1e-15), k


# --------------------------------------------------------------------------- the file
def test_default_tolerances_load_with_a_source_for_every_default(tol):
    for s in list(tol.mass.values()) + list(tol.printed.values()) + [tol.position] \
            + list(tol.segment.values()) + list(tol.knee_stop.values()):
        assert len(s.source) > 40, s            # a sentence saying where the number is from
        assert s.origin.startswith("tolerances.yaml:")   # not the clone's path
    assert set(tol.mass) == set(MassSource)
    # the scale is an assumption and says so; the FDM figure cites the filament tolerance
    assert "assumption" in tol.mass[MassSource.MEASURED].source
    assert "0.02" in tol.printed["filament"].source and "0.05" in tol.printed["filament"].source
    # 3.4 % = the mass flow of a +-0.03 mm diameter error on 1.75 mm filament
    assert tol.printed["filament"].value == pytest.approx(2 * 0.03 / 1.75, rel=0.01)


def test_every_sampled_input_has_a_source_and_a_physical_floor(built, tol):
    m = tolerance_model(built, tol)
    assert m.dimension > 50
    kinds = {i.kind for i in m.inputs}
    assert {InputKind.MASS, InputKind.WALLS, InputKind.INFILL, InputKind.FILAMENT,
            InputKind.POSITION, InputKind.LENGTH, InputKind.FOOT_EPS,
            InputKind.KNEE_STIFFNESS, InputKind.KNEE_HYPEREXTENSION} <= kinds
    assert len(set(m.names)) == m.dimension
    for i in m.inputs:
        assert i.spread.source and i.spread.value > 0
        if i.kind.scales_mass:
            assert i.floor is not None
    # every adjustable placement is sampled, each copy on its own (correlation: unit)
    pos = [i for i in m.inputs if i.kind is InputKind.POSITION]
    n_adj = sum(p.copies for s in built.bom.segments.values() for p in s.placements
                if p.adjustable is not None)
    assert len(pos) == n_adj


# --------------------------------------------------------------------------- the designs
def test_zero_perturbation_is_the_design(built, tol):
    m = tolerance_model(built, tol)
    _flat_close(m.walker(np.zeros(m.dimension)), built.walker, rtol=1e-12)


@pytest.mark.parametrize("unit_collars", [False, True])
def test_sampled_walkers_are_what_design_rebuilt_builds(built, tol, unit_collars):
    """Every sampled walker equals Design.rebuilt of the same sample's BOM and printed-part
    properties (lines split per copy when their copies are drawn one by one)."""
    if unit_collars:
        mass = dict(tol.mass)
        mass[MassSource.ESTIMATE] = replace(mass[MassSource.ESTIMATE],
                                            correlation=Correlation.UNIT)
        tol = replace(tol, mass=MappingProxyType(mass))
    m = tolerance_model(built, tol)
    u = m.sample_unit(4, seed=3)
    delta = m.perturbations(u)
    walkers = m.walkers(delta)
    for i in range(len(u)):
        bom, props = m.rebuild_args(delta[i])
        _flat_close(walkers[i], built.rebuilt(bom, props).walker)
    # and the samples are not the design
    assert abs(walkers[0].outer.m_U - built.walker.outer.m_U) > 1e-4


def test_a_position_shift_moves_the_com_along_the_adjustable_direction(built):
    """1 mm of the MCU (7 g, inner thigh, along y) moves l_U by 7 g x 1 mm / m_U."""
    tol = replace(zero_tolerances(), position=Spread(Distribution.NORMAL, 1e-3, False,
                                                     Correlation.UNIT, source="test"))
    m = tolerance_model(built, tol)
    j = m.names.index("position:inner_thigh/MCU (left)")
    d = np.zeros(m.dimension)
    d[j] = 1e-3
    w = m.walker(d)
    mcu = built.bom.bought["mcu_esp32_feather"].mass_kg
    assert w.inner.l_U - built.walker.inner.l_U == pytest.approx(
        mcu * 1e-3 / built.walker.inner.m_U, rel=1e-9)
    for name in ("m_U", "I_U", "l_U", "m_B", "I_B", "l_B", "l_BX"):   # the other leg stays
        assert getattr(w.outer, name) == pytest.approx(getattr(built.walker.outer, name),
                                                       rel=1e-12)


def test_the_hip_weights_lateral_position_does_not_reach_the_planar_model(built):
    """Sliding the hip weights along the hip axis (z) changes neither M nor I_H about z: an
    input the planar outcome cannot depend on (its weigh-first index must be ~0)."""
    tol = replace(zero_tolerances(), position=Spread(Distribution.NORMAL, 5e-3, False,
                                                     Correlation.UNIT, source="test"))
    m = tolerance_model(built, tol)
    j = m.names.index("position:hip/hip weights (left)")
    d = np.zeros(m.dimension)
    d[j] = 0.01
    _flat_close(m.walker(d), built.walker, rtol=1e-12)


# --------------------------------------------------------------------------- correlation
def _shafts_only(correlation: Correlation):
    t = zero_tolerances()
    s = Spread(Distribution.NORMAL, 0.05, True, correlation, source="test")
    return replace(t, parts=MappingProxyType({"shaft_6x200": MappingProxyType({"mass": s})}))


def test_two_legs_sharing_a_batch_line_move_together(built):
    m = tolerance_model(built, _shafts_only(Correlation.BATCH))
    assert m.names == ["mass:shaft_6x200"]
    d = m.perturbations(m.sample_unit(64, 0))
    ws = m.walkers(d)
    out = np.array([w.outer.m_U for w in ws]) - built.walker.outer.m_U
    inn = np.array([w.inner.m_U for w in ws]) - built.walker.inner.m_U
    assert np.corrcoef(out, inn)[0, 1] > 0.999999
    # four shafts on each thigh pair: both legs move by the same mass
    np.testing.assert_allclose(out, inn, rtol=1e-9)


def test_independent_copies_have_1_over_n_the_variance_of_one_batch(built):
    """The eight D6 x 200 shafts: the summed mass varies n times less (variance) when each
    shaft is drawn on its own than when they come from one batch."""
    shaft = built.bom.bought["shaft_6x200"]
    n = built.bom.placed_copies()["shaft_6x200"]
    var = {}
    for corr in (Correlation.BATCH, Correlation.UNIT):
        m = tolerance_model(built, _shafts_only(corr))
        assert m.dimension == (1 if corr is Correlation.BATCH else n)
        d = m.perturbations(m.sample_unit(1024, 1))
        var[corr] = float(np.var(m.total_mass_kg(d)))
    assert var[Correlation.UNIT] / var[Correlation.BATCH] == pytest.approx(1 / n, rel=0.1)
    # and the batch variance is that of n shafts moving as one, 5 % truncated at 3 sigma
    sd = 0.05 * float(truncnorm.std(-3, 3))
    assert var[Correlation.BATCH] == pytest.approx((n * shaft.mass_kg * sd) ** 2, rel=0.05)
    # the unit-drawn legs are (nearly) uncorrelated: four shafts each
    m = tolerance_model(built, _shafts_only(Correlation.UNIT))
    ws = m.walkers(m.perturbations(m.sample_unit(256, 2)))
    r = np.corrcoef([w.outer.m_U for w in ws], [w.inner.m_U for w in ws])[0, 1]
    assert abs(r) < 0.2


# --------------------------------------------------------------------------- sampling
def test_lhs_points_are_seeded_deterministic_and_stratified():
    a, b, c = lhs_points(5, 50, 7), lhs_points(5, 50, 7), lhs_points(5, 50, 8)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    assert a.shape == (50, 5) and (a > 0).all() and (a < 1).all()
    # each of the 50 strata of every column holds one point
    for j in range(5):
        assert sorted(np.floor(a[:, j] * 50).astype(int)) == list(range(50))


def test_the_sample_credits_no_input_with_another_inputs_effect(built, tol):
    """An outcome of one input only: every other input's RBD-FAST index is ~0. (On a
    scrambled Sobol sample of the same size the given-data estimator credits some of them
    with up to half the variance: its columns are structured among themselves.)"""
    from pipeline.stability.robust import rbd_fast_importance

    m = tolerance_model(built, tol)
    u = m.sample_unit(512, 0)
    for k in (0, m.dimension // 2, m.dimension - 1):
        y = np.sin(2 * np.pi * u[:, k]) + (u[:, k] > 0.5)
        imp = rbd_fast_importance(u, y, m.names, 0)
        assert imp[0]["input"] == m.names[k] and imp[0]["index"] > 0.8
        others = [e for e in imp if e["input"] != m.names[k]]
        assert max(abs(e["index"]) for e in others) < 0.1
        assert sum(e["ci95"][0] > 0 for e in others) <= 0.05 * len(others)


def test_distributions_truncation_and_floor(built):
    tol = replace(zero_tolerances(), mass=MappingProxyType(
        {**zero_tolerances().mass,
         MassSource.ESTIMATE: Spread(Distribution.NORMAL, 0.6, True, Correlation.BATCH,
                                     source="test"),
         MassSource.CATALOGUE: Spread(Distribution.UNIFORM, 0.05, True, Correlation.BATCH,
                                      source="test")}))
    m = tolerance_model(built, tol)
    d = m.perturbations(m.sample_unit(512, 0))
    for j, inp in enumerate(m.inputs):
        if inp.spread.distribution is Distribution.UNIFORM:
            assert d[:, j].min() >= -0.05 and d[:, j].max() <= 0.05
            assert d[:, j].std() == pytest.approx(0.05 / math.sqrt(3), rel=0.05)
        else:   # sigma 60 %: the mass factor is cut at 0 (floor), the top at +3 sigma
            assert d[:, j].min() > -1.0 and d[:, j].max() <= 1.8 + 1e-12
            a = -1 / 0.6
            assert d[:, j].mean() == pytest.approx(0.6 * truncnorm.mean(a, 3), abs=0.01)


# --------------------------------------------------------------------------- --sigma
def test_parse_sigma():
    assert parse_sigma(["m_U=0.01", "outer.k=50"]) == [("m_U", 0.01), ("outer.k", 50.0)]
    for bad, word in (("m_U", "NAME=VALUE"), ("m_X=1", "unknown planar parameter"),
                      ("m_U=abc", "not a number"), ("m_U=-1", ">= 0"), ("m_U=nan", ">= 0")):
        with pytest.raises(ValueError, match=word):
            parse_sigma([bad])
    with pytest.raises(ValueError, match="twice"):
        parse_sigma(["k=1", "k=2"])


def test_sigma_on_both_legs_is_one_draw(built):
    m = tolerance_model(built, None, [("m_B", 0.01), ("outer.l_B", 0.002)])
    assert m.names == ["sigma:m_B", "sigma:outer.l_B"]
    d = m.perturbations(m.sample_unit(16, 0))
    for row, w in zip(d, m.walkers(d)):
        for leg in LEG_NAMES:
            assert getattr(w.leg(leg), "m_B") == pytest.approx(
                getattr(built.walker.leg(leg), "m_B") + row[0], rel=1e-12)
        assert w.outer.l_B == pytest.approx(built.walker.outer.l_B + row[1], rel=1e-12)
        assert w.inner.l_B == pytest.approx(built.walker.inner.l_B, rel=1e-12)


# --------------------------------------------------------------------------- bad input
def _bad(tmp_path, built, old: str, new: str) -> list[str]:
    p = tmp_path / "tolerances.yaml"
    text = TOL.read_text()
    assert old in text, old
    p.write_text(text.replace(old, new, 1))
    with pytest.raises(ValidationError) as e:
        load_tolerances(p, built.bom)
    return e.value.problems


def _line_of(text: str, needle: str) -> int:
    return text[: text.index(needle)].count("\n") + 1


@pytest.mark.parametrize("old, new, key, words", [
    ("sigma_pct: 7.5", "sigma_pct: -3", "defaults.mass.estimate.sigma_pct", "must be >= 0"),
    ("sigma_pct: 7.5", "sigma_pct: lots", "defaults.mass.estimate.sigma_pct", "finite number"),
    ("half_width_pct: 5.0", "half_width_pct: .inf", "defaults.mass.catalogue.half_width_pct",
     "finite number"),
    ("distribution: uniform\n      half_width_g: 1.0",
     "distribution: gauss\n      half_width_g: 1.0",
     "defaults.mass.measured.distribution", "normal, uniform"),
    ("correlation: unit\n      source: >-\n        Assumed",
     "correlation: sometimes\n      source: >-\n        Assumed",
     "defaults.mass.measured.correlation", "batch, unit"),
    ("  shaft_4x100:\n", "  shaft_4x10:\n", "parts.shaft_4x10", "did you mean 'shaft_4x100'"),
    ("    stiffness:\n", "    stifness:\n", "defaults.knee_stop.stifness",
     "did you mean 'stiffness'"),
    ("sigma_mm: 0.5", "sigma_deg: 0.5", "defaults.position.sigma_deg", "unknown key"),
    ("distribution: normal\n    sigma_mm: 0.5", "distribution: uniform\n    sigma_mm: 0.5",
     "defaults.position.sigma_mm", "normal spread but the distribution is uniform"),
])
def test_bad_tolerances_name_file_line_and_key(tmp_path, built, old, new, key, words):
    problems = _bad(tmp_path, built, old, new)
    assert len(problems) >= 1
    p = next(x for x in problems if f": {key}:" in x)
    assert words in p
    file, line = p.split(":")[0], int(p.split(":")[1])
    assert file == str(tmp_path / "tolerances.yaml")
    text = (tmp_path / "tolerances.yaml").read_text()
    start = _line_of(text, new)           # the problem is on one of the edited lines
    assert start <= line <= start + new.count("\n"), (line, start)


def test_overrides_are_checked_against_the_bom(tmp_path, built):
    text = TOL.read_text() + (
        "positions:\n  inner_thigh:\n    MCUU: {sigma_mm: 2, source: because}\n"
        "  hip:\n    hip weights: {sigma_mm: 2}\n"
        "segments:\n  outer_thigh: {foot_eps: {sigma_deg: 1, source: x}}\n  knee: {}\n"
        "materials:\n  steel: {filament: {half_width_pct: 1, source: x}}\n")
    text = text.replace("  hip_weight:\n    mass:\n", "  hip_weight:\n    walls:\n", 1)
    p = tmp_path / "tolerances.yaml"
    p.write_text(text)
    with pytest.raises(ValidationError) as e:
        load_tolerances(p, built.bom)
    msgs = "\n".join(e.value.problems)
    assert "positions.inner_thigh.MCUU: unknown adjustable placement of inner_thigh 'MCUU' " \
           "(did you mean 'MCU'?" in msgs
    assert "positions.hip['hip weights']: missing key 'source'" in msgs
    assert "segments.outer_thigh.foot_eps: 'foot_eps' does not apply to outer_thigh" in msgs
    assert "segments.knee: unknown leg segment 'knee'" in msgs
    assert "materials.steel: unknown printed material 'steel'" in msgs
    assert "parts.hip_weight.walls: 'walls' does not apply to 'hip_weight' (a bought part " \
           "has a mass" in msgs
    for m in e.value.problems:
        assert m.startswith(f"{p}:") and int(m.split(":")[1]) > 1


def test_missing_file_is_a_validation_error(tmp_path, built):
    with pytest.raises(ValidationError, match="cannot be read"):
        load_tolerances(tmp_path / "nope.yaml", built.bom)


def test_a_copied_bom_with_an_override_changes_only_that_line(tmp_path, built):
    bom = tmp_path / "bom"
    shutil.copytree(REPO / "bom", bom)
    text = (bom / "tolerances.yaml").read_text() + (
        "positions:\n  inner_thigh:\n    MCU: {sigma_mm: 2.0, source: set by eye}\n")
    (bom / "tolerances.yaml").write_text(text)
    t = load_tolerances(bom / "tolerances.yaml", built.bom)
    s = t.position_spread(SegmentName.INNER_THIGH, "MCU")
    assert s.value == pytest.approx(2e-3) and s.source == "set by eye"
    assert s.distribution is Distribution.NORMAL and s.correlation is Correlation.UNIT
    assert t.position_spread(SegmentName.INNER_THIGH, "battery").value == pytest.approx(0.5e-3)


def test_the_sampled_inputs_do_not_depend_on_where_the_clone_is(tmp_path, built, tol):
    """Cache keys and robust.json come from the inputs: a copy of bom/ elsewhere (another
    clone) gives the same inputs, so a committed result is reused there."""
    bom = tmp_path / "elsewhere" / "bom"
    shutil.copytree(REPO / "bom", bom)
    other = load_tolerances(bom / "tolerances.yaml", built.bom)
    assert tolerance_model(built, other).key_data() == tolerance_model(built, tol).key_data()
