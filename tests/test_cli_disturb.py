"""``pdw disturb`` and ``pdw basin``: the JSON keys, the numbers against the library, named
errors for bad input, and the design document the report and the gate read."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from pipeline.cli import main
from pipeline.dynamics.gait import find_gait
from pipeline.dynamics.gait_disturb import (DisturbanceKind, Reference, disturbed_walk,
                                            kind_disturbances)
from pipeline.dynamics.simplest import SimplestWalker
from pipeline.stability import disturbance as D

KEYS = ("max_step_down", "max_step_up", "max_push_forward", "max_push_backward",
        "gait_sensitivity_norm", "max_abs_eigenvalue", "survival_steps")


def run(capsys, *argv):
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


@pytest.fixture(scope="module")
def simplest_json():
    import io
    import contextlib
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(["disturb", "--model", "simplest", "--slope", "0.009", "--json",
                   "--jobs", "1"])
    return rc, json.loads(buf.getvalue())


def test_disturb_json_has_the_keys_and_limits_that_bracket_a_fall(simplest_json):
    """Every key the issue names, in the model's units; the limit walks and a resolution
    above it falls (the walks re-run here through the library)."""
    rc, d = simplest_json
    assert rc == 0
    for k in KEYS:
        assert k in d, k
    assert d["survival_steps"] == 30 and d["units"]["step"] == "l"
    m = SimplestWalker(full_state=True)
    g = find_gait(m, 0.009, m.default_guess(0.009))
    ref = Reference.of_gait(m, g)
    assert d["max_abs_eigenvalue"] == pytest.approx(g.max_abs_eigenvalue, rel=1e-9)
    for lim in d["limits"]:
        kind = DisturbanceKind(lim["kind"])
        ok = disturbed_walk(m, ref, kind_disturbances(kind, lim["survived"], ref, "outer", 0.5))
        bad = disturbed_walk(m, ref, kind_disturbances(kind, lim["failed"], ref, "outer", 0.5))
        assert ok.survived and not bad.survived, lim
        assert lim["failed"] - lim["survived"] <= 1e-4 + 1e-15
    assert d["max_step_down"] > 0 and d["max_push_forward"] > 0
    assert d["gait_sensitivity_norm"] == pytest.approx(d["gait_sensitivity_norm_simulated"],
                                                       rel=0.01)


def test_basin_simplest_is_thin_and_holds_the_fixed_point(capsys, tmp_path):
    png = tmp_path / "b.png"
    rc, out, _ = run(capsys, "basin", "--model", "simplest", "--slope", "0.004", "--grid", "21",
                     "--extent", "0.1", "0.15", "--json", "--jobs", "1", "--plot", str(png))
    assert rc == 0
    d = json.loads(out)
    assert d["u_name"] == "theta" and d["v_name"] == "theta_dot"
    codes = np.array(d["outcomes"])
    walks = d["legend"].index("walks")
    assert codes[10, 10] == walks                    # the fixed point, the grid's centre
    assert 0 < d["returning_fraction"] < 0.1
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("argv, words", [
    (["basin", "--model", "simplest", "--slope", "0.004", "--grid", "-1"], "--grid"),
    (["basin", "--model", "simplest", "--slope", "0.004", "--grid", "1"], "--grid"),
    (["basin", "--model", "simplest", "--slope", "0.004", "--extent", "nan", "1"], "--extent"),
    (["disturb", "--model", "kneed", "--slope-deg", "-3", "--sigma", "inf"], "--sigma"),
    (["disturb", "--model", "simplest", "--slope", "0.009", "--push-phase", "1.5"],
     "--push-phase"),
    (["disturb", "--model", "simplest", "--slope", "0.009", "--survival-steps", "0"],
     "--survival-steps"),
    (["disturb", "--model", "simplest"], "--slope"),
])
def test_bad_arguments_are_refused_by_name(capsys, argv, words):
    rc, _, err = run(capsys, *argv)
    assert rc == 2 and words in err and "Traceback" not in err


@pytest.mark.parametrize("argv, words", [
    (["disturb", "--design", "--model", "kneed"], "--model does not apply with --design"),
    (["basin", "--model", "simplest", "--slope", "0.004", "--components", "theta", "psi"],
     "unknown state component 'psi'"),
    (["disturb", "--model", "compass", "--slope-deg", "3", "--set", "m=-1"], "m must be"),
    (["disturb", "--model", "simplest", "--slope", "0.009", "--plot", "out.txt"], "PNG"),
])
def test_bad_input_is_a_named_error_without_traceback(capsys, argv, words):
    rc, out, err = run(capsys, *argv)
    assert rc == 2
    assert words in err and "Traceback" not in err


def test_no_gait_is_a_named_outcome_and_exit_1(capsys):
    """An incline with no stable gait (the simplest walker uphill) ends with a named
    outcome and null limits, not a traceback or NaN."""
    rc, out, _ = run(capsys, "disturb", "--model", "simplest", "--slope", "-0.01", "--json",
                     "--jobs", "1")
    d = json.loads(out)
    assert rc == 1
    assert d["outcome"] in ("no_fixed_point", "unstable", "fall") and d["max_step_down"] is None
    assert "NaN" not in out


def test_design_document_rows_and_freshness(tmp_path):
    """The committed document is the default design's (its key), the gate's rows report it
    as info without targets and fail below a target; a document of another design is
    stale."""
    from pipeline.design.build import compute
    design = compute(Path("bom"), progress=False)
    doc, fresh = D.stored_document(design, Path("generated"))
    assert doc is not None and fresh, "run `pdw disturb --design` and commit generated/robustness/"
    rows = D.disturbance_criteria(doc, design.bom.targets, fresh)
    assert [r.passed for r in rows] == [None, None]
    down = D.smallest(doc, "max_step_down")
    assert rows[0].value == f"{down * 1e3:.3g} mm"

    class T:   # targets asking just above and just below the design's figure
        min_step_down_mm = down * 1e3 + 0.5
        min_push_ns = 0.01
    rows = D.disturbance_criteria(doc, T, True)
    assert rows[0].passed is False and rows[1].passed is True
    T.min_step_down_mm = down * 1e3 - 0.5
    assert D.disturbance_criteria(doc, T, True)[0].passed is True
    stale = D.disturbance_criteria(doc, T, False)
    assert all(r.passed is False and "another design" in r.detail for r in stale)
    # the figures in the document follow the library's survival rule at one incline
    e = doc["inclines"][0]
    assert e["survival_steps"] == 30 and e["max_step_down"] == min(
        lim["survived"] for lim in e["limits"] if lim["kind"] == "step_down")
    assert math.isfinite(e["gait_sensitivity_norm"])


def _bom_with(tmp_path, text):
    import shutil
    d = tmp_path / "bom"
    shutil.copytree(Path("bom"), d)
    with open(d / "targets.yaml", "a") as f:
        f.write(text)
    return d


def test_gate_rows_are_criteria_when_the_targets_ask(tmp_path):
    """With the targets set, the rows become envelope criteria: the stored document (still
    the design's: the targets do not change the walker) passes 3 mm and fails 8 mm."""
    from pipeline.design.build import compute
    from pipeline.stability.envelope import Gate
    for limit, ok in ((3, True), (8, False)):
        design = compute(_bom_with(tmp_path / str(limit), f"min_step_down_mm: {limit}\n"),
                         progress=False)
        rows = D.gate_rows(design, Path("generated"))
        assert rows[0].gate is Gate.ENVELOPE and rows[0].passed is ok
        assert rows[0].limit == f">= {limit:g} mm" and rows[1].passed is None


@pytest.mark.slow
def test_gate_computes_the_limits_when_the_document_is_not_the_designs(tmp_path):
    """No stored document and a target: the gate computes the limits (no rough floor, no
    basin) and the row carries them."""
    from pipeline.design.build import compute
    design = compute(_bom_with(tmp_path, "min_push_ns: 0.1\n"), progress=False)
    rows = D.gate_rows(design, tmp_path / "empty")
    stored = D.read_document(Path("generated"))
    want = min(D.smallest(stored, "max_push_forward"), D.smallest(stored, "max_push_backward"))
    assert rows[1].passed is True and rows[1].value == f"{want:.3g} N s"
