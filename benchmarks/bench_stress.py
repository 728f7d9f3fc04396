"""Timing of the stress core: FEA of a beam at several mesh sizes and of the
thesis parts from parts.registry (fixed at a shaft bore, 110 N on a ball around a point).

    .venv/bin/python benchmarks/bench_stress.py [--parts] [--preserve-surface] [--default [--jobs N]]

Prints wall time per stage (mesh, solve) and the element/DOF counts. No cache is used.
``--default``: the whole ``pdw stress`` check of bom/ (``pipeline.strength.stress.run`` of the
design), cold (fresh stress cache) then warm (same cache); the design (parts from the
part cache) is computed once, before. Budget: cold < 120 s on the 2-core machine.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import trimesh

from parts.registry import GENERATORS, build_part
from pipeline.core.store import CACHE_ENV
from pipeline.design.build import compute
from pipeline.strength import fea, stress

PETG = fea.ElasticMaterial(2.1e9, 0.38, "petg")


def bench_beam() -> None:
    box = trimesh.creation.box(extents=(100.0, 10.0, 10.0))
    box.apply_translation((50.0, 0, 0))
    case = fea.LoadCase(fea.PlaneSelector.parse("x=min"), fea.PlaneSelector.parse("x=max"),
                        (0.0, -10.0, 0.0))
    for mv in (40.0, 20.0, 10.0, 5.0):
        t0 = time.perf_counter()
        r = fea.analyse(box, PETG, case, fea.MeshOptions(mv))
        print(f"beam maxvol {mv:5.1f} mm³: {r.n_elements:6d} tets {r.n_dofs:7d} dofs "
              f"{time.perf_counter() - t0:6.2f} s  tip {r.max_displacement_m * 1e3:.4f} mm")


def bench_parts(preserve: bool) -> None:
    cases = {  # part: (fixed region, load point mm, force N)
        "foot": ("shaft_bore_0", (0.0, 118.0, 12.0), (0.0, -110.0, 0.0)),
        "knee_joint_shank": ("knee.shaft_bore", (0.0, 40.0, 10.0), (0.0, -110.0, 0.0)),
    }
    total = 0.0
    for name, (fixed, point, force) in cases.items():
        g = GENERATORS[name]
        p = g.params_type()
        solid = build_part(name, p)
        case = fea.LoadCase(fea.selector_for_region(g.regions(p)[fixed], 0.3),
                            fea.BallSelector(point, 8.0), force)
        t0 = time.perf_counter()
        r = fea.analyse(solid, PETG, case, fea.MeshOptions(target_elements=1000,
                                                           min_ratio=2.0, min_dihedral_deg=0.0,
                                                           preserve_surface=preserve))
        dt = time.perf_counter() - t0
        total += dt
        print(f"{name:18s}: {r.n_elements:6d} tets {r.n_dofs:7d} dofs {dt:6.2f} s  "
              f"p99 {r.p99_von_mises_pa / 1e6:.3f} MPa  max {r.max_von_mises_pa / 1e6:.3f} MPa")
    print(f"parts total {total:.1f} s")


def bench_default(jobs: int) -> None:
    design = compute(Path(__file__).resolve().parents[1] / "bom", progress=False)
    with tempfile.TemporaryDirectory(prefix="pdw-bench-stress-") as tmp:
        os.environ[CACHE_ENV] = tmp  # the stress store's root from here on
        t0 = time.perf_counter()
        rep = stress.run(design, jobs=jobs)
        cold = time.perf_counter() - t0
        t0 = time.perf_counter()
        stress.run(design, jobs=jobs)
        warm = time.perf_counter() - t0
    for r in rep.rows:
        n = r.detail.get("levels", [{}])[-1].get("n_elements", "")
        print(f"{r.case:24s} {r.method:10s} {r.value:10.4g} {r.unit:4s} SF {r.safety_factor:8.2f} {n}")
    print(f"default design: cold {cold:.1f} s, warm {warm:.1f} s (jobs {jobs}); "
          f"F = {rep.load_n:.1f} N; {'pass' if rep.passed else 'FAIL'}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--parts", action="store_true")
    ap.add_argument("--preserve-surface", action="store_true")
    ap.add_argument("--default", action="store_true", help="time pdw stress on bom/")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    if a.default:
        bench_default(a.jobs)
        return
    bench_beam()
    if a.parts:
        bench_parts(a.preserve_surface)


if __name__ == "__main__":
    main()
