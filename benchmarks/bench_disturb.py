"""Disturbance robustness: the wall time of the design's step and push limits (with the gait
sensitivity norm) on the required inclines, and of a 41 x 41 basin slice.

    .venv/bin/python benchmarks/bench_disturb.py [--jobs N] [--grid N]

The design of bom/ (the default options of `pdw gait`): first its gaits on the required
inclines (in this process), then one job per (incline, kind, stance leg) and per incline's
norm on `--jobs` worker processes (default: all cores), as `pdw disturb --design` and the
gate run them; then the basin slice of the middle incline, one job per grid row. Worker
start-up and the numba kernels' loading in each worker are included. Prints the figures.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pipeline.core.executors import make_executor  # noqa: E402
from pipeline.design.build import compute  # noqa: E402
from pipeline.stability import disturbance as D  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--grid", type=int, default=41)
    args = ap.parse_args()
    design = compute(Path("bom"), progress=False)
    model = D.design_model(design)
    incl = D.design_inclines_deg(design.bom.targets)
    opts = D.DisturbOptions(grid=args.grid)
    import math
    t0 = time.perf_counter()
    with make_executor("local", args.jobs) as ex:
        gaits = D.incline_gaits(model, [math.radians(d) for d in incl], model.default_guess)
        entries = D.limits_and_sensitivity(model, gaits, opts, ex)
        t1 = time.perf_counter()
        mid = gaits[len(gaits) // 2]
        plane = D.basin_plane(model, mid, opts)
        t2 = time.perf_counter()
        b = D.basin_slice(model, mid, opts, ex, plane=plane)
        t3 = time.perf_counter()
    print(f"{os.cpu_count()} cores, --jobs {args.jobs}")
    print(f"limits and norms on {len(incl)} required inclines ({', '.join(f'{d:g}' for d in incl)}"
          f" deg): {t1 - t0:.1f} s")
    for e in entries:
        print(f"  {e['slope_deg']:6.3g} deg: step down {1e3 * e['max_step_down']:.2f} mm, "
              f"push forward {e['max_push_forward']:.3f} N s, GSN "
              f"{e['gait_sensitivity_norm']:.3g}")
    print(f"basin plane (automatic extent): {t2 - t1:.1f} s")
    print(f"basin slice {args.grid} x {args.grid}: {t3 - t2:.1f} s "
          f"({100 * b.fraction:.1f} % returns)")


if __name__ == "__main__":
    main()
