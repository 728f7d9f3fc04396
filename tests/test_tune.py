"""``pdw tune`` library: a rebuilt design equals a fresh composition, moving an adjustable
part changes only its segment and shifts its CoM by the lever rule, the nominal objective
never gets worse and stays inside the limits, and the YAML round trip keeps everything but
the moved coordinates."""

import shutil
from pathlib import Path

import numpy as np
import pytest

from pipeline.design.bom import SegmentName
from pipeline.design.build import compute
from pipeline.design.segments import compose_segments
from pipeline.stability.tune import (Positions, moved_bom, nominal_residuals, tune_nominal,
                                     updated_assembly_text)

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def dm(built):
    return Positions(built)


def _same_props(a, b) -> bool:
    return (a.mass_kg == b.mass_kg and np.array_equal(a.com_m, b.com_m)
            and np.array_equal(a.inertia_com_kg_m2, b.inertia_com_kg_m2))


def test_rebuilt_with_the_same_bom_is_the_same_design(built):
    again = built.rebuilt(built.bom)
    assert again.walker == built.walker            # exactly, every float
    assert all(again.segments[n] is built.segments[n] for n in built.segments)


def test_moving_one_position_changes_only_its_segment(built, dm):
    """Each adjustable placement moved by 5 mm: the rebuilt design's segments equal a fresh
    composition of the moved BOM exactly, and only the moved placement's segment differs
    from the original design."""
    assert dm.adj
    for i, a in enumerate(dm.adj):
        x = dm.x0.copy()
        x[i] += 0.005
        bom = moved_bom(built.bom, dm.adj, x)
        moved = built.rebuilt(bom)
        fresh = compose_segments(bom, built.printed_props)
        for name, seg in moved.segments.items():
            assert _same_props(seg.props, fresh[name].props), (a.label, name)
            assert _same_props(seg.props, built.segments[name].props) == (name != a.segment)
        legs = {SegmentName.OUTER_THIGH: "outer", SegmentName.OUTER_SHANK: "outer",
                SegmentName.INNER_THIGH: "inner", SegmentName.INNER_SHANK: "inner"}
        other = {"outer": "inner", "inner": "outer"}.get(legs.get(a.segment))
        if other is not None:
            assert moved.walker.leg(other) == built.walker.leg(other)


def test_lever_rule(dm):
    """Moving the inner thigh masses by Δ along y shifts l_U by m_part·Δ / m_U."""
    i = next(k for k, a in enumerate(dm.adj) if a.segment is SegmentName.INNER_THIGH
             and a.part == "thigh_mass")
    line = next(c for c in dm.base.segments[SegmentName.INNER_THIGH].contributions
                if c.label == dm.adj[i].label)
    x = dm.x0.copy()
    w0 = dm.walker(x)
    x[i] += 0.010
    w1 = dm.walker(x)
    expect = line.props.mass_kg * 0.010 / w0.inner.m_U
    assert w1.inner.l_U - w0.inner.l_U == pytest.approx(expect, rel=1e-9)
    assert w1.inner.m_U == pytest.approx(w0.inner.m_U, rel=1e-12)
    assert w1.outer == w0.outer


@pytest.mark.slow
def test_nominal_objective_improves_within_limits(built, dm):
    r = tune_nominal(built)
    lo, hi = dm.bounds
    assert np.all(r.after_m >= lo - 1e-12) and np.all(r.after_m <= hi + 1e-12)
    assert r.cost_after <= r.cost_before
    assert r.cost_after == pytest.approx(
        float(np.sum(nominal_residuals(r.walker_after, built.bom.targets) ** 2)))


@pytest.mark.slow
def test_yaml_round_trip_writes_only_positions(built, tmp_path, monkeypatch):
    monkeypatch.setenv("PDW_CACHE_DIR", str(REPO / ".cache" / "pdw"))
    text = (REPO / "bom" / "assembly.yaml").read_text()
    r = tune_nominal(built)
    same = type(r)(r.adj, r.before_m, r.before_m, r.walker_before, r.walker_before,
                   r.objective, r.cost_before, r.cost_before)
    assert updated_assembly_text(text, same) == text       # no move: byte-identical
    new = updated_assembly_text(text, r)
    changed = [(a, b) for a, b in zip(text.splitlines(), new.splitlines()) if a != b]
    assert len(text.splitlines()) == len(new.splitlines())
    assert changed and all("position_mm" in a and "position_mm" in b for a, b in changed)
    # the written BOM, built afresh, gives the tuned walker
    bom = tmp_path / "bom"
    shutil.copytree(REPO / "bom", bom)
    (bom / "assembly.yaml").write_text(new)
    w = compute(bom, progress=False).walker
    for k, v in r.walker_after.to_flat().items():
        assert w.to_flat()[k] == pytest.approx(v, rel=1e-9, abs=1e-12), k
