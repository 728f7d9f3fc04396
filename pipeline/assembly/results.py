"""The assembly's results of a design, computed once and kept in the store.

:func:`assembly_results` gathers what the gate, ``pdw assembly``, the report and the
release ask of the assembled robot: the interference at the zero pose, the intersections at
the gait's most bent poses, the clearances along the gait, and the glTF model. They are
stored (the ``assembly`` kind of :class:`pipeline.core.store.Store`) under a key of the BOM's
bytes, the planar walker, the code and the libraries, so a second run with nothing changed
reads them back instead of finding the gait and moving the parts again. The zero-pose
interference is stored under a key of the geometry alone (:func:`interference_key`), so a
mass-only edit reads it back too.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path

from parts.fits import FitKind
from pipeline.assembly.clearance import (ClearanceReport, ClearanceRow, FootGap, LegGap,
                                         clearance_report)
from pipeline.assembly.interference import (FitResult, InterferenceReport, Intersection,
                                            PoseInterference, gait_interference,
                                            interference_inputs_sha256, interference_of,
                                            interference_report, zero_pose_solids)
from pipeline.assembly.scene import assembly_glb
from pipeline.core.cache import digest, jsonable, library_versions, sources_sha256
from pipeline.core.errors import PdwError
from pipeline.core.memo import per_object
from pipeline.core.store import Store

ASSEMBLY_KIND = "assembly"
RESULTS_VERSION = 1
REPO_ROOT = Path(__file__).resolve().parents[2]
CODE_PATTERNS = ("pipeline/**/*.py", "parts/**/*.py")


@dataclass(frozen=True)
class AssemblyResults:
    """``interference`` (zero pose), ``gait`` (the gait poses' intersections), ``clearance``
    and ``glb``; the last three are None, with ``no_gait`` saying why, when the design has no
    gait to move the parts along."""

    interference: InterferenceReport
    gait: tuple[PoseInterference, ...] | None
    clearance: ClearanceReport | None
    glb: bytes | None
    no_gait: str | None = None


def results_key(design) -> str:
    """The store key of ``design``'s results (module docstring)."""
    return digest({"version": RESULTS_VERSION, "bom": design.bom.hash,
                   "walker": jsonable(design.walker),
                   "code": sources_sha256(REPO_ROOT, CODE_PATTERNS),
                   "libraries": library_versions()})


def _fit(d: dict) -> FitResult:
    return FitResult(d["inner"], d["outer"], FitKind(d["kind"]), d["clearance_mm"],
                     tuple(d["band_mm"]), d["line"])


def _interference_of(d: dict) -> InterferenceReport:
    return InterferenceReport(tuple(Intersection(**x) for x in d["intersections"]),
                              tuple(_fit(f) for f in d["fits"]), d["solids"],
                              d["pairs_checked"],
                              tuple(tuple(p) for p in d["point_masses"]))


def _pose_of(d: dict) -> PoseInterference:
    return PoseInterference(d["incline_deg"], d["stance"], d["phase"], d["what"],
                            tuple(Intersection(**x) for x in d["intersections"]),
                            tuple(_fit(f) for f in d["fits"]))


def _clearance_of(d: dict) -> ClearanceReport:
    rows = tuple(ClearanceRow(r["incline_deg"], LegGap(**r["leg"]),
                              FootGap(**{**r["foot"], "window": tuple(r["foot"]["window"])}),
                              r["evaluations"]) for r in d["rows"])
    return ClearanceReport(rows, d["leg_samples"], d["foot_samples"], d["search_mm"],
                           d["seconds"])


def _plain(obj) -> dict:
    return json.loads(json.dumps(dataclasses.asdict(obj), default=lambda e: e.value))


def _record(r: AssemblyResults) -> dict:
    return {"interference": _plain(r.interference),
            "gait": None if r.gait is None else [_plain(p) for p in r.gait],
            "clearance": None if r.clearance is None else _plain(r.clearance),
            "no_gait": r.no_gait}


def _from_record(d: dict, glb: bytes | None) -> AssemblyResults:
    return AssemblyResults(_interference_of(d["interference"]),
                           None if d["gait"] is None else tuple(_pose_of(p) for p in d["gait"]),
                           None if d["clearance"] is None else _clearance_of(d["clearance"]),
                           glb, d["no_gait"])


def interference_key(bom, solids) -> str:
    """The store key of the zero-pose interference of ``solids`` (the zero-pose solids of
    ``bom``): a digest of what it is computed from
    (:func:`~pipeline.assembly.interference.interference_inputs_sha256`: geometry, not
    masses), the code and the libraries."""
    return digest({"version": RESULTS_VERSION, "result": "zero-pose interference",
                   "inputs": interference_inputs_sha256(bom, solids),
                   "code": sources_sha256(REPO_ROOT, CODE_PATTERNS),
                   "libraries": library_versions()})


def stored_interference(design, store: Store | None = None) -> InterferenceReport:
    """The zero-pose interference of ``design``: read from ``store`` under
    :func:`interference_key` when it holds it (a design of the same geometry: after a
    mass-only edit), else computed and put there; computed when ``store`` is None or
    disabled."""
    if store is None or not store.enabled:
        return interference_report(design)
    solids = zero_pose_solids(design)
    return store.through_json(interference_key(design.bom, solids),
                              lambda: interference_of(design.bom, solids), _plain,
                              _interference_of)


def compute_results(design, store: Store | None = None) -> AssemblyResults:
    """Every assembly result of ``design``, computed (``store``: where the zero-pose
    interference may be read from, :func:`stored_interference`)."""
    inter = stored_interference(design, store)
    try:
        return AssemblyResults(inter, gait_interference(design), clearance_report(design),
                               assembly_glb(design))
    except PdwError as e:
        return AssemblyResults(inter, None, None, None, str(e))


@per_object
def assembly_results(design, cache: bool = True) -> AssemblyResults:
    """:func:`compute_results` of ``design``, read from the store when it holds them
    (``cache`` False: neither read nor write it); kept for each design while it lives (a
    Design is immutable; ``assembly_results.put`` keeps one computed in another
    process)."""
    store = Store(ASSEMBLY_KIND, True if cache else None)
    key = results_key(design) if store.enabled else None
    if key is not None:
        record = store.get_json(key)
        glb = store.get_bytes(key, "glb")
        if isinstance(record, dict) and (glb is not None or record.get("no_gait")):
            try:
                return _from_record(record, glb)
            except (KeyError, TypeError, ValueError):
                pass        # an entry of another layout: computed again
    r = compute_results(design, store)
    if key is not None:
        with store.writing():
            if r.glb is not None:
                store.put_bytes(key, "glb", r.glb)
            store.put_json(key, _record(r))
    return r


__all__ = ["ASSEMBLY_KIND", "AssemblyResults", "assembly_results", "compute_results",
           "interference_key", "results_key", "stored_interference"]
