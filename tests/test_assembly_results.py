"""The assembly results' stored form: a record read back equals what was stored, and the
key changes with the walker (a design rebuilt with other masses is not served stale); the
zero-pose interference is keyed by the geometry alone (a mass edit reads it back)."""

from __future__ import annotations

import json
import re
import shutil
from dataclasses import replace
from pathlib import Path

from parts.fits import FitKind
from pipeline.assembly import results as R
from pipeline.assembly.clearance import ClearanceReport, ClearanceRow, FootGap, LegGap
from pipeline.assembly.interference import (FitResult, InterferenceReport, Intersection,
                                            PoseInterference, interference_report,
                                            zero_pose_solids)
from pipeline.core.store import Store
from pipeline.design.build import compute


def _results(glb=b"glTF..."):
    fit = FitResult("hip/hip shaft", "outer_thigh/hip bearings", FitKind.LINE_TO_LINE,
                    -0.0012, (-0.02, 0.02), 31)
    inter = InterferenceReport((Intersection("a/x", "b/y", 12.5),), (fit,), 187, 331,
                               (("hip/screws", "screw_m3x10", 8),))
    pose = PoseInterference(-2.5, "outer", 0.0517, "swing knee most flexed", (), (fit,))
    row = ClearanceRow(-2.5, LegGap(21.65, "outer", 0.31, "inner_thigh/hip piece",
                                    "outer_thigh/CF tube", False),
                       FootGap(6.11, "inner", 0.57, 6.1, (0.2, 0.9)), 412)
    return R.AssemblyResults(inter, (pose,), ClearanceReport((row,), seconds=3.5), glb)


def test_a_record_reads_back_to_the_same_results():
    r = _results()
    record = json.loads(json.dumps(R._record(r)))          # through the stored JSON
    back = R._from_record(record, r.glb)
    assert back == r
    assert back.interference.fits[0].kind is FitKind.LINE_TO_LINE


def test_a_design_without_gait_reads_back_as_such():
    r = R.AssemblyResults(_results().interference, None, None, None, "no gait at -3 deg")
    back = R._from_record(json.loads(json.dumps(R._record(r))), None)
    assert back == r and back.no_gait == "no gait at -3 deg"


class _Design:
    def __init__(self, walker, bom_hash="0" * 64):
        self.walker = walker
        self.bom = type("B", (), {"hash": bom_hash})()


def test_the_key_follows_the_walker_and_the_bom():
    from pipeline.model import thesis_nominal
    w = thesis_nominal()
    base = R.results_key(_Design(w))
    assert R.results_key(_Design(w)) == base
    assert R.results_key(_Design(replace(w, M=w.M * 1.01))) != base
    assert R.results_key(_Design(w, "1" * 64)) != base


# ------------------------------------------------------- the zero pose, keyed by geometry
BOM = Path(__file__).resolve().parents[1] / "bom"


def _mass_edited(tmp_path: Path):
    """The design of bom/ with the hip weight 10 % heavier (no geometry changes)."""
    bom = tmp_path / "bom"
    shutil.copytree(BOM, bom)
    p = bom / "bought.yaml"
    text, n = re.subn(r"^(  hip_weight:(?:\n    .*)*?\n    mass_g: )([0-9.]+)$",
                      lambda m: f"{m.group(1)}{float(m.group(2)) * 1.1:.1f}",
                      p.read_text(), count=1, flags=re.M)
    assert n == 1
    p.write_text(text)
    return compute(bom, progress=False)


def test_the_zero_pose_key_is_the_geometry_not_the_masses(built, tmp_path):
    edited = _mass_edited(tmp_path)
    assert edited.bom.hash != built.bom.hash and edited.walker.M != built.walker.M
    solids = zero_pose_solids(built)
    key = R.interference_key(built.bom, solids)
    assert R.interference_key(edited.bom, zero_pose_solids(edited)) == key
    # any solid moved, dropped or renamed is another key
    moved = list(solids)
    moved[3] = replace(moved[3], solid_mm=moved[3].solid_mm.translate((0.0, 0.0, 0.01)))
    assert R.interference_key(built.bom, moved) != key
    assert R.interference_key(built.bom, solids[:-1]) != key
    renamed = list(solids)
    renamed[0] = replace(renamed[0], placed=replace(renamed[0].placed, label="other"))
    assert R.interference_key(built.bom, renamed) != key


def test_a_mass_edit_reads_the_zero_pose_interference_back(built, tmp_path, monkeypatch):
    store = Store(R.ASSEMBLY_KIND, tmp_path / "cache")
    first = R.stored_interference(built, store)
    assert first == interference_report(built)          # computed, and stored
    edited = _mass_edited(tmp_path)

    def recomputed(*args):
        raise AssertionError("the zero-pose interference was computed again")
    monkeypatch.setattr(R, "interference_of", recomputed)
    assert R.stored_interference(edited, store) == first
    # without a store it is computed (here: the patched computation is not reached,
    # interference_report of the edited design is)
    assert R.stored_interference(edited, Store(R.ASSEMBLY_KIND, None)) == \
        interference_report(edited)
