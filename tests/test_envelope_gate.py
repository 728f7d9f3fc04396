"""``pdw check`` and ``pdw maps`` end to end on copies of the default BOM (kneed walker)."""

import json
import os
import re
import shutil
from pathlib import Path

import pytest

from pipeline.cli import main

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True)
def _parts_cache(monkeypatch):
    # printed parts are cached by content: reuse the repository's cache for BOM copies
    monkeypatch.setenv("PDW_CACHE_DIR", os.environ.get("PDW_CACHE_DIR",
                                                       str(REPO / ".cache" / "pdw")))


def _bom_copy(tmp_path, edits: dict[str, tuple[str, str]]) -> Path:
    bom = tmp_path / "bom"
    shutil.copytree(REPO / "bom", bom)
    for fname, (old, new) in edits.items():
        p = bom / fname
        text = p.read_text()
        assert old in text, (fname, old)
        p.write_text(text.replace(old, new, 1))
    return bom


def _check(bom, capsys, *extra):
    rc = main(["check", "--bom", str(bom), "--jobs", "1", "--no-cache", "--steps", "5",
               "--only", "k", *extra])
    out = capsys.readouterr()
    return rc, out.out, out.err


SHORT_SHANK = ["--set", "outer.L_B=0.304", "--set", "inner.L_B=0.304"]   # design - 20 mm


@pytest.mark.slow
def test_gate_fails_when_the_shank_leaves_its_walking_range(capsys):
    """20 mm shorter shanks scuff (swing-foot clearance): the gate names the failure.
    (The knee stiffness is no such lever: the k map is flat, k = 5 N m/rad still walks.)"""
    rc, out, err = _check(REPO / "bom", capsys, "--json", *SHORT_SHANK)
    assert rc == 1
    doc = json.loads(out)
    assert not doc["passed"] and "walks on the required inclines" in doc["failed"]
    assert "pdw check FAILED" in err and "walks on the required inclines" in err
    k = next(m for m in doc["margins"] if m["parameter"] == "k")
    assert not k["passed"] and k["reason"] == "the design does not walk"


@pytest.mark.slow
def test_gate_contrast_default_passes_short_shank_fails(capsys):
    rc, out, err = _check(REPO / "bom", capsys, "--json")
    doc = json.loads(out)
    assert "walks on the required inclines" not in doc["failed"]
    assert "margin k" not in doc["failed"]
    k = next(m for m in doc["margins"] if m["parameter"] == "k")
    assert k["passed"] and k["margin"] >= k["limit"]
    rc2, out2, _ = _check(REPO / "bom", capsys, "--json", *SHORT_SHANK)
    assert rc2 == 1 and "margin k" in json.loads(out2)["failed"]


def test_maps_cli_tiny_grid_writes_png_json_and_caches(tmp_path, capsys, monkeypatch):
    bom = _bom_copy(tmp_path, {"targets.yaml": (
        "map_incline_deg: {start: 0.0, stop: -6.0, step: -0.1}",
        "map_incline_deg: {start: -1.4, stop: -3.6, step: -1.1}")})
    t = (bom / "targets.yaml").read_text()
    t = re.sub(r"I_H:  \{unit: kg\*m\^2, nominal: 0.0, range: \[0.0, 1.0\], step: 0.05\}",
               "I_H:  {unit: kg*m^2, nominal: 0.0, range: [0.0, 1.0], step: 0.5}", t)
    (bom / "targets.yaml").write_text(t)
    # an empty store for the maps, sharing the repository's parts cache
    parts = Path(os.environ["PDW_CACHE_DIR"]) / "parts"
    parts.mkdir(parents=True, exist_ok=True)
    store = tmp_path / "store"
    store.mkdir()
    (store / "parts").symlink_to(parts, target_is_directory=True)
    monkeypatch.setenv("PDW_CACHE_DIR", str(store))
    out = tmp_path / "maps"
    args = ["maps", "--bom", str(bom), "--only", "I_H", "--jobs", "1", "--steps", "3",
            "--out", str(out)]
    assert main(args) == 0
    first = capsys.readouterr().out
    assert "(cached)" not in first
    png = (out / "I_H.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    doc = json.loads((out / "maps.json").read_text())
    m = doc["maps"]["I_H"]
    assert len(m["incline"]["incline_deg"]) == 3
    assert m["incline"]["incline_deg"][0] == pytest.approx(-1.4)
    assert len(m["labels"]) == len(m["parameter"]["values"]) >= 2
    assert all(0.0 <= v <= 1.0 for v in m["parameter"]["values"])
    assert main(args) == 0
    assert "(cached)" in capsys.readouterr().out


def test_required_ranges_are_a_gate_criterion_only_when_listed(built):
    """The default design's m_U lies outside Table 3-2's range: listing it in
    ``in_range_required`` fails the gate with that criterion; the default (empty list)
    shows no such row."""
    from dataclasses import replace

    from pipeline.stability.envelope import RANGE_CRITERION, StoredMaps, check_design

    cache = StoredMaps(REPO / "generated" / "maps" / "maps.json")
    targets = built.bom.targets
    assert targets.in_range_required == ()
    plain = check_design(built.walker, targets, cache=cache, only=["k"])
    assert RANGE_CRITERION not in [c.name for c in plain.criteria]
    strict = check_design(built.walker, replace(targets, in_range_required=("m_U", "L_B")),
                          cache=cache, only=["k"])
    row = next(c for c in strict.criteria if c.name == RANGE_CRITERION)
    assert row.passed is False and "outer.m_U" in row.detail and "L_B" not in row.detail
    assert RANGE_CRITERION in [c.name for c in strict.failed]
