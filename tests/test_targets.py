"""Table 3-2 in bom/targets.yaml (read by pipeline.model), the optional
``in_range_required`` list and the range gate's function."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import pytest

from pipeline import model
from pipeline.core.errors import ValidationError
from pipeline.design.bom import load_bom
from pipeline.design.ranges import range_violations

BOM = Path(__file__).resolve().parents[1] / "bom"


@pytest.fixture(scope="module")
def targets():
    return load_bom(BOM).targets


@pytest.fixture
def table_file(tmp_path, monkeypatch):
    """A copy of targets.yaml that pipeline.model reads Table 3-2 from."""
    path = tmp_path / "targets.yaml"
    shutil.copy(BOM / "targets.yaml", path)
    monkeypatch.setattr(model, "TABLE_3_2_FILE", path)
    model.table_3_2.cache_clear()
    yield path
    model.table_3_2.cache_clear()


def _copy(tmp_path: Path) -> Path:
    d = tmp_path / "bom"
    shutil.copytree(BOM, d)
    return d


# --------------------------------------------------------------------------- Table 3-2
def test_model_reads_table_3_2_from_the_targets(targets):
    # values typed in from the thesis's Table 3-2, independently of bom/targets.yaml
    assert model.SPECS["m_U"].nominal == 0.42 and model.SPECS["m_U"].range == (0.32, 0.52)
    assert model.SPECS["k"].nominal == 880.0 and model.SPECS["k"].step == 19.5
    assert model.SPECS["M"].nominal == 2.839 and model.SPECS["M"].range is None
    for name in model.TABLE_3_2:
        t, s = targets.parameters[name], model.SPECS[name]
        assert (s.nominal, s.range, s.step, s.unit) == (t.nominal, t.range, t.step, t.unit), name


def test_parameters_outside_the_table_have_our_values():
    assert model.SPECS["foot_arc"].nominal == model.SPECS["eps"].nominal
    assert model.SPECS["l_UX"].nominal == 0.0 and model.SPECS["l_UX"].range is None
    assert model.SPECS["g"].nominal == 9.81
    w = model.thesis_nominal()
    assert (w.outer.m_U, w.inner.L_B, w.M, w.g) == (0.42, 0.324, 2.839, 9.81)
    assert isinstance(w.outer.k, float)


def test_a_bad_table_row_is_a_file_line_key_error(table_file):
    text = table_file.read_text()
    table_file.write_text(text.replace("nominal: 0.42,", "nominal: heavy,"))
    line = next(i for i, l in enumerate(text.splitlines(), 1) if l.startswith("  m_U:"))
    with pytest.raises(ValidationError) as e:
        model.table_3_2()
    assert any(p.startswith(f"{table_file}:{line}: parameters.m_U.nominal:") and "'heavy'" in p
               for p in e.value.problems), e.value.problems


def test_a_missing_table_row_is_reported(table_file):
    text = table_file.read_text()
    table_file.write_text("".join(l for l in text.splitlines(True) if not l.startswith("  l_BX:")))
    with pytest.raises(ValidationError, match="missing parameter 'l_BX'"):
        model.thesis_nominal()


# --------------------------------------------------------------------------- in_range_required
def test_in_range_required_is_empty_by_default(targets):
    assert targets.in_range_required == ()


def test_in_range_required_is_read(tmp_path):
    d = _copy(tmp_path)
    with open(d / "targets.yaml", "a") as f:
        f.write("in_range_required: [m_U, L_B]\n")
    assert load_bom(d).targets.in_range_required == ("m_U", "L_B")


@pytest.mark.parametrize("names, index, must", [
    ("[m_U, L_b]", 1, "unknown parameter 'L_b' (did you mean 'L_B'?"),
    ("[M]", 0, "parameter 'M' has no range"),
    ("[k, k]", 1, "parameter 'k' is listed twice"),
])
def test_in_range_required_names_are_checked(tmp_path, names, index, must):
    d = _copy(tmp_path)
    text = (d / "targets.yaml").read_text()
    (d / "targets.yaml").write_text(text + f"in_range_required: {names}\n")
    line = text.count("\n") + 1
    with pytest.raises(ValidationError) as e:
        load_bom(d)
    probs = e.value.problems
    assert len(probs) == 1, probs
    assert probs[0].startswith(f"{d / 'targets.yaml'}:{line}: in_range_required[{index}]: ")
    assert must in probs[0]


# --------------------------------------------------------------------------- range_violations
def test_no_violation_when_nothing_is_required(targets):
    far = model.thesis_nominal().with_values({"m_U": 5.0, "L_B": 1.0})
    assert range_violations(far, targets) == []


def test_a_listed_parameter_outside_its_range_is_reported(targets):
    required = dataclasses.replace(targets, in_range_required=("m_U", "I_H"))
    nominal = model.thesis_nominal()
    assert range_violations(nominal, required) == []
    heavy = nominal.with_values({"outer.m_U": 0.6, "I_H": 0.5})
    msgs = range_violations(heavy, required)
    assert len(msgs) == 1 and msgs[0].startswith("outer.m_U = 0.6 kg is outside")
    assert "[0.32, 0.52] kg" in msgs[0]
    both = heavy.with_values({"inner.m_U": 0.3, "I_H": 1.5})
    assert [m.split(" =")[0] for m in range_violations(both, required)] == [
        "outer.m_U", "inner.m_U", "I_H"]


# --------------------------------------------------------------------------- disturbances
def test_disturbance_targets_are_unset_by_default(targets):
    assert targets.min_step_down_mm is None and targets.min_push_ns is None


def test_disturbance_targets_are_read(tmp_path):
    d = _copy(tmp_path)
    with open(d / "targets.yaml", "a") as f:
        f.write("min_step_down_mm: 3\nmin_push_ns: 0.1\n")
    t = load_bom(d).targets
    assert (t.min_step_down_mm, t.min_push_ns) == (3.0, 0.1)


@pytest.mark.parametrize("line_text, key", [
    ("min_step_down_mm: -1", "min_step_down_mm"),
    ("min_push_ns: .nan", "min_push_ns"),
    ("min_step_down_mm: 3 mm", "min_step_down_mm"),
])
def test_bad_disturbance_targets_name_the_file_line_and_key(tmp_path, line_text, key):
    d = _copy(tmp_path)
    text = (d / "targets.yaml").read_text()
    (d / "targets.yaml").write_text(text + line_text + "\n")
    line = text.count("\n") + 1
    with pytest.raises(ValidationError) as e:
        load_bom(d)
    probs = e.value.problems
    assert len(probs) == 1, probs
    assert probs[0].startswith(f"{d / 'targets.yaml'}:{line}: {key}: "), probs[0]
