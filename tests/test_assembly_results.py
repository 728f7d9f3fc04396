"""The assembly results' stored form: a record read back equals what was stored, and the
key changes with the walker (a design rebuilt with other masses is not served stale)."""

from __future__ import annotations

import json
from dataclasses import replace

from parts.fits import FitKind
from pipeline.assembly import results as R
from pipeline.assembly.clearance import ClearanceReport, ClearanceRow, FootGap, LegGap
from pipeline.assembly.interference import (FitResult, InterferenceReport, Intersection,
                                            PoseInterference)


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
