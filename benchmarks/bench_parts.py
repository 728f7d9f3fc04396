"""Benchmark of `make parts`: a clean build (empty cache) and a re-run (everything cached).

    .venv/bin/python benchmarks/bench_parts.py [--bom bom] [--jobs N]

Goals: clean < 60 s, re-run < 5 s. Writes into a temporary directory (not generated/) with
its own temporary cache, so it measures a true clean build. Also times each part's
geometry and FDM mass properties on its own, slowest first.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from pipeline.design.build import build  # noqa: E402
from pipeline.design.bom import load_bom  # noqa: E402


def per_part_times(bom_dir: Path) -> list[tuple[float, float, str, int]]:
    from parts.registry import build_part

    from pipeline.design import massprops as mp

    bom = load_bom(bom_dir)
    rows = []
    for name, p in sorted(bom.printed.items()):
        t0 = time.perf_counter()
        solid = build_part(p.generator, p.params)
        t1 = time.perf_counter()
        mp.fdm_props(solid, p.material.density_kg_m3, p.print)
        t2 = time.perf_counter()
        rows.append((t1 - t0, t2 - t1, name, solid.num_tri()))
    return sorted(rows, key=lambda r: -(r[0] + r[1]))


def compare_minkowski(bom_dir: Path, name: str) -> None:
    """Time and compare the 3-D erosion alternative (Manifold.minkowski_difference)."""
    import manifold3d as m3d
    import numpy as np
    from parts.registry import build_part

    from pipeline.design import massprops as mp

    p = load_bom(bom_dir).printed[name]
    s = p.print
    rho = p.material.density_kg_m3
    solid = build_part(p.generator, p.params)
    t0 = time.perf_counter()
    sliced = mp.fdm_props(solid, rho, s)
    t_slice = time.perf_counter() - t0
    tw, ttb = s.wall_m * 1e3, s.layer_height_m * 1e3 * (s.top_layers + s.bottom_layers) / 2
    octa = m3d.Manifold.hull_points(np.array(
        [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float) * tw)
    t0 = time.perf_counter()
    inner = solid.scale((1, 1, tw / ttb)).minkowski_difference(octa).scale((1, 1, ttb / tw))
    t_mink = time.perf_counter() - t0
    v_inner = inner.volume() * 1e-9
    m_mink = sliced.solid.mass_kg - rho * (1 - s.infill_fraction) * v_inner
    print(f"\n{name} ({solid.num_tri()} triangles): slicer rule {t_slice:.2f} s -> "
          f"{sliced.props.mass_kg * 1e3:.2f} g; minkowski octahedron erosion {t_mink:.2f} s -> "
          f"{m_mink * 1e3:.2f} g (solid {sliced.solid.mass_kg * 1e3:.2f} g)")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bom", type=Path, default=REPO / "bom")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--compare-minkowski", metavar="PART", default=None,
                    help="also time the minkowski_difference erosion on PART")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="pdw-bench-") as tmp:
        tmp = Path(tmp)
        t0 = time.perf_counter()
        r = build(args.bom, tmp / "out", cache_dir=tmp / "cache", jobs=args.jobs, progress=False)
        clean = time.perf_counter() - t0
        t0 = time.perf_counter()
        r2 = build(args.bom, tmp / "out", cache_dir=tmp / "cache", jobs=args.jobs, progress=False)
        rerun = time.perf_counter() - t0
    print(f"clean build : {clean:7.2f} s  ({len(r.built)} parts built)      goal < 60 s "
          f"{'OK' if clean < 60 else 'SLOW'}")
    print(f"re-run      : {rerun:7.2f} s  ({len(r2.built)} built, {len(r2.cached)} cached)"
          f"  goal <  5 s {'OK' if rerun < 5 else 'SLOW'}")
    print("\nper part (geometry s, FDM mass properties s, triangles), slowest first:")
    for tg, tf, name, ntri in per_part_times(args.bom):
        print(f"  {name:<36} {tg:6.2f} {tf:6.2f} {ntri:8d}")
    if args.compare_minkowski:
        compare_minkowski(args.bom, args.compare_minkowski)
    return 0


if __name__ == "__main__":
    sys.exit(main())
