"""Speed of ``pdw robust`` from a cold cache: samples per second at the required inclines,
the cost of a sample's walker (moment sums) against ``Design.rebuilt``, and the 95 %
interval half-width reached at N samples.

    .venv/bin/python benchmarks/bench_robust.py [--samples N] [--jobs J] [--seed S]
                                                [--inclines-deg D ...]

The default design with the tolerances of ``bom/tolerances.yaml``; the inclines are the
required ones of ``bom/targets.yaml`` (``--inclines-deg`` adds others, as ``pdw robust``).
Nothing is read from or written to the cache. The numba engine is compiled (and the
design's seed gait and column found) before the clock starts; "setup" is that design work,
which every run pays once. The extrapolation to 512 samples is setup + 512 / rate.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pipeline.design.build import compute  # noqa: E402
from pipeline.design.tolerances import load_tolerances, tolerance_model  # noqa: E402
from pipeline.core.executors import make_executor  # noqa: E402
from pipeline.stability.robust import (MapClassifier, RobustOptions, incline_plan,  # noqa: E402
                                       wilson_interval)

REPO = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=64)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--inclines-deg", type=float, nargs="+", default=None,
                    help="default: the required inclines only")
    args = ap.parse_args(argv)

    design = compute(REPO / "bom", progress=False)
    targets = design.bom.targets
    tol = load_tolerances(REPO / "bom" / "tolerances.yaml", design.bom)
    req = tuple(float(d) for d in (args.inclines_deg or ())) or tuple(
        float(d) for d in incline_plan(targets, (targets.walk_incline_deg[0],)).required_deg)
    opts = RobustOptions(samples=args.samples, seed=args.seed, inclines_deg=req)
    plan = incline_plan(targets, opts.inclines_deg)
    model = tolerance_model(design, tol)
    print(f"{model.dimension} inputs; column {[round(math.degrees(s), 3) for s in plan.column]} "
          f"deg ({len(plan.column)} cells a sample)")

    # a sample's walker: moment sums against Design.rebuilt (same numbers, see the tests)
    u = model.sample_unit(args.samples, args.seed)
    delta = model.perturbations(u)
    t0 = time.perf_counter()
    walkers = model.walkers(delta)
    t_fast = (time.perf_counter() - t0) / len(walkers)
    t0 = time.perf_counter()
    for i in range(3):
        design.rebuilt(*model.rebuild_args(delta[i]))
    t_rebuilt = (time.perf_counter() - t0) / 3
    print(f"walker of a sample: {1e3 * t_fast:.2f} ms (Design.rebuilt: {1e3 * t_rebuilt:.0f} ms, "
          f"{t_rebuilt / t_fast:.0f}x)")

    # the design's seed and column (compiles the engine on a cold clone)
    t0 = time.perf_counter()
    clf = MapClassifier(model.design_walker, plan.column, [plan.column[j] for j in plan.required],
                        opts.map_options, opts.engine)
    setup = time.perf_counter() - t0
    flats = [w.to_flat() for w in walkers]
    with make_executor("local", args.jobs) as ex:
        clf.classify(flats[:args.jobs], ex)            # start the workers and compile there
        t0 = time.perf_counter()
        cells = clf.classify(flats, ex)
        wall = time.perf_counter() - t0
    rate = len(flats) / wall
    walk = np.array([c.walks() for c in cells])
    all_req = walk[:, list(plan.required)].all(axis=1)
    k = int(all_req.sum())
    lo, hi = wilson_interval(k, len(flats))
    p = k / len(flats)
    lo512, hi512 = wilson_interval(round(p * 512), 512)
    print(f"setup (design seed and column): {setup:.1f} s")
    print(f"{len(flats)} samples x {len(plan.column)} cells on {args.jobs} process(es): "
          f"{wall:.1f} s = {rate:.2f} samples/s ({rate * len(plan.column):.1f} cells/s)")
    print(f"P(walk on every required incline) = {p:.3f} [{lo:.3f}, {hi:.3f}]: half-width "
          f"{(hi - lo) / 2:.3f} at N = {len(flats)}; at N = 512 about {(hi512 - lo512) / 2:.3f}")
    print(f"512 samples: about {setup + 512 / rate:.0f} s (goal: under 120 s on 2 cores)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
