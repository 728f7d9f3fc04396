"""What the report renders: the typed results of the other stages, and the readers of the
files those stages stored (the report computes none of them).

:class:`ReportInputs` holds the :class:`~pipeline.design.build.Design`, the gate's
:class:`~pipeline.stability.envelope.CheckReport` (the verdict, as ``pdw check`` prints it),
the stored stability maps, the design's gait against incline
(:class:`~pipeline.stability.sweep.GaitSweep`), the stored 3D comparison, the stored stress
results, the previous report's values and the provenance digests. An input that is
missing is a :class:`NotAvailable` with the reason, and its section says so.
"""

from __future__ import annotations

import enum
import hashlib
import json
import platform
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Mapping

from pipeline.core.cache import sources_sha256
from pipeline.design.build import CANDIDATE_DIR, MASSPROPS_FILE, PARAMS_FILE, Design
from pipeline.report.figures import NO_FIGURE_CACHE, FigureCache
from pipeline.sim3d.compare3d import COMPARE_FILE, StoredComparison
from pipeline.stability.disturbance import (BASIN_PNG, DISTURB_FILE, LIMITS_PNG, ROUGH_PNG,
                                            stored_document)
from pipeline.stability.envelope import CheckReport, StoredMap
from pipeline.stability.robust import ROBUST_FILE, RobustResult, stored_result
from pipeline.stability.sweep import GaitSweep
from pipeline.strength.stress import STRESS_JSON, StressReport, report_from_document

REPO_ROOT = Path(__file__).resolve().parents[2]
DATA_FILE = "report_data.json"
DATA_VERSION = 1
PACKAGES = ("numpy", "scipy", "matplotlib", "jinja2", "pyyaml", "trimesh", "manifold3d",
            "numba", "sympy", "scikit-fem", "tetgen", "pdw")


@dataclass(frozen=True)
class NotAvailable:
    """A missing input and why (a sentence)."""

    reason: str


@dataclass(frozen=True)
class StoredRobust:
    """``robust.json`` as ``pdw robust`` wrote it, and whether it is the default run of this
    design with its BOM's tolerances (``fresh``)."""

    result: RobustResult
    fresh: bool


@dataclass(frozen=True)
class StoredDisturbance:
    """``robustness/disturbance.json`` as ``pdw disturb --design`` wrote it (``doc``), whether
    its ``cache_key`` is the current design's (``fresh``), and its figures (path relative to
    the output folder, PNG bytes or None when missing)."""

    doc: Mapping
    fresh: bool
    images: tuple[tuple[str, bytes | None], ...] = ()


@dataclass(frozen=True)
class StoredStress:
    """``stress.json`` as ``pdw stress`` wrote it, as a
    :class:`~pipeline.strength.stress.StressReport` (its rows carry the thesis's Table 4-1
    peaks of ``bom/loads.yaml``; no FEA fields), and the field pictures it names (path
    relative to the output folder, PNG bytes or None when missing)."""

    report: StressReport
    images: tuple[tuple[str, bytes | None], ...] = ()


@dataclass(frozen=True)
class PreviousValues:
    """The flat values of the previous report (``report_data.json``) and where they are."""

    values: Mapping[str, Mapping]
    source: str


@dataclass(frozen=True)
class Provenance:
    """Digests of every input (label, sha256), of the pipeline's sources (``*.py`` and the
    report templates), the package versions and the report's settings (label → text)."""

    inputs: tuple[tuple[str, str], ...]
    pipeline_sha256: str
    versions: Mapping[str, str]
    settings: Mapping[str, str] = field(default_factory=dict)


class Release(str, enum.Enum):
    """Whose files the output folder holds: the reported design's (released), the design's
    only in ``candidate/`` (the gate failed, the released files are an earlier design's), or
    neither (not built since the BOM changed)."""

    RELEASED = "released"
    CANDIDATE = "candidate"
    NOT_BUILT = "not built"


def release_of(design: Design, out_dir: Path) -> Release:
    """Where ``out_dir`` holds the files ``pdw parts`` writes for ``design``."""
    def holds(root: Path) -> bool:
        return all((root / rel).is_file() and (root / rel).read_bytes() == data
                   for rel, data in design.files.items())
    if holds(Path(out_dir)):
        return Release.RELEASED
    if holds(Path(out_dir) / CANDIDATE_DIR):
        return Release.CANDIDATE
    return Release.NOT_BUILT


@dataclass(frozen=True)
class ReportTable:
    """A table another stage computed, shown as it is: ``columns`` (the header, and the
    keys of each row), ``rows`` (column → value: text, number, bool or None), an optional
    ``note`` under the title. ``key`` names the table in the page (``id``)."""

    key: str
    title: str
    columns: tuple[str, ...]
    rows: tuple[Mapping[str, object], ...]
    note: str = ""


@dataclass(frozen=True, eq=False)
class AssemblyInputs:
    """The assembly section's inputs: ``glb`` the assembled robot as a binary glTF
    (metres, +Y up, x forward; one named node per placed part with the extras ``part``,
    ``mass_g``, ``mass_source``, ``segment``), or why there is none; ``pose`` a phrase
    saying which pose it shows; ``tables`` the checks of the assembly (interference,
    clearance, printability) to show under it."""

    glb: bytes | NotAvailable = NotAvailable("no assembly model given")
    pose: str = ""
    tables: tuple[ReportTable, ...] = ()


@dataclass(frozen=True)
class RenderedGait:
    """The gait section as :func:`pipeline.report.sections.gait.section` gives it (its data
    and figures), rendered ahead of the report (in a process of its own while the gate
    runs, :func:`pipeline.report.sections.gait.rendered`): plain data and PNG bytes, so it
    crosses processes; the section hands it on unchanged."""

    data: dict
    figures: dict[str, bytes]


@dataclass(frozen=True, eq=False)
class ReportInputs:
    """Everything one report shows (module docstring). ``stale_generated``: the generated
    files (relative) that differ from the design's; ``thumbnails`` False skips the part
    pictures; ``release`` where the design's files are; ``checked`` False when the gate was
    not run (``--no-check``: ``check`` then holds only the row saying so); ``figures`` where
    the figures that depend on the design alone are read from when their inputs did not
    change (default: none, every figure drawn); ``assembly`` the 3D model and tables of
    the assembly section."""

    design: Design
    check: CheckReport
    maps: tuple[StoredMap, ...]
    sweep: GaitSweep | RenderedGait | NotAvailable
    comparison: StoredComparison | NotAvailable
    stress: StoredStress | NotAvailable
    previous: PreviousValues | NotAvailable
    provenance: Provenance
    robust: StoredRobust | NotAvailable = NotAvailable("no robustness result given")
    disturbance: StoredDisturbance | NotAvailable = NotAvailable(
        "no disturbance result given")
    stale_generated: tuple[str, ...] = ()
    thumbnails: bool = True
    release: Release = Release.RELEASED
    checked: bool = True
    figures: FigureCache = NO_FIGURE_CACHE
    assembly: AssemblyInputs = AssemblyInputs()


# ----------------------------------------------------------------------------- readers
def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def read_stress(out_dir: Path) -> StoredStress | NotAvailable:
    """``out_dir/stress.json`` (the layout of :func:`pipeline.strength.stress.report_document`)
    with the pictures it lists."""
    path = Path(out_dir) / STRESS_JSON
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError):
        return NotAvailable(f"{path.name} missing or unreadable (run `pdw stress`)")
    try:
        rep = report_from_document(doc)
    except (KeyError, TypeError, ValueError) as e:
        return NotAvailable(f"{path.name} unreadable: {type(e).__name__} {e}")
    images = []
    for rel in doc.get("images") or []:
        p = Path(out_dir) / rel
        images.append((str(rel), p.read_bytes() if p.is_file() else None))
    return StoredStress(rep, tuple(images))


def read_robust(design: Design, out_dir: Path, bom_dir: Path) -> StoredRobust | NotAvailable:
    """``out_dir/robust.json`` with its freshness for ``design`` (never computed)."""
    result, fresh = stored_result(design, out_dir, bom_dir)
    if result is None:
        return NotAvailable(f"{ROBUST_FILE} missing or unreadable (run `pdw robust`)")
    return StoredRobust(result, fresh)


def read_disturbance(design: Design, out_dir: Path) -> StoredDisturbance | NotAvailable:
    """``out_dir/robustness/disturbance.json`` with its figures and its freshness for
    ``design`` (never computed)."""
    doc, fresh = stored_document(design, out_dir)
    if doc is None:
        return NotAvailable(f"{DISTURB_FILE} missing or unreadable (run `pdw disturb --design`)")
    images = []
    for rel in (LIMITS_PNG, ROUGH_PNG, BASIN_PNG):
        p = Path(out_dir) / rel
        images.append((rel, p.read_bytes() if p.is_file() else None))
    return StoredDisturbance(doc, fresh, tuple(images))


def read_previous(out_dir: Path) -> PreviousValues | NotAvailable:
    """The values of the report last written into ``out_dir``."""
    try:
        snap = json.loads((Path(out_dir) / DATA_FILE).read_text())
    except (OSError, ValueError):
        snap = None
    if isinstance(snap, Mapping) and snap.get("version") == DATA_VERSION \
            and isinstance(snap.get("values"), Mapping):
        return PreviousValues(dict(snap["values"]), f"the previous report ({DATA_FILE})")
    return NotAvailable(f"no previous report ({DATA_FILE}) in the output folder")


def stale_generated(design: Design, out_dir: Path) -> tuple[str, ...]:
    """The generated files (params.yaml, massprops.json) in ``out_dir`` that differ from
    what ``pdw parts`` writes for ``design``."""
    return tuple(rel for rel in (PARAMS_FILE, MASSPROPS_FILE)
                 if not (Path(out_dir) / rel).is_file()
                 or (Path(out_dir) / rel).read_bytes() != design.files[rel])


def pipeline_sha256(root: Path = REPO_ROOT) -> str:
    """sha256 over the pipeline's Python sources, report templates and the 3D viewer's
    bundle (path and bytes)."""
    return sources_sha256(root, ("pipeline/**/*.py", "pipeline/report/templates/*.j2",
                                 "pipeline/report/viewer/viewer.bundle.js"))


def versions() -> dict[str, str]:
    """Python's and the installed packages' versions."""
    out = {"python": platform.python_version()}
    for pkg in PACKAGES:
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            pass
    return out


def provenance(design: Design, out_dir: Path, maps_dir: Path,
               settings: Mapping[str, str] | None = None) -> Provenance:
    """Digests of the BOM files, of the design's generated files and of the stored results
    the report reads (stress, maps, 3D comparison, robustness, disturbance), labelled
    without their folder."""
    bom = design.bom
    inputs = [(Path(p).name, _sha(Path(p).read_bytes())) for p in bom.source_files]
    inputs.append(("BOM (combined)", bom.hash))
    for rel in (PARAMS_FILE, MASSPROPS_FILE):
        inputs.append((f"{rel} (fresh build)", _sha(design.files[rel])))
    for label, p in ((STRESS_JSON, Path(out_dir) / STRESS_JSON),
                     ("maps/maps.json", Path(maps_dir) / "maps.json"),
                     (COMPARE_FILE, Path(out_dir) / COMPARE_FILE),
                     (ROBUST_FILE, Path(out_dir) / ROBUST_FILE),
                     (DISTURB_FILE, Path(out_dir) / DISTURB_FILE)):
        if p.is_file():
            inputs.append((label, _sha(p.read_bytes())))
    return Provenance(tuple(inputs), pipeline_sha256(), versions(), dict(settings or {}))


__all__ = ["AssemblyInputs", "DATA_FILE", "DATA_VERSION", "NotAvailable", "ReportTable", "PreviousValues", "Provenance", "Release",
           "RenderedGait", "ReportInputs", "StoredDisturbance", "StoredRobust", "StoredStress",
           "pipeline_sha256", "provenance", "read_disturbance",
           "read_previous", "read_robust", "read_stress", "release_of", "stale_generated",
           "versions"]
