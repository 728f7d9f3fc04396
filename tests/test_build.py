"""The build of the default design in bom/: determinism, atomicity, cache, stale check, totals."""

import hashlib
import re
import shutil
from pathlib import Path

import pytest
import yaml

from pipeline.design.build import MASSPROPS_FILE, PARAMS_FILE, build, stale_files
from pipeline.core.errors import ValidationError
from pipeline.model import PlanarWalker

REPO = Path(__file__).resolve().parents[1]
BOM = REPO / "bom"


def tree_digest(root: Path) -> dict[str, str]:
    return {p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def first(tmp_path_factory):
    """A clean build (empty cache) and its directories."""
    base = tmp_path_factory.mktemp("build")
    cache, out = base / "cache", base / "out"
    result = build(BOM, out, cache_dir=cache, progress=False)
    return base, cache, out, result.design


@pytest.mark.slow
def test_second_build_without_cache_is_byte_identical(first):
    base, _, out, r1 = first
    out2 = base / "out2"
    r2 = build(BOM, out2, cache_dir=None, progress=False)
    assert len(r2.built) == len(r1.parts) > 0  # really rebuilt
    assert tree_digest(out) == tree_digest(out2)


def test_rerun_rebuilds_nothing_and_writes_nothing(first):
    _, cache, out, r1 = first
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()}
    r = build(BOM, out, cache_dir=cache, progress=False)
    assert r.built == [] and len(r.cached) == len(r1.parts)
    assert r.changed == () and r.removed == ()
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()} == before


def test_outputs_present(first):
    _, _, out, r = first
    for name in r.bom.printed:
        data = (out / "stl" / f"{name}.stl").read_bytes()
        n_tri = int.from_bytes(data[80:84], "little")
        assert len(data) == 84 + 50 * n_tri and n_tri > 0  # binary STL
    assert (out / MASSPROPS_FILE).is_file() and (out / PARAMS_FILE).is_file()


def test_params_yaml_reads_back_as_the_walker(first):
    _, _, out, r = first
    doc = yaml.safe_load((out / PARAMS_FILE).read_text())
    w = PlanarWalker.from_params_dict(doc)
    for name, v in r.derivation.walker.to_flat().items():
        assert w.to_flat()[name] == pytest.approx(v, rel=1e-8, abs=1e-15)
    entry = doc["legs"]["outer"]["m_U"]
    assert entry["unit"] == "kg" and entry["nominal"] == 0.42
    assert entry["deviation"] == pytest.approx(entry["value"] - 0.42, abs=1e-9)


def test_bom_total_equals_sum_of_segments(first):
    _, _, _, r = first
    bom = r.bom
    placed = 0.0
    for name, p in bom.bought.items():
        placed += (p.quantity - p.spare) * p.mass_kg
    for name, p in bom.printed.items():
        placed += (p.quantity - p.spare) * r.parts[name].fdm.props.mass_kg
    seg_sum = sum(s.props.mass_kg for s in r.segments.values())
    assert seg_sum == pytest.approx(placed, rel=1e-12)
    scale = r.derivation.convention.mass_scale
    assert r.derivation.walker.total_mass_kg == pytest.approx(scale * seg_sum, rel=1e-12)


def test_default_design_total_mass_near_target(first):
    _, _, _, r = first
    assert r.derivation.total_mass_kg == pytest.approx(r.bom.targets.total_mass_kg, rel=0.03)


def test_in_range_flags_follow_the_values(first):
    _, _, out, _ = first
    doc = yaml.safe_load((out / PARAMS_FILE).read_text())
    for leg, ps in doc["legs"].items():
        for k, v in ps.items():
            if v["range"] is not None:
                lo, hi = v["range"]
                assert v["in_range"] is (lo <= v["value"] <= hi), f"{leg}.{k}"


def test_printed_mass_between_shell_and_solid(first):
    _, _, _, r = first
    for name, b in r.parts.items():
        f = b.fdm
        if f.correction != 1.0:
            continue
        shell = f.shell.mass_kg if f.shell is not None else 0.0
        assert shell - 1e-12 <= f.props.mass_kg <= f.solid.mass_kg + 1e-12, name


def test_check_stale(first, tmp_path):
    _, cache, out, _ = first
    copy = tmp_path / "gen"
    shutil.copytree(out, copy)
    assert stale_files(BOM, copy, cache_dir=cache, progress=False) == []
    stl = sorted((copy / "stl").glob("*.stl"))[0]
    data = bytearray(stl.read_bytes())
    data[100] ^= 1
    stl.write_bytes(bytes(data))
    (copy / "stl" / "not_a_part.stl").write_bytes(b"x")
    (copy / PARAMS_FILE).unlink()
    differ = stale_files(BOM, copy, cache_dir=cache, progress=False)
    assert f"stl/{stl.name} (differs)" in differ
    assert "stl/not_a_part.stl (not produced by the BOM)" in differ
    assert f"{PARAMS_FILE} (missing)" in differ


def test_bad_input_leaves_output_untouched(first, tmp_path):
    _, cache, out, _ = first
    bom = tmp_path / "bom"
    shutil.copytree(BOM, bom)
    text = (bom / "bought.yaml").read_text()
    bad, n = re.subn(r"mass_g:\s*[0-9.]+", "mass_g: -3", text, count=1)
    assert n == 1
    (bom / "bought.yaml").write_text(bad)
    gen = tmp_path / "gen"
    shutil.copytree(out, gen)
    before = tree_digest(gen)
    with pytest.raises(ValidationError) as e:
        build(bom, gen, cache_dir=cache, progress=False)
    assert any("mass_g" in p for p in e.value.problems)
    assert tree_digest(gen) == before


def test_changed_part_rebuilds_only_that_part_and_calibrates(first, tmp_path):
    _, cache, _, r1 = first
    bom = tmp_path / "bom"
    shutil.copytree(BOM, bom)
    text = (bom / "printed.yaml").read_text()
    head, sep, tail = text.partition("  foot_outer:")
    assert sep
    tail = tail.replace("weighed_mass_g: null", "weighed_mass_g: 50.0", 1)
    (bom / "printed.yaml").write_text(head + sep + tail)
    r = build(bom, tmp_path / "gen", cache_dir=cache, progress=False)
    assert r.built == ["foot_outer"]
    f = r.design.parts["foot_outer"].fdm
    assert f.props.mass_kg == pytest.approx(0.050)
    assert f.correction == pytest.approx(0.050 / r1.parts["foot_outer"].fdm.props.mass_kg)
    # the STL does not depend on the weighed mass
    assert r.design.parts["foot_outer"].stl == r1.parts["foot_outer"].stl


def test_geometry_error_leaves_output_untouched(first, tmp_path):
    _, cache, out, _ = first
    bom = tmp_path / "bom"
    shutil.copytree(BOM, bom)
    text = (bom / "printed.yaml").read_text()
    bad = text.replace("{inner_diameter_mm: 6.0, length_mm: 10.0}",
                       "{inner_diameter_mm: 6.0, length_mm: 10.0, outer_diameter_mm: 6.5}", 1)
    assert bad != text
    (bom / "printed.yaml").write_text(bad)
    gen = tmp_path / "gen"
    shutil.copytree(out, gen)
    before = tree_digest(gen)
    # refused where the BOM is read, at the parameter the spacer generator names
    with pytest.raises(ValidationError,
                       match=r"printed\.yaml:\d+: parts\.spacer_id6_l10\.params\."
                             r"inner_diameter_mm: 6\.0 is not allowed by generator 'spacer'"):
        build(bom, gen, cache_dir=cache, progress=False)
    assert tree_digest(gen) == before
