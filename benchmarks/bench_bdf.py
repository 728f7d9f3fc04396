"""NDF/BDF (:mod:`pipeline.dynamics.numerics.bdf`) vs DOPRI5 (:mod:`pipeline.dynamics.numerics.dopri5`), with
equal error weights and with the stop's rate weighted (``dopri5 w``, the walker's
default: ``KneedOptions.stop_rate_tol_factor``), on the walker's stiff
engaged-compliant-knee phase.

    .venv/bin/python benchmarks/bench_bdf.py [--repeat N]

The phase is the 4th phase integration of one outer-stance step of the repository's
design (bom/) on its gait at a -3° slope (``KneedWalker.phase_calls``). Prints one line
per integrator: wall time per call (after a JIT warm-up, mean over ``--repeat`` calls),
accepted steps, RHS evaluations (counted by a separately bound counting rhs, which
includes the finite-difference Jacobian's evaluations for BDF) and the difference of the
event time / event state from the DOPRI5 result; plus scipy's ``solve_ivp(BDF)`` on the
same interval for reference.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np
from numba import njit
from scipy.integrate import solve_ivp

from pipeline.design.build import compute
from pipeline.dynamics import kneed_eom as E
from pipeline.dynamics.gait import find_gait
from pipeline.dynamics.kneed import KneedOptions, KneedWalker
from pipeline.dynamics.numerics import bdf
from pipeline.dynamics.numerics import dopri5 as dopri
from pipeline.stability.maps import KneedSpec

BOM = Path(__file__).resolve().parents[1] / "bom"

_fast_rhs = E.FAST.rhs


@njit(cache=True)
def _counting_rhs(t, y, p, mode, kp, out):
    # the counter is an extra last element of kp (the kneed rhs/monitor read fixed slots)
    kp[kp.shape[0] - 1] += 1.0
    _fast_rhs(t, y, p, mode, kp, out)


def knee_phase():
    """Arguments of the stiff phase call (as the ``knee_phase`` fixture of tests/test_bdf.py)."""
    r = compute(BOM, progress=False)
    spec = KneedSpec(r.derivation.walker)
    m = KneedWalker(r.derivation.walker)     # the engine's defaults: DOPRI5 throughout
    s = math.radians(-3.0)
    g = find_gait(m, s, spec.guess(s))
    caps = m.phase_calls(g.state, s, stance="outer")
    return caps[3][:11]     # without its error weights (the 12th argument)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=20)
    args = ap.parse_args(argv)
    a = knee_phase()
    y0, t0, t_end, p, mode, kp, mask, rtol, atol, h_fixed, record = a
    tag = E.SOURCE_DIGEST
    dop = (dopri.bind(E.FAST.rhs, E.FAST.monitor, f"kneed_{tag}")[0],
           dopri.bind(_counting_rhs, E.FAST.monitor, f"kneed_count_dopri_{tag}")[0])
    ones = np.ones(E.NY)
    weighted = ones.copy()
    weighted[E.Y_QD2K] = KneedOptions().stop_rate_tol_factor
    # name: (integrator, its rhs-counting twin, extra trailing arguments)
    engines = {
        "dopri5": dop + ((ones, *dopri.no_tape()),),
        "dopri5 w": dop + ((weighted, *dopri.no_tape()),),
        "bdf": (bdf.bind(E.FAST.rhs, E.FAST.monitor, f"kneed_{tag}")[0],
                bdf.bind(_counting_rhs, E.FAST.monitor, f"kneed_count_bdf_{tag}")[0],
                bdf.no_tape(E.NY)),
    }
    res = {}
    print(f"stiff phase: t0={t0:.6f}  mode={mode.tolist()}  rtol={rtol:g} atol={atol:g}")
    print(f"{'integrator':12s} {'ms/call':>8s} {'steps':>6s} {'rhs':>6s} {'event':>5s} "
          f"{'t_ev - t0':>12s} {'|dt_ev|':>9s} {'max|dy_ev|':>10s}")
    for name, (f, fc, extra) in engines.items():
        out = f(*a, E.N_EV, E.N_ACC, *extra)  # warm-up (compilation / cache load)
        t1 = time.perf_counter()
        for _ in range(args.repeat):
            out = f(*a, E.N_EV, E.N_ACC, *extra)
        ms = (time.perf_counter() - t1) / args.repeat * 1e3
        kpc = np.concatenate([kp, [0.0]])
        fc(y0, t0, t_end, p, mode, kpc, mask, rtol, atol, h_fixed, record, E.N_EV, E.N_ACC,
           *extra)
        res[name] = out
        ref = res["dopri5"]
        dt = abs(out[2] - ref[2])
        dy = np.max(np.abs(out[3] - ref[3]))
        print(f"{name:12s} {ms:8.3f} {out[7]:6d} {int(kpc[-1]):6d} {out[1]:5d} "
              f"{out[2] - t0:12.9f} {dt:9.2e} {dy:10.2e}")


    def fun(t, y):
        o = np.empty(E.NY)
        E.PY.rhs(t, y, p, mode, kp, o)
        return o

    t1 = time.perf_counter()
    sol = solve_ivp(fun, (t0, res["dopri5"][2]), y0, method="BDF", rtol=rtol, atol=atol)
    ms = (time.perf_counter() - t1) * 1e3
    print(f"{'scipy BDF':12s} {ms:8.1f} {len(sol.t) - 1:6d} {sol.nfev + sol.njev * E.NY:6d} "
          f"{'-':>5s} {sol.t[-1] - t0:12.9f} {'(to t_ev)':>9s} "
          f"{np.max(np.abs(sol.y[:, -1] - res['dopri5'][3])):10.2e}   "
          f"(nfev {sol.nfev}, njev {sol.njev}, pure Python rhs)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
