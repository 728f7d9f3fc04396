"""Fall-load stress margins (issue 5): every case of ``bom/loads.yaml`` against its strength.

- Fall load ``F = fall_load_factor × total mass × g`` (factor from ``bom/targets.yaml``,
  total mass from ``pipeline.design.build.compute(bom_dir)``: the sum of the five segments' masses,
  so it follows the BOM, not the 3.7 kg of the thesis).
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

FEA results are cached by :mod:`pipeline.strength.stresscache` (geometry + load case + mesh
options); the element fields of the finest meshes (for the PNGs) are cached beside them as
``.npz``. Units: SI inside; the report (JSON, table) is in MPa, mm and N.
"""

from __future__ import annotations

import dataclasses
import math
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from pipeline.core.units import GRAVITY_M_S2
from pipeline.strength import beams, fea
from pipeline.strength.loads import BeamCase, FeaCase, LoadCases, Settings, load_cases

SIG = 4   # significant digits in stress.json
STRESS_JSON = "stress.json"
PLOT_DIR = "stress"


# --------------------------------------------------------------------------- load
def total_mass_kg(bom_dir: Path) -> float:
    """Total robot mass, kg: sum of the segment masses of ``pipeline.design.build.compute``."""
    from pipeline.design.build import compute

    r = compute(Path(bom_dir), progress=False)
    return float(sum(s.props.mass_kg for s in r.segments.values()))


def fall_load_n(factor: float, mass_kg: float, g: float = GRAVITY_M_S2) -> float:
    """Peak fall load F = factor × m × g, N."""
    return factor * mass_kg * g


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


def section_of(part) -> beams.CircularSection:
    """Circular section of a bought cylinder/tube part (``pipeline.design.bom.BoughtPart``)."""
    g = part.geometry
    if g.kind.value == "cylinder":
        return beams.solid_shaft(g.diameter_m)
    return beams.tube(g.outer_diameter_m, g.inner_diameter_m)


@dataclass(frozen=True)
class BeamResult:
    case: BeamCase
    stress: beams.ShaftStress
    loads: beams.BeamLoads | None
    axial_n: float


def analyse_beam(case: BeamCase, bom, load_n: float) -> BeamResult:
    part = bom.bought[case.shaft]
    section = section_of(part)
    axial = case.axial_share * load_n
    bl = None
    if case.supports:
        bl, _ = two_support_beam([s.z_m for s in case.supports],
                                 [(p.z_m, p.share * load_n) for p in case.loads])
    st = beams.shaft_stress(section, part.material.strength_pa, axial_n=axial, loads=bl)
    return BeamResult(case, st, bl, axial)


# --------------------------------------------------------------------------- FEA
@dataclass(frozen=True)
class FeaOutcome:
    """Finest-mesh result of a case, its refinement study, the strength used."""

    case: FeaCase
    material: str
    is_tpu: bool
    results: tuple[fea.FeaResult, ...]
    relative_change: float
    converged: bool
    strength_pa: float
    force_n: tuple[float, float, float]
    fields_path: str | None  # npz with centroids and von Mises of the finest mesh

    @property
    def final(self) -> fea.FeaResult:
        return self.results[-1]


def mesh_options(settings: Settings, volume_mm3: float, level: int) -> fea.MeshOptions:
    """Mesh options of refinement ``level`` (0 = coarsest)."""
    v0 = volume_mm3 / settings.target_elements
    return fea.MeshOptions(max_volume_mm3=v0 * settings.refine_factor ** level,
                           min_ratio=settings.min_ratio,
                           min_dihedral_deg=settings.min_dihedral_deg,
                           preserve_surface=settings.preserve_surface)


def _solve_with_fields(v, f, material, lc, opts, use_cache: bool):
    """``fea.analyse_cached`` that also caches the element fields (npz) for the plots."""
    from pipeline.strength import stresscache

    key = stresscache.key_for(v, f, material, lc, opts)
    npz = stresscache.cache_dir() / "fields" / f"{key}.npz"
    if use_cache:
        hit = stresscache.get(key)
        if hit is not None and npz.is_file():
            return fea.FeaResult.from_summary(hit), npz
    mesh, max_vol = fea.tetrahedralise(v, f, opts)
    res = fea.solve_mesh(mesh, material, lc, max_vol)
    if use_cache:
        stresscache.put(key, res.summary())
        npz.parent.mkdir(parents=True, exist_ok=True)
        tmp = npz.with_suffix(".tmp.npz")
        np.savez_compressed(tmp, centroids_m=res.fields.centroids_m,
                            von_mises_pa=res.fields.von_mises_vertex_max_pa)
        tmp.replace(npz)
        return res, npz
    return res, None


def analyse_fea(case: FeaCase, bom, settings: Settings, load_n: float,
                use_cache: bool = True) -> FeaOutcome:
    """Refinement study of one printed part under ``case.share × load_n``."""
    from parts.registry import build_part

    pp = bom.printed[case.part]
    solid = build_part(pp.generator, pp.params)
    v, f = fea.surface_mm(solid)
    mat = fea.ElasticMaterial(pp.material.youngs_modulus_pa, pp.material.poisson, pp.material.name)
    force = tuple(float(case.share * load_n * d) for d in case.direction)
    lc = fea.LoadCase(case.fixed, case.loaded, force)
    vol = fea.surface_volume_mm3(v, f)
    results, npz = [], None
    for level in range(settings.refine_levels):
        opts = mesh_options(settings, vol, level)
        if level == settings.refine_levels - 1:
            r, npz = _solve_with_fields(v, f, mat, lc, opts, use_cache)
        else:
            r = fea.analyse_cached((v, f), mat, lc, opts, use_cache=use_cache)
        results.append(r)
    is_tpu = pp.material.name == "tpu"
    key = "max_equivalent_strain" if is_tpu else "p99_vertex_von_mises_pa"
    a, b = getattr(results[-2], key), getattr(results[-1], key)
    change = abs(b - a) / abs(b) if b else 0.0
    strength = (settings.tpu_allowable_strain if is_tpu
                else pp.material.tensile_strength_pa * settings.printed_strength_knockdown)
    return FeaOutcome(case, pp.material.name, is_tpu, tuple(results), float(change),
                      bool(change < settings.convergence_tolerance), float(strength), force,
                      str(npz) if npz else None)


def _surface_size(bom, part: str) -> int:
    from parts.registry import build_part

    pp = bom.printed[part]
    return int(build_part(pp.generator, pp.params).num_tri())


def _all_cached(case: FeaCase, bom, settings: Settings, load_n: float) -> bool:
    """True when every refinement level of ``case`` (and the finest fields) is cached."""
    from parts.registry import build_part
    from pipeline.strength import stresscache

    pp = bom.printed[case.part]
    v, f = fea.surface_mm(build_part(pp.generator, pp.params))
    mat = fea.ElasticMaterial(pp.material.youngs_modulus_pa, pp.material.poisson, pp.material.name)
    lc = fea.LoadCase(case.fixed, case.loaded,
                      tuple(float(case.share * load_n * d) for d in case.direction))
    vol = fea.surface_volume_mm3(v, f)
    for level in range(settings.refine_levels):
        key = stresscache.key_for(v, f, mat, lc, mesh_options(settings, vol, level))
        if stresscache.get(key) is None:
            return False
    return (stresscache.cache_dir() / "fields" / f"{key}.npz").is_file()


def _fea_job(args):
    case, bom_dir, settings, load_n, use_cache = args
    from pipeline.design.bom import load_bom

    return analyse_fea(case, load_bom(bom_dir), settings, load_n, use_cache)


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
    rows: tuple[Row, ...]
    load_n: float
    total_mass_kg: float
    factor: float
    required: float
    outcomes: tuple[FeaOutcome, ...]

    @property
    def failed(self) -> list[Row]:
        return [r for r in self.rows if not r.passed]

    @property
    def passed(self) -> bool:
        return not self.failed

    @property
    def weakest(self) -> Row:
        return min(self.rows, key=lambda r: r.safety_factor)


def _r(x: float, sig: int = SIG) -> float:
    if x == 0 or not math.isfinite(x):
        return x if math.isfinite(x) else None
    return float(f"{x:.{sig}g}")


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


def run(bom_dir: Path | str, use_cache: bool = True, jobs: int = 2) -> StressReport:
    """All stress cases of ``bom_dir`` (see the module docstring)."""
    from pipeline.design.bom import load_bom

    bom_dir = Path(bom_dir)
    bom = load_bom(bom_dir)
    cases: LoadCases = load_cases(bom_dir, bom)
    t = bom.targets
    mass = total_mass_kg(bom_dir)
    load = fall_load_n(t.fall_load_factor, mass)
    beam_rows = {b.name: _beam_row(analyse_beam(b, bom, load), t.stress_safety_factor)
                 for b in cases.beams}
    pending = [c for c in cases.fea if not (use_cache and _all_cached(c, bom, cases.settings, load))]
    if jobs > 1 and len(pending) > 1:
        # biggest parts first (load balance); results are put back in file order below
        pending.sort(key=lambda c: -_surface_size(bom, c.part))
        with ProcessPoolExecutor(min(jobs, len(pending))) as ex:
            done = dict(zip([c.name for c in pending],
                            ex.map(_fea_job, [(c, bom_dir, cases.settings, load, use_cache)
                                              for c in pending])))
        outcomes = [done.get(c.name) or analyse_fea(c, bom, cases.settings, load, use_cache)
                    for c in cases.fea]
    else:
        outcomes = [analyse_fea(c, bom, cases.settings, load, use_cache) for c in cases.fea]
    fea_rows = {o.case.name: _fea_row(o, t.stress_safety_factor) for o in outcomes}
    # Table 4-1 order: the file's order, FEA and beam rows interleaved by table part
    order = _table_order([*cases.fea, *cases.beams])
    rows = tuple((fea_rows | beam_rows)[n] for n in order)
    return StressReport(rows, load, mass, t.fall_load_factor, t.stress_safety_factor,
                        tuple(outcomes))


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
    return sorted((o for o in rep.outcomes if not o.is_tpu and o.fields_path),
                  key=lambda o: (sf[o.case.name], o.case.name))[:n]


def report_document(rep: StressReport, plots: int = 0) -> dict:
    """stress.json: deterministic (floats to :data:`SIG` digits, sorted keys by dumps_json)."""
    def rnd(x):
        if isinstance(x, float):
            return _r(x)
        if isinstance(x, dict):
            return {k: rnd(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [rnd(v) for v in x]
        return x
    rows = [{"case": r.case, "part": r.part, "component": r.component, "method": r.method,
             "value": r.value, "unit": r.unit, "thesis_mpa": r.thesis_mpa,
             "strength": r.strength, "safety_factor": r.safety_factor,
             "required_safety_factor": r.required, "passed": r.passed, "detail": r.detail}
            for r in rep.rows]
    return rnd({"fall_load_n": rep.load_n, "total_mass_kg": rep.total_mass_kg,
                "fall_load_factor": rep.factor, "g_m_s2": GRAVITY_M_S2,
                "required_safety_factor": rep.required, "passed": rep.passed,
                "failed": [r.case for r in rep.failed],
                "weakest": {"case": rep.weakest.case, "safety_factor": rep.weakest.safety_factor},
                "rows": rows,
                "images": [f"{PLOT_DIR}/{o.case.part}.png" for o in plotted_outcomes(rep, plots)],
                "units": {"stress": "MPa", "strain": "-", "force": "N", "length": "mm"}})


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
    out.append(f"fall load F = {rep.factor:g} x {rep.total_mass_kg:.3f} kg x {GRAVITY_M_S2} "
               f"m/s^2 = {rep.load_n:.1f} N; required safety factor {rep.required:g}; "
               + ("all pass" if rep.passed else "FAILED: " + ", ".join(r.case for r in rep.failed)))
    return "\n".join(out)


def plot_fields(rep: StressReport, n: int) -> dict[str, bytes]:
    """PNG (bytes) of the von Mises field of the ``n`` FEA parts with the lowest safety
    factor: element centroids projected on the part's main plane (the two axes of largest
    extent), coloured by the element's largest vertex von Mises stress (MPa)."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = {r.case: r for r in rep.rows}
    ranked = plotted_outcomes(rep, n)
    out = {}
    for o in ranked:
        d = np.load(o.fields_path)
        c_mm, vm = d["centroids_m"] * 1e3, d["von_mises_pa"] / 1e6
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
    """stress.json and stress/<part>.png into ``out_dir`` (staged, atomic)."""
    from pipeline.core.atomic import Staging, dumps_json

    st = Staging(Path(out_dir))
    st.put_text(STRESS_JSON, dumps_json(report_document(rep, plots)))
    pngs = plot_fields(rep, plots)
    for rel, data in pngs.items():
        st.put_bytes(rel, data)
    changed = st.commit()
    for old in sorted((Path(out_dir) / PLOT_DIR).glob("*.png")):  # parts no longer plotted
        if f"{PLOT_DIR}/{old.name}" not in pngs:
            old.unlink()
    return changed


def settings_of(bom_dir: Path | str) -> Settings:
    from pipeline.design.bom import load_bom

    return load_cases(bom_dir, load_bom(bom_dir)).settings


# --------------------------------------------------------------------------- gate
def gate_criterion(bom_dir: Path) -> tuple[str, str, bool, str]:
    """``pdw check``'s stress row: (value, limit, passed, detail). Value: the weakest
    safety factor and its case; detail: the failing cases with their safety factors."""
    rep = run(bom_dir)
    w = rep.weakest
    value = f"min SF {w.safety_factor:.2f} ({w.case}); F = {rep.load_n:.0f} N"
    limit = f">= {rep.required:g}"
    detail = "; ".join(f"{r.case} SF {r.safety_factor:.2f}" for r in rep.failed)
    return value, limit, rep.passed, detail


__all__ = ["BeamResult", "FeaOutcome", "Row", "StressReport", "analyse_beam", "analyse_fea",
           "fall_load_n", "gate_criterion", "plot_fields", "report_document", "run", "table",
           "total_mass_kg", "two_support_beam", "write_outputs"]
