"""Kneed walker: fast (numba) vs reference (scipy solve_ivp) engine, same cases.

    .venv/bin/python benchmarks/bench_kneed.py [--repeat N]

Prints per case the outcome, the max state difference after one step and the speed ratio.
The walker: the Table 3-2 nominal with the printed foot arc (±0.5 rad) and the default
(unilateral) heel strike, started from its own fixed points (``default_guess``).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from pipeline.model import thesis_nominal
from pipeline.dynamics.gait import find_gait
from pipeline.dynamics.kneed import KneedWalker


def _time(w, x0, slope, repeat):
    w.step(x0, slope)  # warm-up (compilation)
    best = math.inf
    for _ in range(repeat):
        t = time.perf_counter()
        r = w.step(x0, slope)
        best = min(best, time.perf_counter() - t)
    return r, best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    P = thesis_nominal().with_values({"foot_arc": 0.5})
    cases = [(knee, deg) for knee in ("plastic", "compliant") for deg in (-2.0, -3.0, -4.0)]
    ok = True
    print(f"{'knee':10s} {'slope':>6s} {'outcome':8s} {'max|dx|':>9s} {'fast ms':>8s} {'ref ms':>8s} {'ratio':>6s}")
    for knee, deg in cases:
        s = math.radians(deg)
        x0 = KneedWalker(P).default_guess(s)
        rf, tf = _time(KneedWalker(P, engine="fast", knee=knee), x0, s, args.repeat)
        rr, tr = _time(KneedWalker(P, engine="reference", knee=knee), x0, s, max(1, args.repeat // 2))
        same = rf.outcome is rr.outcome
        dx = (np.abs(rf.x_next - rr.x_next).max() if rf.x_next is not None and rr.x_next is not None
              else abs(rf.t_step - rr.t_step))
        ok &= same and dx < 1e-6
        print(f"{knee:10s} {deg:6.1f} {rf.outcome.value:8s} {dx:9.2e} {tf * 1e3:8.2f} {tr * 1e3:8.1f} "
              f"{tr / tf:6.0f}{'' if same else '  OUTCOMES DIFFER'}")
    print("engines agree (<1e-6)" if ok else "ENGINES DISAGREE")
    ok &= _fixed_points(P)
    return 0 if ok else 1


def _fixed_points(P) -> bool:
    """Warm-started fixed point (fast engine) and fast vs reference fixed points."""
    fast = KneedWalker(P, engine="fast")
    s0, s1 = math.radians(-2.0), math.radians(-2.1)
    g0 = find_gait(fast, s0, fast.default_guess(s0))
    t = time.perf_counter()
    g1 = find_gait(fast, s1, g0.state)
    t_warm = time.perf_counter() - t
    print(f"warm-started fixed point at -2.1 deg from the -2.0 deg one: {t_warm:.3f} s "
          f"(goal < 0.2 s), {g1.outcome.value}, {g1.newton.iterations} Newton iterations")
    ref = KneedWalker(P, engine="reference")
    t = time.perf_counter()
    gr = find_gait(ref, s0, g0.state)
    t_ref = time.perf_counter() - t
    dx = float(np.abs(gr.state - g0.state).max()) if gr.state is not None else math.inf
    print(f"fixed point at -2.0 deg, reference engine: {gr.outcome.value} in {t_ref:.1f} s, "
          f"max |x_fast - x_ref| = {dx:.2e} (goal < 1e-6)")
    return g1.outcome.value == "converged" and dx < 1e-6


if __name__ == "__main__":
    raise SystemExit(main())
