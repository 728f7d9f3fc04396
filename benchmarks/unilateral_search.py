"""Period-one gaits of the planar kneed walker with the *unilateral* (physical) heel strike.

``KneedOptions(heel_strike="unilateral")``: at heel strike the trailing foot leaves unless
it is pressed (complementarity, normal impulse >= 0; the pipeline's default since this
search), unlike the thesis's ``"bilateral"`` convention in which the ground pulls the
trailing foot (docs/kneed_model.md). The bilateral guesses below are taken explicitly.

What it does
------------
For each parameter set (``CASES``) it

1. seeds a fixed point with ``find_gait`` at a few inclines from several guesses (the
   stored unilateral seeds below, the bilateral fixed points ``default_guess`` and
   Table 3-1),
2. continues the fixed point in slope both ways (step ``--step`` degrees, 0 ... -6 deg)
   with ``find_gait`` from the neighbouring fixed point until it is lost,
3. confirms every fixed point with a ``--steps``-step forward walk (``walks``) and
   reports, per incline: max |lambda| (``Gait.max_abs_eigenvalue``), stability, step length
   and period, the swing-knee strike time, the clearance at mid-swing, the heel-strike
   impulse's friction ratio |F_t|/N (``mu_imp``; that impact is not checked against ``mu``
   by the model), the peak sampled friction ratio of the continuous phases (``mu_run``;
   brief spikes above mu = 0.8 occur at the knee strike), the integrated friction-cone
   violation (``slipJ`` [N s], ``slip`` is declared above 0.02) and the walk result,
4. prints the stable incline interval of each set and, with ``--diagnose``, why the
   nominal walker started from the bilateral state (Table 3-1 / ``default_guess``) fails
   at step 2 under the unilateral impact.

Why the nominal "never takes a second step": it is started in the *bilateral* gait's
state. The unilateral impact from that gait's pre-impact state leaves the new swing leg
with almost no forward swing (thigh -0.31, knee -1.7 rad/s at -2 deg instead of +2.5 and
-6.4) and a fast stance leg (-1.22 vs -1.06 rad/s); the stance leg vaults over in 0.36 s
while the swing knee is still 25 deg flexed -> ``knee_buckle``. The unilateral gait is a
different, longer-step gait (stance leg starting further back, slowing at mid-stance, the
swing knee locking at ~0.42 s, heel strike at ~0.70 s), which exists for the nominal
parameters but is not in the basin of attraction of the bilateral state.

Run (from the repository root, single process)::

    .venv/bin/python benchmarks/unilateral_search.py            # all sets, 0.1 deg (~3 min)
    .venv/bin/python benchmarks/unilateral_search.py --quick    # 3 sets, 0.25 deg (~30 s)
    .venv/bin/python benchmarks/unilateral_search.py --cases nominal,design_printed_arc --diagnose

Foot arcs: ``eps`` is the model default [-eps, +eps] (our assumption), ``printed`` is the
arc of the printed foot (``parts/foot.py``: ``arc_half_angle_rad`` = 0.5, i.e. [-0.5, 0.5]
rad about the lowest point), ``ext`` is docs/kneed_model.md's (-eps, 2 eps).
The design parameters come from ``generated/params.yaml`` (derived from bom/).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from pipeline.model import PlanarWalker, thesis_nominal  # noqa: E402
from pipeline.dynamics.gait import find_gait, stances, walks  # noqa: E402
from pipeline.dynamics.kneed import KneedWalker, table_3_1_state  # noqa: E402
from pipeline.dynamics.kneed_guesses import BILATERAL_SLOPES_DEG  # noqa: E402
from pipeline.dynamics.outcomes import Outcome  # noqa: E402

EPS = 0.3662
ARCS = {"eps": None, "printed": (-0.5, 0.5), "ext": (-EPS, 2 * EPS)}

# Unilateral fixed points found by this search (section states, outer leg in stance):
# nominal at -1.2 deg (arc eps) and the design (generated/params.yaml) at -2.0 deg.
SEEDS = [
    (-1.2, np.array([0.163853, 0.017475, -0.354847, 0.017475, -1.126974, 0.0, -0.265342, -1.594972])),
    (-2.0, np.array([0.188139, 0.017525, -0.378230, 0.017532, -1.272843, 0.0, -0.111424, -1.968403])),
]

# name -> (description, base ("nominal" | "design"), overrides, arc, seed slopes [deg])
CASES: dict[str, tuple[str, str, dict, str, tuple]] = {
    "nominal": ("Table 3-2 nominal", "nominal", {}, "eps", (-1.2, -1.0, -1.5)),
    "nominal_printed_arc": ("Table 3-2 nominal, printed arc +-0.5", "nominal", {}, "printed",
                            (-1.2, -2.0, -3.0)),
    "nominal_ext_arc": ("Table 3-2 nominal, arc (-eps, 2 eps)", "nominal", {}, "ext",
                        (-1.2, -2.0, -3.0)),
    "light_shank": ("m_B 0.18 (range end 0.1804)", "nominal", {"m_B": 0.18}, "eps",
                    (-0.8, -1.0, -1.2)),
    "long_shank": ("L_B 0.374 (range end)", "nominal", {"L_B": 0.374}, "eps",
                   (-1.2, -1.5, -1.0)),
    "light_hip": ("M 1.72 (design's hip mass)", "nominal", {"M": 1.7232}, "eps",
                  (-1.2, -1.5, -1.0)),
    "design": ("design (generated/params.yaml)", "design", {}, "eps", (-2.0, -1.5, -1.2)),
    "design_printed_arc": ("design, printed arc +-0.5", "design", {}, "printed",
                           (-2.0, -3.0, -1.5)),
}
QUICK_CASES = ("nominal", "nominal_printed_arc", "design_printed_arc")


def base_params(kind: str) -> PlanarWalker:
    if kind == "nominal":
        return thesis_nominal()
    with open(ROOT / "generated" / "params.yaml") as fh:
        return PlanarWalker.from_params_dict(yaml.safe_load(fh))


def make_walker(case: str) -> KneedWalker:
    _, kind, over, arc, _ = CASES[case]
    p = base_params(kind)
    if over:
        p = p.with_values(over)
    return KneedWalker(p, heel_strike="unilateral", foot_arc=ARCS[arc])


def guesses(w: KneedWalker, extra=()) -> list[np.ndarray]:
    g = [x for x in extra] + [x for _, x in SEEDS]
    g += [w.default_guess(math.radians(d)) for d in BILATERAL_SLOPES_DEG[::2]]
    g.append(table_3_1_state())
    return g


def solve(w, slope_deg, cands, settle=20):
    for x0 in cands:
        g = find_gait(w, math.radians(slope_deg), x0, settle_steps=settle, try_period_two=False)
        if g.outcome is Outcome.CONVERGED:
            return g
    return None


def impact_friction(w: KneedWalker, g) -> float:
    """max |F_t|/N of the heel-strike impulse over the steps of the stride (recomputed from
    the pre-impact state with the model's own impact choice)."""
    worst = 0.0
    for st, leg in zip(g.steps, stances(w)):
        y = st.metrics["pre_impact_state"]
        p, _ = w.setup(g.slope, leg)
        _, imp, _, _ = w._impact_lcp(y, p, ["f2", "k2"], "f1", "k1")
        worst = max(worst, abs(imp["f2x"]) / max(imp["f2n"], 1e-12))
        if imp.get("f1n") is not None and st.metrics.get("trailing_foot_stays"):
            worst = max(worst, abs(imp["f1x"]) / max(imp["f1n"], 1e-12))
    return worst


def scan_case(case: str, step: float, n_walk: int, lo=-6.0, hi=0.0) -> list[dict]:
    w = make_walker(case)
    seed = None
    for d in CASES[case][4]:
        seed = solve(w, d, guesses(w))
        if seed is not None:
            break
    if seed is None:
        return []
    d0 = round(math.degrees(seed.slope), 4)
    found = {d0: seed}
    for direction in (-1, 1):
        g, d = seed, d0
        while True:
            d = round(d + direction * step, 4)
            if d < lo - 1e-9 or d > hi + 1e-9:
                break
            r = solve(w, d, [g.state])
            if r is None:
                break
            found[d] = g = r
    rows = []
    for d in sorted(found, reverse=True):
        g = found[d]
        wk = walks(w, g.state, g.slope, n_walk, record=False)
        per = len(stances(w))   # compare after whole strides (2 steps for unequal legs)
        dev = float(np.max(np.abs(wk.states[-1 - (len(wk.states) - 1) % per] - g.state)))
        rows.append(dict(slope=d, lam=g.max_abs_eigenvalue, stable=g.stable,
                         L=g.step_length, T=g.step_period,
                         t_knee=g.steps[0].metrics.get("knee_strike_time"),
                         clear=g.metrics.get("min_clearance"),
                         mu_imp=impact_friction(w, g), mu_run=g.metrics.get("friction_ratio"),
                         slip=max(st.metrics.get("slip_impulse", 0.0) for st in g.steps),
                         walk=f"{wk.n_steps}/{n_walk}" + (" ok" if wk.survived and dev < 1e-6
                                                          else f" dev {dev:.1e}"),
                         state=g.state))
    return rows


def edge_reasons(case: str, rows: list[dict], step: float) -> tuple[str, str]:
    """Why the gait ends beyond each edge: outcome of a walk from the edge fixed point."""
    w = make_walker(case)
    out = []
    for i, row in enumerate((rows[0], rows[-1])):
        d = row["slope"] + (step if i == 0 else -step)
        if not (-6.0 - 1e-9 <= d <= 1e-9):
            out.append("end of scan")
            continue
        wk = walks(w, row["state"], math.radians(d), 20, record=False)
        last = wk.steps[-1]
        out.append(f"{d:+.2f}: {wk.outcome.value} at step {len(wk.steps)}"
                   + (f" ({last.metrics.get('detail')})" if not wk.survived else ""))
    return out[0], out[1]


def diagnose(slope_deg: float = -2.0) -> None:
    """The nominal walker started in the bilateral gait's state under the unilateral impact."""
    s = math.radians(slope_deg)
    p = thesis_nominal()
    wb = KneedWalker(p, heel_strike="bilateral")
    wu = KneedWalker(p, heel_strike="unilateral")
    x0 = wb.default_guess(s)
    rb, ru = wb.step(x0, s), wu.step(x0, s)
    print(f"\nDiagnosis at {slope_deg} deg, from the bilateral fixed point (default_guess):")
    print("  post-impact rates [dth_sU, dth_wU, dth_wK] bilateral "
          f"{np.round(rb.x_next[[4, 6, 7]], 3)}, unilateral {np.round(ru.x_next[[4, 6, 7]], 3)}"
          f" (Table 3-1: [-0.878, 1.956, -5.057])")
    r2 = wu.step(ru.x_next, s, stance="inner", record=True)
    q = r2.trajectory.q[-1]
    print(f"  unilateral step 2: {r2.outcome.value} at t = {r2.t_step:.3f} s ({r2.metrics['detail']});"
          f" swing knee {math.degrees(q[5]):.1f} deg, stance thigh {q[2]:.3f}, swing thigh {q[4]:.3f} rad"
          f" (bilateral step: knee strike {rb.metrics['knee_strike_time']:.3f} s,"
          f" heel strike {rb.t_step:.3f} s)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true",
                    help=f"only {', '.join(QUICK_CASES)}, 0.25 deg steps, 10-step walks")
    ap.add_argument("--cases", default=None, help="comma-separated: " + ", ".join(CASES))
    ap.add_argument("--step", type=float, default=None, help="slope step [deg] (default 0.1)")
    ap.add_argument("--steps", type=int, default=None, help="confirmation walk length (30)")
    ap.add_argument("--diagnose", action="store_true", help="explain the nominal's failure")
    ap.add_argument("--brief", action="store_true", help="summary lines only")
    a = ap.parse_args(argv)
    cases = (a.cases.split(",") if a.cases else list(QUICK_CASES if a.quick else CASES))
    step = a.step if a.step is not None else (0.25 if a.quick else 0.1)
    n_walk = a.steps if a.steps is not None else (10 if a.quick else 30)
    for c in cases:
        if c not in CASES:
            ap.error(f"unknown case {c!r}; choose from {', '.join(CASES)}")
    if a.diagnose:
        diagnose()
    summary = []
    t0 = time.time()
    for c in cases:
        t1 = time.time()
        rows = scan_case(c, step, n_walk)
        print(f"\n== {c}: {CASES[c][0]} (arc {CASES[c][3]}) ==")
        if not rows:
            print("   no unilateral fixed point found from the seeds")
            summary.append((c, "none", "", "", ""))
            continue
        if not a.brief:
            print(f"{'slope':>7} {'max|l|':>7} {'stable':>6} {'L [m]':>6} {'T [s]':>6} {'t_knee':>6}"
                  f" {'clear':>6} {'mu_imp':>6} {'mu_run':>6} {'slipJ':>7}  walk")
            for r in rows:
                print(f"{r['slope']:7.2f} {r['lam']:7.3f} {str(r['stable']):>6} {r['L']:6.3f} "
                      f"{r['T']:6.3f} {r['t_knee'] or float('nan'):6.3f} "
                      f"{(r['clear'] if r['clear'] is not None else float('nan')):6.4f} "
                      f"{r['mu_imp']:6.3f} {r['mu_run'] or 0:6.3f} {r['slip']:7.1e}  {r['walk']}")
        stable = [r for r in rows if r["stable"] and r["walk"].endswith("ok")]
        shallow, steep = edge_reasons(c, rows, step)
        iv = (f"[{min(r['slope'] for r in stable):.2f}, {max(r['slope'] for r in stable):.2f}]"
              if stable else "none")
        lam = f"{max(r['lam'] for r in stable):.3f}" if stable else ""
        print(f"   stable & walking: {iv} deg, max|l| <= {lam}; beyond shallow end {shallow};"
              f" beyond steep end {steep}  ({time.time() - t1:.0f} s)")
        summary.append((c, iv, lam, shallow, steep))
    print("\nSummary (unilateral heel strike, compliant knees, mu = 0.8):")
    print(f"{'case':22s} {'stable incline [deg]':>22s} {'max|l|':>7s}")
    for c, iv, lam, *_ in summary:
        print(f"{c:22s} {iv:>22s} {lam:>7s}")
    print(f"total {time.time() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
