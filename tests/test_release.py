"""`pdw parts` checks before it releases: a design that fails the gate leaves the released
STL, params.yaml and massprops.json as they were and goes to ``candidate/``; a passing one
replaces them (and removes a former candidate); ``--no-check`` releases without the gate and
the report says so; one gate result serves `pdw parts` and the `pdw report` after it.

The fast tests stand a known CheckReport in for the gate (the gate itself is tested in
test_envelope*.py); the slow one runs the real gate on a design with shanks 20 mm short."""

from __future__ import annotations

import hashlib
import html
import json
import os
import shutil
import signal
import subprocess
import sys
from argparse import Namespace
from pathlib import Path

import pytest

from pipeline.cli import main
from pipeline.cli import maps as cli_maps
from pipeline.cli import parts as cli_parts
from pipeline.core.atomic import dumps_json
from pipeline.core.outputs import KILL_ENV
from pipeline.design.build import CANDIDATE_DIR, compute
from pipeline.report.inputs import (NotAvailable, Provenance, Release, ReportInputs,
                                    read_previous, read_stress, release_of)
from pipeline.report.render import MD_FILE, collect, render
from pipeline.stability.envelope import (GATE_NOT_RUN, CheckReport, Criterion, Gate,
                                         LegAlignment, Margin, stored_maps)
from pipeline.stability.maps import MapCache, MapOptions

REPO = Path(__file__).resolve().parents[1]
PROVENANCE = Provenance((("bom", "0" * 64),), "1" * 64, {"python": "3"}, {"gate": "test"})
SPACER = "params: {inner_diameter_mm: 4.0, length_mm: 21.0, outer_diameter_mm: 8.0}"

PASSING = CheckReport([Criterion("walks on the required inclines", "yes", "yes", True)])
FAILING = CheckReport([
    Criterion("walks on the required inclines", "no (-3.5 deg falls)", "yes", False,
              "falls backward at -3.5 deg"),
    Criterion("min stress safety factor", "2.5", ">= 2", True, gate=Gate.STRESS)])


def snapshot(folder: Path) -> dict[str, str]:
    return {p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def released(folder: Path) -> dict[str, str]:
    """The released set: everything but the candidate folder."""
    return {k: v for k, v in snapshot(folder).items() if not k.startswith(CANDIDATE_DIR + "/")}


@pytest.fixture(scope="module")
def boms(tmp_path_factory):
    """The repository's BOM and a copy with one spacer 1 mm longer (one STL, params.yaml and
    massprops.json differ)."""
    root = tmp_path_factory.mktemp("release-boms")
    edited = root / "edited"
    shutil.copytree(REPO / "bom", edited)
    p = edited / "printed.yaml"
    text = p.read_text()
    assert text.count(SPACER) == 1
    p.write_text(text.replace(SPACER, SPACER.replace("21.0", "22.0")))
    return REPO / "bom", edited


def gate_returns(monkeypatch, report):
    calls = []

    def gate(design, args, maps_dir, walker=None, side=None):
        calls.append(design)
        return report
    monkeypatch.setattr(cli_parts, "run_gate", gate)
    return calls


def test_a_failing_design_leaves_the_released_outputs_and_goes_to_candidate(
        boms, tmp_path, monkeypatch, capsys):
    bom, edited = boms
    out = tmp_path / "gen"
    gate_returns(monkeypatch, PASSING)
    assert main(["parts", "--bom", str(bom), "--out", str(out)]) == 0
    before = snapshot(out)
    assert "gate passed: released" in capsys.readouterr().out

    calls = gate_returns(monkeypatch, FAILING)
    assert main(["parts", "--bom", str(edited), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert len(calls) == 1
    assert "the gate FAILED (walks on the required inclines)" in err
    assert "FAIL walks on the required inclines: no (-3.5 deg falls)" in err
    assert f"{out / CANDIDATE_DIR}/" in err
    assert released(out) == before                       # byte for byte, STLs included
    candidate = compute(edited, progress=False)
    for rel, data in candidate.files.items():
        assert (out / CANDIDATE_DIR / rel).read_bytes() == data, rel
    assert (out / "params.yaml").read_bytes() != candidate.files["params.yaml"]
    assert release_of(candidate, out) is Release.CANDIDATE

    # the design fixed (here: the gate passes): released, and the candidate folder is gone
    gate_returns(monkeypatch, PASSING)
    assert main(["parts", "--bom", str(edited), "--out", str(out)]) == 0
    assert not (out / CANDIDATE_DIR).exists()
    assert release_of(candidate, out) is Release.RELEASED


def test_no_check_releases_a_failing_design_without_running_the_gate(
        boms, tmp_path, monkeypatch, capsys):
    bom, edited = boms
    out = tmp_path / "gen"
    calls = gate_returns(monkeypatch, FAILING)
    assert main(["parts", "--no-check", "--bom", str(edited), "--out", str(out)]) == 0
    assert calls == []
    assert "without the gate (--no-check)" in capsys.readouterr().out
    assert release_of(compute(edited, progress=False), out) is Release.RELEASED


def test_bad_input_exits_2_before_the_gate(tmp_path, monkeypatch, capsys):
    calls = gate_returns(monkeypatch, PASSING)
    bom = tmp_path / "bom"
    shutil.copytree(REPO / "bom", bom)
    (bom / "bought.yaml").write_text("parts: [unclosed\n")
    assert main(["parts", "--bom", str(bom), "--out", str(tmp_path / "gen")]) == 2
    assert calls == [] and not (tmp_path / "gen").exists()


def test_the_report_says_where_the_outputs_are_and_whether_they_were_checked(built, tmp_path):
    """The verdict's first line: released, not released (candidate), or unchecked."""
    cases = {(Release.RELEASED, True): "released: generated/ holds the STL files",
             (Release.CANDIDATE, True): "NOT released: the gate failed",
             (Release.RELEASED, False): "released WITHOUT the gate"}
    for (where, checked), text in cases.items():
        check = FAILING if where is Release.CANDIDATE else (
            PASSING if checked else CheckReport([GATE_NOT_RUN]))
        inputs = ReportInputs(
            design=built, check=check, provenance=PROVENANCE, release=where, checked=checked,
            maps=stored_maps(built.walker, built.bom.targets, MapOptions(), MapCache(None),
                             tmp_path / "maps"),
            sweep=NotAvailable("gait section disabled (--no-gait)"),
            comparison=NotAvailable("no compare3d.json"), stress=read_stress(tmp_path),
            previous=read_previous(tmp_path), thumbnails=False)
        rep = render(collect(inputs))
        line = next(l for l in rep.md.splitlines() if l.startswith("- outputs: "))
        assert text in line, (where, checked, line)
        assert html.escape(text) in rep.html
        if not checked:
            assert "- walking envelope: **UNKNOWN**" in rep.md
            assert "not run (--no-check)" in rep.md


# ----------------------------------------------------------------------------- one gate
def test_a_gate_record_rebuilds_the_report_exactly():
    report = CheckReport(
        [Criterion("walks", "yes", "yes", True),
         Criterion("stress", "1.5", ">= 2", False, "outer knee", Gate.STRESS)],
        [Margin("k", "N m/rad", 880.0, 400.0, 12.5, 30.0, True, False, 10.0, "map", "falls",
                False)],
        3.25,
        {"outer": LegAlignment((0.001, 0.2), (0.0, 0.3), -0.0145, 0.21),
         "inner": LegAlignment((0.002, 0.2), (0.0, 0.3), -0.0125, 0.22)})
    # through the store's JSON, which sorts keys: the legs come back in their order
    again = CheckReport.from_record(json.loads(dumps_json(report.to_record())))
    assert again.to_dict() == report.to_dict()
    assert again.alignments == report.alignments and again.criteria == report.criteria
    assert list(again.alignments) == ["outer", "inner"]


def _gate_args(bom: Path, **kw) -> Namespace:
    base = dict(bom=bom, steps=30, confirm_tol=None, engine="fast", incline_step=0.5,
                no_robust=False, only=None, set=None, no_cache=False, jobs=1)
    return Namespace(**{**base, **kw})


def test_one_gate_result_serves_parts_and_the_report_after_it(built, tmp_path, monkeypatch):
    """The second run of the gate with the same inputs is read from the store; a changed
    BOM file, stored maps or option, or --no-cache, computes it again."""
    monkeypatch.setenv("PDW_CACHE_DIR", str(tmp_path / "cache"))
    computed = []

    def compute_gate(design, args, maps_dir, walker, side=None):
        computed.append(args)
        return FAILING
    monkeypatch.setattr(cli_maps, "_compute_gate", compute_gate)
    bom = tmp_path / "bom"
    shutil.copytree(REPO / "bom", bom)
    maps_dir = tmp_path / "gen" / "maps"
    args = _gate_args(bom)
    first = cli_maps.run_gate(built, args, maps_dir)
    again = cli_maps.run_gate(built, args, maps_dir)
    assert len(computed) == 1 and again.to_dict() == first.to_dict() == FAILING.to_dict()
    cli_maps.run_gate(built, _gate_args(bom, steps=20), maps_dir)
    assert len(computed) == 2
    (bom / "targets.yaml").write_text((bom / "targets.yaml").read_text() + "\n# edited\n")
    cli_maps.run_gate(built, args, maps_dir)
    assert len(computed) == 3
    maps_dir.mkdir(parents=True)
    (maps_dir / "maps.json").write_text("{}\n")
    cli_maps.run_gate(built, args, maps_dir)
    assert len(computed) == 4
    cli_maps.run_gate(built, args, maps_dir)
    assert len(computed) == 4
    cli_maps.run_gate(built, _gate_args(bom, no_cache=True), maps_dir)
    assert len(computed) == 5


# ----------------------------------------------------------------------------- killed
FAILING_PARTS = """
import sys
from pipeline.cli import main, parts
from pipeline.stability.envelope import CheckReport, Criterion
parts.run_gate = lambda *a, **k: CheckReport([Criterion("walks", "no", "yes", False)])
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize("stage", ["file-1", pytest.param("staged", marks=pytest.mark.slow),
                                   "swapped"])
def test_a_failing_release_killed_never_touches_the_released_set(boms, tmp_path, stage,
                                                                 monkeypatch):
    bom, edited = boms
    out = tmp_path / "gen"
    gate_returns(monkeypatch, PASSING)
    assert main(["parts", "--bom", str(bom), "--out", str(out)]) == 0
    before = released(out)
    r = subprocess.run([sys.executable, "-c", FAILING_PARTS, "parts", "--bom", str(edited),
                        "--out", str(out)], cwd=REPO, capture_output=True, text=True,
                       env=dict(os.environ, **{KILL_ENV: stage}), timeout=600)
    assert r.returncode == -signal.SIGKILL, r.stderr
    assert released(out) == before
    candidate = {k for k in snapshot(out) if k.startswith(CANDIDATE_DIR + "/")}
    design = compute(edited, progress=False)
    expected = {f"{CANDIDATE_DIR}/{rel}"
                for rel in {**design.files, **cli_parts.release_files(design)}}
    assert candidate == (expected if stage == "swapped" else set())


# ----------------------------------------------------------------------------- real gate
@pytest.mark.slow
def test_make_parts_on_short_shanks_fails_keeps_the_release_and_reports_the_criterion(
        tmp_path, capsys):
    """Both shanks 20 mm short through the BOM: the real gate fails the walks on the
    required inclines; released files unchanged, candidate written, exit 1; the report
    after it (the same gate result) names the criterion and says where the files are."""
    bom = tmp_path / "short"
    shutil.copytree(REPO / "bom", bom)
    p = bom / "assembly.yaml"
    text = p.read_text()
    assert text.count("length_mm: 324") == 2
    p.write_text(text.replace("length_mm: 324", "length_mm: 304"))
    out = tmp_path / "gen"
    shutil.copytree(REPO / "generated", out, ignore=shutil.ignore_patterns(CANDIDATE_DIR))
    before = released(out)
    gate = ["--jobs", "1", "--steps", "5"]
    assert main(["parts", "--bom", str(bom), "--out", str(out), *gate]) == 1
    err = capsys.readouterr().err
    assert "walks on the required inclines" in err
    after = released(out)
    assert {k: after[k] for k in before if not k.startswith("report")} == {
        k: v for k, v in before.items() if not k.startswith("report")}
    assert (out / CANDIDATE_DIR / "params.yaml").is_file()
    assert main(["report", "--bom", str(bom), "--out", str(out), "--no-gait",
                 "--no-thumbnails", *gate]) == 0
    md = (out / MD_FILE).read_text()
    assert "- outputs: NOT released: the gate failed" in md
    assert "FAIL walks on the required inclines" in md
