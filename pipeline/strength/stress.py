"""Fall-load stress margins: every case of ``bom/loads.yaml`` against its strength.

- Fall load ``F = design.fall_load_n = fall_load_factor × total mass × g`` (factor from
  ``bom/targets.yaml``, total mass the sum of the five segments' masses of the
  :class:`pipeline.design.build.Design`, so it follows the BOM, not the 3.7 kg of the thesis;
  g the design walker's).
- Linear in F: every case is computed at unit load (1 N total along the case's direction)
  and scaled by its ``share × F``. Stresses, strains, displacements, their peaks and 99th
  percentiles are proportional to the load, so safety factor = strength / (σ_unit · F) and
  a refinement study's relative change (a ratio) does not depend on F
  (:mod:`pipeline.strength.fea`, :mod:`pipeline.strength.beams`). The unit-load FEA
  solutions are cached per geometry, material, load case (direction, regions) and mesh
  options, not the magnitude (:mod:`pipeline.strength.stresscache`): an edit that changes
  only masses re-solves nothing.
- Shafts (``beams:``): beam theory (:mod:`pipeline.strength.beams`): axial ``share × F`` plus
  transverse point loads on a shaft on two supports (overhangs allowed, statically
  determinate); σ_vm = sqrt((|σ_a| + σ_b)² + 3τ²) (conservative); safety factor = yield /
  σ_vm (strength of the shaft's material, yield if given).
- Printed parts (``fea:``): :mod:`pipeline.strength.fea`, a mesh-refinement study per part
  (``refine_levels`` meshes); the reported stress is the robust peak of the finest mesh
  (99th percentile of the element vertex maxima), the peak is reported too. Safety
  factor = tensile strength × ``printed_strength_knockdown`` / robust peak. TPU parts
  (material ``tpu``): the peak equivalent strain, safety factor = allowable strain /
  strain. Linear elasticity with traction loads: stresses do not depend on E.
- Verdict: every safety factor ≥ ``stress_safety_factor`` of the targets.

The element fields of the finest meshes (for the PNGs) are cached beside the scalars as
``.npz``, at unit load too. Units: SI inside; the report (JSON, table) is in MPa, mm and N.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Mapping, Sequence

import matplotlib
import numpy as np

from parts.registry import build_part
from pipeline.core.atomic import dumps_json
from pipeline.core.executors import process_pool
from pipeline.core.outputs import OutputSet
from pipeline.core.numbers import round_floats
from pipeline.core.store import Store
from pipeline.design.bom import Bom, BoughtPart, PrintedPart
from pipeline.design.build import Design
from pipeline.strength import beams, fea, stresscache
from pipeline.strength.loads import BeamCase, FeaCase, LoadCases, Settings, load_cases

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

SIG = 4   # significant digits in stress.json
STRESS_JSON = "stress.json"
PLOT_DIR = "stress"
UNIT_LOAD_N = 1.0  # the load every case is computed at, N


# --------------------------------------------------------------------------- beams
def two_support_beam(supports_m: Sequence[float], loads: Sequence[tuple[float, float]]
                     ) -> tuple[beams.BeamLoads, tuple[float, float]]:
    """Largest |M| and |V| of a beam on two simple supports with transverse point loads.

    Parameters
    ----------
    supports_m : two positions along the beam, m.
    loads : (position m, force N) pairs, forces in one transverse direction (overhangs
        beyond the supports allowed).

    Returns
    -------
    (BeamLoads(max |M| N·m, max |V| N), (reaction at supports_m[0], at supports_m[1]) N)
    with reactions opposing the loads (statics: ΣF = 0, ΣM = 0).
    """
    s1, s2 = float(supports_m[0]), float(supports_m[1])
    if s1 == s2:
        raise ValueError("the two supports coincide")
    total = sum(p for _, p in loads)
    r2 = sum(p * (z - s1) for z, p in loads) / (s2 - s1)
    r1 = total - r2
    forces = sorted([(z, -p) for z, p in loads] + [(s1, r1), (s2, r2)])  # + = reaction side
    m_max = v_max = 0.0
    shear = 0.0
    for i, (z, _) in enumerate(forces):
        moment = sum(f * (z - zj) for zj, f in forces[:i])
        m_max = max(m_max, abs(moment))
        shear += forces[i][1]
        if i < len(forces) - 1:
            v_max = max(v_max, abs(shear))
    return beams.BeamLoads(m_max, v_max), (r1, r2)


def section_of(part: BoughtPart) -> beams.CircularSection:
    """Circular section of a bought cylinder/tube part."""
    g = part.geometry
    if g.kind.value == "cylinder":
        return beams.solid_shaft(g.diameter_m)
    return beams.tube(g.outer_diameter_m, g.inner_diameter_m)


@dataclass(frozen=True)
class BeamResult:
    """A shaft case under a fall load: stresses (Pa), the largest internal loads (N·m, N;
    None when axial only) and the axial force (N)."""

    case: BeamCase
    stress: beams.ShaftStress
    loads: beams.BeamLoads | None
    axial_n: float

    def scaled(self, factor: float) -> "BeamResult":
        """This case with the fall load × ``factor`` (>= 0): every load and stress × factor."""
        return BeamResult(self.case, self.stress.scaled(factor),
                          None if self.loads is None else self.loads.scaled(factor),
                          self.axial_n * factor)


def unit_beam(case: BeamCase, bom: Bom) -> BeamResult:
    """``case`` under a fall load of :data:`UNIT_LOAD_N` (1 N)."""
    part = bom.bought[case.shaft]
    section = section_of(part)
    axial = case.axial_share * UNIT_LOAD_N
    bl = None
    if case.supports:
        bl, _ = two_support_beam([s.z_m for s in case.supports],
                                 [(p.z_m, p.share * UNIT_LOAD_N) for p in case.loads])
    st = beams.shaft_stress(section, part.material.strength_pa, axial_n=axial, loads=bl)
    return BeamResult(case, st, bl, axial)


def analyse_beam(case: BeamCase, bom: Bom, load_n: float) -> BeamResult:
    """``case`` under the fall load ``load_n`` (N): the unit-load result × ``load_n``."""
    return unit_beam(case, bom).scaled(load_n / UNIT_LOAD_N)


# --------------------------------------------------------------------------- FEA
def mesh_options(settings: Settings, volume_mm3: float, level: int) -> fea.MeshOptions:
    """Mesh options of refinement ``level`` (0 = coarsest)."""
    v0 = volume_mm3 / settings.target_elements
    return fea.MeshOptions(max_volume_mm3=v0 * settings.refine_factor ** level,
                           min_ratio=settings.min_ratio,
                           min_dihedral_deg=settings.min_dihedral_deg,
                           preserve_surface=settings.preserve_surface)


@dataclass(frozen=True, eq=False)
class FeaJob:
    """Everything the unit-load study of one FEA case depends on (picklable: it is what a
    worker process receives). ``vertices_mm``/``faces``: the part's surface (mm, part frame)."""

    case: FeaCase
    vertices_mm: np.ndarray
    faces: np.ndarray
    material: fea.ElasticMaterial
    is_tpu: bool
    strength: float                    # Pa, or the allowable strain (TPU)
    options: tuple[fea.MeshOptions, ...]  # coarse to fine
    tolerance: float

    @property
    def load_case(self) -> fea.LoadCase:
        """The case at unit load: its regions, 1 N along its direction (part frame)."""
        return fea.LoadCase(self.case.fixed, self.case.loaded, self.case.direction).unit()

    def cached(self, store: Store) -> bool:
        """Whether every level (and the finest fields) is in ``store``."""
        last = len(self.options) - 1
        return all(fea.is_unit_cached(self.vertices_mm, self.faces, self.material,
                                      self.load_case, o, store, keep_fields=(i == last))
                   for i, o in enumerate(self.options))


def fea_job(case: FeaCase, part: PrintedPart, surface: tuple[np.ndarray, np.ndarray],
            settings: Settings) -> FeaJob:
    """The :class:`FeaJob` of ``case`` on ``part`` with its surface (mm)."""
    v, f = surface
    mat = fea.ElasticMaterial(part.material.youngs_modulus_pa, part.material.poisson,
                              part.material.name)
    is_tpu = part.material.name == "tpu"
    strength = (settings.tpu_allowable_strain if is_tpu
                else part.material.tensile_strength_pa * settings.printed_strength_knockdown)
    vol = fea.surface_volume_mm3(v, f)
    opts = tuple(mesh_options(settings, vol, level) for level in range(settings.refine_levels))
    return FeaJob(case, v, f, mat, is_tpu, float(strength), opts,
                  settings.convergence_tolerance)


@dataclass(frozen=True, eq=False)
class UnitFeaStudy:
    """The refinement study of one FEA case at unit load (1 N total along the case's
    direction): what the cache holds, independent of the fall load.

    Attributes
    ----------
    results : tuple[FeaResult, ...]
        Coarse to fine, at 1 N (no per-element fields).
    relative_change, converged
        Of the watched measure (robust peak, or the peak equivalent strain for TPU)
        between the last two levels; a ratio, so the same at any load.
    centroids_m : ndarray (n, 3)
        Finest mesh: element centroids, m, part frame.
    von_mises_pa_per_n : ndarray (n,)
        Finest mesh: each element's largest vertex von Mises stress at 1 N, Pa/N.
    """

    job: FeaJob
    results: tuple[fea.FeaResult, ...]
    relative_change: float
    converged: bool
    centroids_m: np.ndarray
    von_mises_pa_per_n: np.ndarray

    def at_load(self, load_n: float) -> "FeaOutcome":
        """This case under the fall load ``load_n`` (N): every result × ``share × load_n``."""
        c = self.job.case
        magnitude = c.share * load_n
        force = tuple(float(c.share * load_n * d) for d in c.direction)
        return FeaOutcome(self, tuple(r.scaled(magnitude / UNIT_LOAD_N) for r in self.results),
                          force, float(magnitude))


def unit_study(job: FeaJob, store: Store) -> UnitFeaStudy:
    """Solve (or read from ``store``) every level of ``job`` at unit load."""
    results, plot = [], None
    last = len(job.options) - 1
    for level, opts in enumerate(job.options):
        r, fields = fea.solve_unit_cached(job.vertices_mm, job.faces, job.material,
                                          job.load_case, opts, store, keep_fields=(level == last))
        results.append(replace(r, fields=None))
        if level == last:
            plot = fields
    key = "max_equivalent_strain" if job.is_tpu else "p99_vertex_von_mises_pa"
    change = fea.relative_change(getattr(results[-2], key), getattr(results[-1], key))
    return UnitFeaStudy(job, tuple(results), float(change), bool(change < job.tolerance),
                        plot["centroids_m"], plot["von_mises_pa"])


def _unit_study_in_worker(args) -> UnitFeaStudy:
    return unit_study(*args)


def unit_studies(jobs_: Sequence[FeaJob], store: Store, processes: int = 2
                 ) -> list[UnitFeaStudy]:
    """:func:`unit_study` of every job (in order); the uncached ones in ``processes``
    worker processes, biggest surfaces first (load balance)."""
    pending = [j for j in jobs_ if not j.cached(store)]
    done: dict[int, UnitFeaStudy] = {}
    if processes > 1 and len(pending) > 1:
        pending.sort(key=lambda j: -len(j.faces))
        with process_pool(min(processes, len(pending))) as ex:
            for j, st in zip(pending, ex.map(_unit_study_in_worker,
                                             [(j, store) for j in pending])):
                done[id(j)] = st
    return [done.get(id(j)) or unit_study(j, store) for j in jobs_]


@dataclass(frozen=True, eq=False)
class FeaOutcome:
    """A case's unit-load study under the fall load: ``results`` (coarse to fine) = the unit
    results × ``magnitude_n`` (= share × F, N); ``force_n``: the applied force (N, part
    frame)."""

    study: UnitFeaStudy
    results: tuple[fea.FeaResult, ...]
    force_n: tuple[float, float, float]
    magnitude_n: float

    @property
    def case(self) -> FeaCase:
        return self.study.job.case

    @property
    def material(self) -> str:
        return self.study.job.material.name

    @property
    def is_tpu(self) -> bool:
        return self.study.job.is_tpu

    @property
    def strength_pa(self) -> float:
        """Strength (knocked down, Pa) or the allowable strain (TPU)."""
        return self.study.job.strength

    @property
    def relative_change(self) -> float:
        return self.study.relative_change

    @property
    def converged(self) -> bool:
        return self.study.converged

    @property
    def final(self) -> fea.FeaResult:
        return self.results[-1]

    def von_mises_field(self) -> tuple[np.ndarray, np.ndarray]:
        """Finest mesh: element centroids (m, part frame) and largest vertex von Mises
        stress (Pa) under this load."""
        return (self.study.centroids_m,
                self.study.von_mises_pa_per_n * (self.magnitude_n / UNIT_LOAD_N))


def part_surfaces(bom: Bom, cases: Sequence[FeaCase]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Surface (vertices mm, triangles) of every printed part the cases load."""
    out = {}
    for c in cases:
        if c.part not in out:
            pp = bom.printed[c.part]
            out[c.part] = fea.surface_mm(build_part(pp.generator, pp.params))
    return out


# --------------------------------------------------------------------------- report
@dataclass(frozen=True)
class Row:
    """One line of the Table 4-1 comparison. Stresses MPa; ``strain`` for TPU rows."""

    case: str
    part: str
    component: str
    method: str             # "beam" | "fea" | "fea-strain"
    value: float            # ours: σ_vm (MPa), or equivalent strain (TPU)
    unit: str               # "MPa" | "-"
    thesis_mpa: float | None
    strength: float         # MPa, or allowable strain
    safety_factor: float
    required: float
    detail: dict

    @property
    def passed(self) -> bool:
        return self.safety_factor >= self.required


@dataclass(frozen=True)
class StressReport:
    """Every case of a design under its fall load ``load_n`` (N) = ``factor`` ×
    ``total_mass_kg`` × ``g_m_s2``; ``required``: the safety factor every row needs;
    ``settings``: those of ``loads.yaml``."""

    rows: tuple[Row, ...]
    load_n: float
    total_mass_kg: float
    factor: float
    required: float
    outcomes: tuple[FeaOutcome, ...]
    g_m_s2: float
    settings: Settings | None  # None for a report read back from stress.json

    @property
    def failed(self) -> list[Row]:
        return [r for r in self.rows if not r.passed]

    @property
    def passed(self) -> bool:
        return not self.failed

    @property
    def weakest(self) -> Row:
        return min(self.rows, key=lambda r: r.safety_factor)


def _beam_row(br: BeamResult, required: float) -> Row:
    c, s = br.case, br.stress
    detail = {"axial_mpa": s.axial_pa / 1e6, "bending_mpa": s.bending_pa / 1e6,
              "shear_mpa": s.shear_pa / 1e6, "axial_n": br.axial_n, "shaft": c.shaft}
    if br.loads is not None:
        detail.update(max_moment_nm=br.loads.max_moment_nm, max_shear_n=br.loads.max_shear_n,
                      supports_mm=[p.z_m * 1e3 for p in c.supports],
                      loads=[{"at": p.label, "z_mm": p.z_m * 1e3, "share": p.share}
                             for p in c.loads])
    return Row(c.name, c.table.part, c.table.component, "beam", s.von_mises_pa / 1e6, "MPa",
               c.table.thesis_mpa, s.strength_pa / 1e6, s.safety_factor, required, detail)


def _fea_row(o: FeaOutcome, required: float) -> Row:
    c, fr = o.case, o.final
    detail = {"part": c.part, "material": o.material, "fixed": list(c.fixed_names),
              "loaded": list(c.loaded_names), "force_n": list(o.force_n),
              "peak_mpa": fr.max_von_mises_pa / 1e6,
              "robust_peak_mpa": fr.p99_vertex_von_mises_pa / 1e6,
              "p99_element_mean_mpa": fr.p99_von_mises_pa / 1e6,
              "max_displacement_mm": fr.max_displacement_m * 1e3,
              "max_equivalent_strain": fr.max_equivalent_strain,
              "converged": o.converged, "relative_change": o.relative_change,
              "levels": [{"n_elements": r.n_elements, "max_volume_mm3": r.max_volume_mm3,
                          "robust_peak_mpa": r.p99_vertex_von_mises_pa / 1e6,
                          "max_equivalent_strain": r.max_equivalent_strain}
                         for r in o.results]}
    if o.is_tpu:
        val = fr.max_equivalent_strain
        sf = o.strength_pa / val if val > 0 else math.inf
        return Row(c.name, c.table.part, c.table.component, "fea-strain", val, "-",
                   c.table.thesis_mpa, o.strength_pa, sf, required, detail)
    val = fr.p99_vertex_von_mises_pa / 1e6
    sf = o.strength_pa / fr.p99_vertex_von_mises_pa if val > 0 else math.inf
    return Row(c.name, c.table.part, c.table.component, "fea", val, "MPa", c.table.thesis_mpa,
               o.strength_pa / 1e6, sf, required, detail)


def run(design: Design, use_cache: bool = True, jobs: int = 2) -> StressReport:
    """All stress cases of ``design`` under its fall load (see the module docstring).

    ``loads.yaml`` is read (once) beside the design's BOM files; ``use_cache=False`` neither
    reads nor writes the unit-load store; ``jobs``: worker processes for uncached FEA cases.
    """
    bom = design.bom
    cases: LoadCases = load_cases(bom)
    t = bom.targets
    load = design.fall_load_n
    required = t.stress_safety_factor
    beam_rows = {b.name: _beam_row(analyse_beam(b, bom, load), required) for b in cases.beams}
    surfaces = part_surfaces(bom, cases.fea)
    job_list = [fea_job(c, bom.printed[c.part], surfaces[c.part], cases.settings)
                for c in cases.fea]
    studies = unit_studies(job_list, stresscache.store(use_cache), jobs)
    outcomes = [s.at_load(load) for s in studies]
    fea_rows = {o.case.name: _fea_row(o, required) for o in outcomes}
    # Table 4-1 order: the file's order, FEA and beam rows interleaved by table part
    order = _table_order([*cases.fea, *cases.beams])
    rows = tuple((fea_rows | beam_rows)[n] for n in order)
    return StressReport(rows, load, design.total_mass_kg, t.fall_load_factor, required,
                        tuple(outcomes), design.walker.g, cases.settings)


_THESIS_ORDER = [("outer thigh", "upper"), ("outer thigh", "shaft"), ("outer thigh", "lower"),
                 ("outer shank", "upper"), ("outer shank", "shaft"), ("outer shank", "foot"),
                 ("inner shank", "foot"), ("inner shank", "upper"), ("inner thigh", "upper"),
                 ("inner thigh", "shaft"),
                 ("inner thigh", "lower"), ("outer leg", "knee"), ("inner leg", "knee"),
                 ("hip", "shaft, inner"), ("hip", "shaft, outer")]


def _table_order(cases) -> list[str]:
    def rank(c):
        for i, (p, comp) in enumerate(_THESIS_ORDER):
            if c.table.part == p and c.table.component.startswith(comp):
                return (i, 0)
        return (len(_THESIS_ORDER), 0)
    indexed = sorted(enumerate(cases), key=lambda ic: (rank(ic[1]), ic[0]))
    return [c.name for _, c in indexed]


def plotted_outcomes(rep: StressReport, n: int) -> list[FeaOutcome]:
    """The ``n`` stressed (non-TPU) FEA outcomes with the lowest safety factors."""
    sf = {r.case: r.safety_factor for r in rep.rows}
    return sorted((o for o in rep.outcomes if not o.is_tpu),
                  key=lambda o: (sf[o.case.name], o.case.name))[:n]


def report_document(rep: StressReport, plots: int = 0) -> dict:
    """stress.json: deterministic (floats to :data:`SIG` digits, sorted keys by dumps_json)."""
    rows = [{"case": r.case, "part": r.part, "component": r.component, "method": r.method,
             "value": r.value, "unit": r.unit, "thesis_mpa": r.thesis_mpa,
             "strength": r.strength, "safety_factor": r.safety_factor,
             "required_safety_factor": r.required, "passed": r.passed, "detail": r.detail}
            for r in rep.rows]
    return round_floats({"fall_load_n": rep.load_n, "total_mass_kg": rep.total_mass_kg,
                "fall_load_factor": rep.factor, "g_m_s2": rep.g_m_s2,
                "required_safety_factor": rep.required, "passed": rep.passed,
                "failed": [r.case for r in rep.failed],
                "weakest": {"case": rep.weakest.case, "safety_factor": rep.weakest.safety_factor},
                "rows": rows,
                "images": [f"{PLOT_DIR}/{o.case.part}.png" for o in plotted_outcomes(rep, plots)],
                "units": {"stress": "MPa", "strain": "-", "force": "N", "length": "mm"}}, SIG)


def report_from_document(doc: Mapping) -> StressReport:
    """The :class:`StressReport` stored in a ``stress.json`` document (the layout of
    :func:`report_document`; no FEA outcomes, no settings). KeyError, TypeError or
    ValueError when the document is not in that layout."""
    rows = tuple(Row(case=r["case"], part=r["part"], component=r["component"],
                     method=r["method"], value=float(r["value"]), unit=r["unit"],
                     thesis_mpa=r.get("thesis_mpa"), strength=float(r["strength"]),
                     safety_factor=float(r["safety_factor"]),
                     required=float(r["required_safety_factor"]),
                     detail=dict(r.get("detail") or {}))
                 for r in doc["rows"])
    load, mass, factor = (float(doc[k]) for k in ("fall_load_n", "total_mass_kg",
                                                   "fall_load_factor"))
    g = float(doc.get("g_m_s2") or load / (factor * mass))
    return StressReport(rows=rows, load_n=load, total_mass_kg=mass, factor=factor,
                        required=float(doc["required_safety_factor"]), outcomes=(),
                        g_m_s2=g, settings=None)


def table(rep: StressReport) -> str:
    """Text table like Table 4-1 with ours, the thesis, strength, safety factor, verdict."""
    head = ("part", "component", "method", "ours", "thesis", "strength", "SF", "result", "conv")
    lines = [head]
    for r in rep.rows:
        ours = f"{r.value:.3f} MPa" if r.unit == "MPa" else f"{r.value:.4f} strain"
        th = f"{r.thesis_mpa:g}" if r.thesis_mpa is not None else "-"
        st = f"{r.strength:g}" + (" MPa" if r.unit == "MPa" else " strain")
        conv = "-"
        if "converged" in r.detail:
            conv = ("yes" if r.detail["converged"] else "NO") + f" {r.detail['relative_change']:.1%}"
        lines.append((r.part, r.component, r.method, ours, th, st, f"{r.safety_factor:.2f}",
                      "pass" if r.passed else "FAIL", conv))
    w = [max(len(x[i]) for x in lines) for i in range(len(head))]
    out = ["  ".join(x[i].ljust(w[i]) for i in range(len(head))).rstrip() for x in lines]
    out.insert(1, "  ".join("-" * n for n in w))
    out.append(f"fall load F = {rep.factor:g} x {rep.total_mass_kg:.3f} kg x {rep.g_m_s2} m/s^2 = "
               f"{rep.load_n:.1f} N; required safety factor {rep.required:g}; "
               + ("all pass" if rep.passed else "FAILED: " + ", ".join(r.case for r in rep.failed)))
    return "\n".join(out)


def plot_fields(rep: StressReport, n: int) -> dict[str, bytes]:
    """PNG (bytes) of the von Mises field of the ``n`` FEA parts with the lowest safety
    factor: element centroids projected on the part's main plane (the two axes of largest
    extent), coloured by the element's largest vertex von Mises stress (MPa)."""
    rows = {r.case: r for r in rep.rows}
    ranked = plotted_outcomes(rep, n)
    out = {}
    for o in ranked:
        centroids_m, vm_pa = o.von_mises_field()
        c_mm, vm = centroids_m * 1e3, vm_pa / 1e6
        ext = np.ptp(c_mm, axis=0)
        ax_i, ax_j = sorted(np.argsort(ext)[-2:])
        order = np.argsort(vm)  # high stresses drawn on top
        fig, ax = plt.subplots(figsize=(6, 4.5), dpi=100)
        sc = ax.scatter(c_mm[order, ax_i], c_mm[order, ax_j], c=vm[order], s=4, cmap="viridis",
                        vmax=float(np.percentile(vm, 99.5)))
        fig.colorbar(sc, ax=ax, label="von Mises (MPa)")
        ax.set_aspect("equal")
        ax.set_xlabel(f"{'xyz'[ax_i]} (mm)")
        ax.set_ylabel(f"{'xyz'[ax_j]} (mm)")
        r = rows[o.case.name]
        ax.set_title(f"{o.case.part}: robust peak {r.value:.2f} MPa, SF {r.safety_factor:.2f}",
                     fontsize=9)
        fig.tight_layout()
        buf = io.BytesIO()
        fig.savefig(buf, format="png", metadata={"Software": None})
        plt.close(fig)
        out[f"{PLOT_DIR}/{o.case.part}.png"] = buf.getvalue()
    return out


def write_outputs(rep: StressReport, out_dir: Path | str, plots: int) -> list[Path]:
    """stress.json and stress/<part>.png into ``out_dir`` as one transaction (the set owns
    ``stress/``: the PNG of a part no longer plotted is removed with it); returns the paths
    whose content changed."""
    outputs = OutputSet(out_dir, owns=[PLOT_DIR])
    outputs.put_text(STRESS_JSON, dumps_json(report_document(rep, plots)))
    for rel, data in plot_fields(rep, plots).items():
        outputs.put_bytes(rel, data)
    return outputs.commit().changed_paths


# --------------------------------------------------------------------------- gate
def gate_criterion(design: Design) -> tuple[str, str, bool, str]:
    """``pdw check``'s stress row of ``design``: (value, limit, passed, detail). Value: the
    weakest safety factor and its case; detail: the failing cases with their safety factors."""
    rep = run(design)
    w = rep.weakest
    value = f"min SF {w.safety_factor:.2f} ({w.case}); F = {rep.load_n:.0f} N"
    limit = f">= {rep.required:g}"
    detail = "; ".join(f"{r.case} SF {r.safety_factor:.2f}" for r in rep.failed)
    return value, limit, rep.passed, detail


__all__ = ["BeamResult", "FeaJob", "FeaOutcome", "Row", "StressReport", "UNIT_LOAD_N",
           "UnitFeaStudy", "analyse_beam", "fea_job", "gate_criterion", "mesh_options",
           "part_surfaces", "plot_fields", "plotted_outcomes", "report_document",
           "report_from_document", "run",
           "section_of", "table", "two_support_beam", "unit_beam", "unit_studies",
           "unit_study", "write_outputs"]
