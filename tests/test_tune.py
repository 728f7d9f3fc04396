"""``pdw tune`` library: moving an adjustable part shifts its segment's CoM by the lever
rule, the nominal objective never gets worse and stays inside the limits, and the YAML
round trip keeps everything but the moved coordinates."""

import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from pipeline.stability.tune import (DesignModel, nominal_residuals, tune_nominal,
                           updated_assembly_text)

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def dm():
    os.environ.setdefault("PDW_CACHE_DIR", str(REPO / ".cache" / "pdw"))
    return DesignModel.from_bom_dir(REPO / "bom")


def test_lever_rule(dm):
    """Moving the inner thigh masses by Δ along y shifts l_U by m_part·Δ / m_U."""
    from pipeline.design.segments import compose_segments
    from pipeline.design.bom import SegmentName

    i = next(k for k, a in enumerate(dm.adj) if a.segment is SegmentName.INNER_THIGH
             and a.part == "thigh_mass")
    segs = compose_segments(dm.bom, dm.props)
    line = next(c for c in segs[SegmentName.INNER_THIGH].contributions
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
def test_nominal_objective_improves_within_limits(dm):
    r = tune_nominal(dm, dm.bom.targets)
    lo, hi = dm.bounds
    assert np.all(r.after_m >= lo - 1e-12) and np.all(r.after_m <= hi + 1e-12)
    assert r.cost_after <= r.cost_before
    assert r.cost_after == pytest.approx(
        float(np.sum(nominal_residuals(r.walker_after, dm.bom.targets) ** 2)))


@pytest.mark.slow
def test_yaml_round_trip_writes_only_positions(dm, tmp_path):
    text = (REPO / "bom" / "assembly.yaml").read_text()
    r = tune_nominal(dm, dm.bom.targets)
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
    w = DesignModel.from_bom_dir(bom).walker()
    for k, v in r.walker_after.to_flat().items():
        assert w.to_flat()[k] == pytest.approx(v, rel=1e-9, abs=1e-12), k
