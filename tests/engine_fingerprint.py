"""Behaviour fingerprint of the engines and the map classification that the maps' cache is
keyed on (``pipeline.dynamics.kneed.ENGINE_VERSION``, ``pipeline.dynamics.simplest
.ENGINE_VERSION``, ``pipeline.stability.maps.MAPS_VERSION``); ``tests/test_engine_version.py``
compares it with ``tests/data/engine_fingerprint.json``.

    .venv/bin/python tests/engine_fingerprint.py --write   # after bumping a version

Inputs are fixed (the thesis nominal walker with the printed ±0.5 rad foot arc, not bom/,
so that a design change does not look like an engine change) and stored with the outputs.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "data" / "engine_fingerprint.json"
sys.path.insert(0, str(ROOT))

from pipeline.dynamics import kneed, simplest  # noqa: E402
from pipeline.dynamics.gait import find_gait  # noqa: E402
from pipeline.dynamics.kneed import KneedWalker, table_3_1_state  # noqa: E402
from pipeline.dynamics.simplest import GARCIA_GAMMA, GARCIA_LONG, SimplestWalker  # noqa: E402
from pipeline.model import thesis_nominal  # noqa: E402
from pipeline.stability import maps  # noqa: E402
from pipeline.stability.maps import KneedSpec, MapOptions, classify_slopes  # noqa: E402

# (name, KneedWalker keyword options, engine, slope [deg], asymmetric walker, start)
KNEED_CASES = (
    ("unilateral -3", {}, "fast", -3.0, False, "guess"),
    ("unilateral -1", {}, "fast", -1.0, False, "guess"),
    ("asymmetric -3 inner", {}, "fast", -3.0, True, "guess"),
    ("falls -6", {}, "fast", -6.0, False, "guess"),
    ("bilateral -2", {"heel_strike": "bilateral"}, "fast", -2.0, False, "table_3_1"),
    ("plastic -2", {"knee": "plastic", "heel_strike": "bilateral"}, "fast", -2.0, False,
     "table_3_1"),
    ("locked -3", {"knee": "locked"}, "fast", -3.0, False, "guess"),
    ("bdf -3", {"stiff_bdf": True}, "fast", -3.0, False, "guess"),
    ("reference -3", {}, "reference", -3.0, False, "guess"),
)
MAP_SLOPES_DEG = (-1.5, -2.5, -3.5, -4.5, -6.0)
METRICS = ("step_length", "knee_strike_time", "peak_knee_torque", "min_clearance",
           "integrator_steps")


def _walker(asymmetric: bool):
    w = thesis_nominal().with_values({"foot_arc": 0.5})   # the printed arc (guess tables)
    return w.with_values({"outer.m_U": w.outer.m_U + 0.03}) if asymmetric else w


def _num(v):
    return None if v is None or not math.isfinite(float(v)) else float(v)


def kneed_steps(inputs: dict | None = None, extra_options: dict | None = None) -> dict:
    """Each case's step: {name: {x0, outcome, x_next, t_step, metrics}}; ``inputs`` gives
    the stored start states (else they are made from the guess / Table 3-1);
    ``extra_options``: KneedOptions overrides for every case (to test the guard)."""
    out = {}
    for name, opts, engine, deg, asym, start in KNEED_CASES:
        m = KneedWalker(_walker(asym), engine=engine, **{**opts, **(extra_options or {})})
        s = math.radians(deg)
        if inputs is not None:
            x0 = np.asarray(inputs[name], dtype=float)
        else:
            x0 = np.asarray(m.default_guess(s) if start == "guess" else table_3_1_state())
        stance = "inner" if "inner" in name else "outer"
        r = m.step(x0, s, stance=stance)
        out[name] = {"x0": x0.tolist(), "outcome": r.outcome.value,
                     "x_next": None if r.x_next is None else np.asarray(r.x_next).tolist(),
                     "t_step": _num(r.t_step),
                     "metrics": {k: _num(r.metrics.get(k)) for k in METRICS}}
    return out


def simplest_step() -> dict:
    r = SimplestWalker().step(np.array(GARCIA_LONG), GARCIA_GAMMA)
    return {"outcome": r.outcome.value, "x_next": np.asarray(r.x_next).tolist(),
            "t_step": _num(r.t_step)}


def map_column() -> dict:
    """One column of cells of the nominal walker (fast engine), seeded at -3°."""
    spec = KneedSpec(_walker(False))
    m = spec.model()
    slopes = tuple(math.radians(d) for d in MAP_SLOPES_DEG)
    s0 = math.radians(-3.0)
    g = find_gait(m, s0, spec.guess(s0))
    slopes = tuple(sorted(slopes + (s0,), reverse=True))
    _, cells = classify_slopes(m, slopes, [(slopes.index(s0), g.state)], spec.guess,
                               MapOptions())
    return {f"{math.degrees(s):.1f}": {"label": c.label.value,
                                       "max_abs_eigenvalue": _num(c.max_abs_eigenvalue),
                                       "step_length": _num(c.step_length),
                                       "walk_steps": int(c.walk_steps)}
            for s, c in zip(slopes, cells)}


def versions() -> dict:
    return {"kneed_engine": kneed.ENGINE_VERSION, "simplest_engine": simplest.ENGINE_VERSION,
            "maps": maps.MAPS_VERSION}


def fingerprint(inputs: dict | None = None) -> dict:
    return {"versions": versions(), "kneed": kneed_steps(inputs), "simplest": simplest_step(),
            "map_column": map_column()}


# Tolerances. A last-bit change (another CPU's FMA use, a 1e-15 change of x0) flips some
# of DOPRI5's step-size decisions: measured, it moves a step's end state by up to 9e-9 and
# its RK step count by up to 1.8 %; a real change moves the counts more (error weights off:
# +20 … +80 %; rtol × 2: about 15 %).
X_ATOL = 3e-8
STEPS_RTOL = 0.03
METRIC_RTOL = 1e-6
LAMBDA_ATOL = 2e-3      # forward-difference multipliers: 1e-9 noise over a 1e-5 step
WALK_STEPS_ATOL = 2


def _close(a, b, atol=0.0, rtol=0.0) -> bool:
    if a is None or b is None:
        return a is b
    return bool(np.all(np.abs(np.asarray(a, float) - np.asarray(b, float))
                       <= atol + rtol * np.abs(np.asarray(a, float))))


def compare_kneed(golden: dict, current: dict) -> list[str]:
    """Differences of ``kneed_steps`` results beyond the tolerances, one line each."""
    out = []
    for name, g in golden.items():
        c = current.get(name)
        if c is None:
            out.append(f"{name}: missing")
            continue
        if c["outcome"] != g["outcome"]:
            out.append(f"{name}: outcome {g['outcome']} -> {c['outcome']}")
        if not _close(g["x_next"], c["x_next"], atol=X_ATOL):
            out.append(f"{name}: x_next moved by "
                       f"{np.max(np.abs(np.subtract(g['x_next'], c['x_next']))):.2g}")
        if not _close(g["t_step"], c["t_step"], atol=X_ATOL):
            out.append(f"{name}: t_step {g['t_step']} -> {c['t_step']}")
        for k, v in g["metrics"].items():
            tol = dict(rtol=STEPS_RTOL, atol=3) if k == "integrator_steps" else \
                dict(rtol=METRIC_RTOL, atol=X_ATOL)
            if not _close(v, c["metrics"].get(k), **tol):
                out.append(f"{name}: {k} {v} -> {c['metrics'].get(k)}")
    return out


def compare_simplest(golden: dict, current: dict) -> list[str]:
    ok = golden["outcome"] == current["outcome"] and \
        _close(golden["x_next"], current["x_next"], atol=1e-10) and \
        _close(golden["t_step"], current["t_step"], atol=1e-10)
    return [] if ok else [f"simplest step {golden} -> {current}"]


def compare_map_column(golden: dict, current: dict) -> list[str]:
    out = []
    for s, g in golden.items():
        c = current.get(s, {})
        if c.get("label") != g["label"]:
            out.append(f"{s} deg: label {g['label']} -> {c.get('label')}")
        elif not (_close(g["max_abs_eigenvalue"], c["max_abs_eigenvalue"], atol=LAMBDA_ATOL)
                  and _close(g["step_length"], c["step_length"], atol=1e-7)
                  and abs(g["walk_steps"] - c["walk_steps"]) <= WALK_STEPS_ATOL):
            out.append(f"{s} deg: {g} -> {c}")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help=f"write {GOLDEN.relative_to(ROOT)}")
    a = ap.parse_args(argv)
    inputs = None
    if GOLDEN.is_file():
        inputs = {k: v["x0"] for k, v in json.loads(GOLDEN.read_text())["kneed"].items()}
        inputs = inputs if set(inputs) == {c[0] for c in KNEED_CASES} else None
    fp = fingerprint(inputs)
    text = json.dumps(fp, indent=1, sort_keys=True) + "\n"
    if a.write:
        GOLDEN.parent.mkdir(parents=True, exist_ok=True)
        GOLDEN.write_text(text)
        print(f"wrote {GOLDEN}")
    else:
        print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
