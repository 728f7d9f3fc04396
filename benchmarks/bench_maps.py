"""Map-cell throughput of the kneed walker: cells/s and total time of the fast (numba)
engine, the ratio to the reference (scipy) engine on the same sample of cells, and whether
the two engines give identical walk/fall labels; optionally the time of a whole map.

    .venv/bin/python benchmarks/bench_maps.py [--cells N] [--param k] [--nominal]
                                              [--no-reference] [--map] [--all]

The sample: the design (or thesis nominal) walker, one column of PARAM at the design
value, N inclines spread evenly over the map axis (so walking and failing cells in their
map proportions) plus the required interval's middle (the seed); cells are classified
with the map's continuation method (seeded like `pdw maps`). The first (JIT) call is
excluded from the timing. Before that it times one stride of the fast engine at the
fixed point at ``--stride-deg`` (default −3.5°): the stride map, its replay and its
recording (best of 9 runs of 40). ``--map``: also one whole map of PARAM
(`compute_maps`, local processes, no cache), and the extrapolation to the full map set;
``--all``: the full set.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pipeline.core.executors import make_executor  # noqa: E402
from pipeline.design.build import compute  # noqa: E402
from pipeline.dynamics.gait import find_gait, local_stride_map, stride_map  # noqa: E402
from pipeline.model import thesis_nominal  # noqa: E402
from pipeline.stability.maps import (KneedSpec, MapOptions, SeedJob, classify_slopes,  # noqa: E402
                                     compute_maps, requests_from_targets,
                                     run_seed, seed_order)


def _sample(slopes_all, walk, n):
    idx = np.unique(np.round(np.linspace(0, len(slopes_all) - 1, n)).astype(int))
    mid = seed_order(slopes_all, walk)[0]
    return tuple(sorted({float(slopes_all[i]) for i in idx} | {float(slopes_all[mid])},
                        reverse=True))


def _best_ms(f, n=40, repeat=9):
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(n):
            f()
        best = min(best, (time.perf_counter() - t0) / n)
    return 1e3 * best


def _stride_times(spec, slope):
    """(stride, replay, recording) [ms] at the fast engine's fixed point at ``slope``."""
    model = spec.model()
    g = find_gait(model, slope, spec.guess(slope), settle_steps=0, try_period_two=False,
                  central=False)
    if not g.walks:
        return None
    x = np.asarray(g.state)
    xp = x * (1 + 1e-6)
    _, local = local_stride_map(model, x, slope)
    for _ in range(3):   # JIT and caches
        stride_map(model, x, slope), local(xp), local_stride_map(model, x, slope)
    return (_best_ms(lambda: stride_map(model, x, slope)), _best_ms(lambda: local(xp)),
            _best_ms(lambda: local_stride_map(model, x, slope)))


def _run(spec, slopes, walk, opts):
    t0 = time.perf_counter()
    seed = run_seed(SeedJob(spec, slopes, seed_order(slopes, walk), 3))
    seeds = [] if seed is None else [(slopes.index(seed[0]), seed[1])]
    _, cells = classify_slopes(spec.model(), slopes, seeds, spec.guess, opts)
    return time.perf_counter() - t0, cells


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, default=12)
    ap.add_argument("--param", default="k")
    ap.add_argument("--nominal", action="store_true", help="thesis nominal instead of bom/")
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--no-reference", action="store_true", help="skip the scipy engine")
    ap.add_argument("--map", action="store_true", help="also time one whole map of PARAM")
    ap.add_argument("--all", action="store_true",
                    help="also time the full map set (no cache: about 5 min on 2 cores)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--stride-deg", type=float, default=-3.5,
                    help="incline of the stride timing (default -3.5)")
    a = ap.parse_args()
    r = compute(Path("bom"), progress=False)
    targets = r.bom.targets
    if a.nominal:
        walker, walk = thesis_nominal(), (math.radians(-1.5), math.radians(-2.5))
    else:
        walker, walk = r.derivation.walker, targets.walk_incline_rad
    slopes_all = targets.map_incline.values_rad()
    slopes = _sample(slopes_all, walk, a.cells)
    opts = MapOptions(confirm_steps=a.steps)
    st = _stride_times(KneedSpec(walker), math.radians(a.stride_deg))
    if st is not None:
        print(f"one stride at {a.stride_deg:g} deg (fast engine, the maps' options): "
              f"{st[0]:.2f} ms, its replay {st[1]:.2f} ms, its recording {st[2]:.2f} ms")
    out = {}
    for engine in ("fast",) + (() if a.no_reference else ("reference",)):
        spec = KneedSpec(walker, engine=engine)
        spec.model().step(spec.guess(slopes[0]), slopes[0])  # JIT / warm-up
        dt, cells = _run(spec, slopes, walk, opts)
        out[engine] = (dt, [c.label.value for c in cells], [c.walks for c in cells])
        print(f"{engine:9s}: {len(cells)} cells in {dt:7.2f} s = {len(cells) / dt:7.3f} "
              f"cells/s (1 process); {Counter(out[engine][1])}")
    rate = len(slopes) / out["fast"][0]
    same = True
    if "reference" in out:
        ratio = out["reference"][0] / out["fast"][0]
        same = out["fast"][2] == out["reference"][2]
        print(f"fast / reference speed ratio: {ratio:.1f}x; identical walk/fall labels: "
              f"{same}; identical labels: {out['fast'][1] == out['reference'][1]}")
    spec = KneedSpec(walker)
    reqs = requests_from_targets(spec, targets, opts)
    full = sum(len(q.axis.values) * len(q.slopes) for q in reqs)
    print(f"full map set: {len(reqs)} maps, {full} cells; at the sample rate on {a.jobs} "
          f"processes: {full / (rate * a.jobs) / 60:.1f} min")
    if a.map or a.all:
        names = None if a.all else [a.param]
        qs = requests_from_targets(spec, targets, opts, names)
        t0 = time.perf_counter()
        with make_executor("local", a.jobs) as ex:
            maps = compute_maps(spec, qs, opts, executor=ex, progress=True)
        dt = time.perf_counter() - t0
        n = sum(m.walk_mask().size for m in maps.values())
        nw = sum(int(m.walk_mask().sum()) for m in maps.values())
        what = "full map set" if a.all else f"map {a.param}"
        print(f"{what}: {n} cells in {dt:.1f} s = {n / dt:.2f} cells/s on {a.jobs} "
              f"processes ({nw} walk)" + ("" if a.all else
                                          f"; full set at this rate: {full / (n / dt) / 60:.1f} min"))
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
