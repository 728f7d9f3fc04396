"""``pdw fea`` (one STL, one load case) and ``pdw stress`` (the fall-load checks)."""

from __future__ import annotations

import json
from pathlib import Path

import trimesh

from pipeline.core.atomic import dumps_json
from pipeline.core.errors import PdwError
from pipeline.core.outputs import check_output_dir
from pipeline.design.bom import load_bom
from pipeline.design.build import compute
from pipeline.strength import fea, stress

REPO_ROOT = Path(__file__).resolve().parents[2]
DEFAULT_BOM = REPO_ROOT / "bom"


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "fea", help="linear-elastic FEA of one STL part (mm): clamp a face, load another",
        description="Tetrahedralise FILE.stl (millimetres), clamp the facets on --fix-plane, "
                    "spread --force (N) evenly over the facets on --load-plane, solve with "
                    "quadratic tetrahedra and print the von Mises peaks and displacement.")
    p.add_argument("file", type=Path, metavar="FILE.stl")
    mat = p.add_mutually_exclusive_group(required=True)
    mat.add_argument("--material", metavar="NAME", help="a material of bom/materials.yaml")
    mat.add_argument("--youngs-modulus-mpa", type=float, metavar="E")
    p.add_argument("--poisson", type=float, metavar="NU", help="with --youngs-modulus-mpa")
    p.add_argument("--bom", type=Path, default=DEFAULT_BOM, help="BOM directory (for --material)")
    p.add_argument("--fix-plane", required=True, metavar="AXIS=min|max")
    p.add_argument("--load-plane", required=True, metavar="AXIS=min|max")
    p.add_argument("--force", type=float, nargs=3, required=True, metavar=("FX", "FY", "FZ"),
                   help="total force, N, in the STL's axes")
    p.add_argument("--max-volume-mm3", type=float, default=None,
                   help="largest tetrahedron, mm³ (default: part volume / 3000)")
    p.add_argument("--refine", type=int, default=1, metavar="LEVELS",
                   help="solve LEVELS meshes, halving the max volume each time, and report "
                        "whether the robust peak changed by less than --tolerance (default 1)")
    p.add_argument("--tolerance", type=float, default=0.05)
    p.add_argument("--no-cache", action="store_true", help="do not read or write .cache/")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run_fea)

    q = subparsers.add_parser(
        "stress", help="fall-load stress margins of every part (Table 4-1 comparison)",
        description="Fall load = fall_load_factor (targets.yaml) x total mass (from bom/) x g; "
                    "every case of bom/loads.yaml: shafts by beam theory, printed parts by FEA "
                    "with a mesh-refinement check. Writes OUT/stress.json and "
                    "OUT/stress/<part>.png; exit 1 if a safety factor is below the required one.")
    q.add_argument("--bom", type=Path, default=DEFAULT_BOM, help="BOM directory (default bom/)")
    q.add_argument("--out", type=Path, default=REPO_ROOT / "generated",
                   help="output directory (default generated/)")
    q.add_argument("--json", action="store_true", help="print stress.json instead of the table")
    q.add_argument("--jobs", type=int, default=2, help="parallel FEA processes (default 2)")
    q.add_argument("--no-cache", action="store_true", help="do not read or write the FEA cache")
    q.add_argument("--no-write", action="store_true", help="write nothing (just print)")
    q.set_defaults(func=run_stress)


def run_stress(args) -> int:
    if args.jobs < 1:
        raise PdwError(f"--jobs {args.jobs}: must be >= 1")
    if not Path(args.bom).is_dir():
        raise PdwError(f"BOM directory {args.bom} does not exist")
    if not args.no_write:
        check_output_dir(args.out)
    design = compute(Path(args.bom), progress=False)
    rep = stress.run(design, use_cache=not args.no_cache, jobs=args.jobs)
    if not args.no_write:
        stress.write_outputs(rep, args.out, rep.settings.plots)
    if args.json:
        print(dumps_json(stress.report_document(rep, rep.settings.plots)), end="")
    else:
        print(stress.table(rep))
        if not args.no_write:
            print(f"stress.json -> {args.out / stress.STRESS_JSON}")
    return 0 if rep.passed else 1


def material_from_args(args):
    """ElasticMaterial from ``--material NAME`` (bom/materials.yaml) or ``--youngs-modulus-mpa``."""
    if args.material is None:
        if args.poisson is None:
            raise PdwError("--youngs-modulus-mpa needs --poisson")
        return fea.ElasticMaterial(args.youngs_modulus_mpa * 1e6, args.poisson, "cli")
    if args.poisson is not None:
        raise PdwError("--poisson goes with --youngs-modulus-mpa, not with --material")
    bom = load_bom(args.bom)
    if args.material not in bom.materials:
        raise PdwError(f"material {args.material!r} is not in {args.bom / 'materials.yaml'}"
                       f" (known: {', '.join(sorted(bom.materials))})")
    m = bom.materials[args.material]
    return fea.ElasticMaterial(m.youngs_modulus_pa, m.poisson, args.material)


def run_fea(args) -> int:
    material = material_from_args(args)
    if not args.file.is_file():
        raise PdwError(f"{args.file}: no such file")
    try:
        solid = trimesh.load_mesh(args.file, file_type="stl", process=True)
    except Exception as e:  # trimesh raises assorted errors on junk files
        raise PdwError(f"{args.file}: cannot read as STL ({e})") from e
    case = fea.LoadCase(fea.PlaneSelector.parse(args.fix_plane),
                        fea.PlaneSelector.parse(args.load_plane), tuple(args.force))
    options = fea.MeshOptions(args.max_volume_mm3)
    out: dict
    if args.refine > 1:
        study = fea.refine(solid, material, case, options, levels=args.refine,
                           tolerance=args.tolerance, use_cache=not args.no_cache)
        out = study.final.report_mm_mpa()
        out.update(converged=study.converged, relative_change=study.relative_change,
                   tolerance=study.tolerance, measure=study.measure.value,
                   levels=[r.report_mm_mpa() for r in study.results])
    else:
        out = fea.analyse_cached(solid, material, case, options,
                                 use_cache=not args.no_cache).report_mm_mpa()
    out["material"] = material.name
    if args.json:
        print(json.dumps(out, indent=2, sort_keys=True))
    else:
        for k in ("max_von_mises_mpa", "p99_von_mises_mpa", "p99_vertex_von_mises_mpa",
                  "max_displacement_mm", "n_elements"):
            v = out[k]
            print(f"{k}: {v:.6g}" if isinstance(v, float) else f"{k}: {v}")
        if "converged" in out:
            print(f"converged: {out['converged']} (p99 changed {out['relative_change']:.3%},"
                  f" tolerance {out['tolerance']:.1%})")
    return 0
