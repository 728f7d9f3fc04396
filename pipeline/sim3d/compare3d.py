"""The 3D (MuJoCo) envelope next to the planar one and the thesis's Adams result.

For each incline of a list (default −0.5° … −5.5° by 0.5°, constant slopes) three answers:

* **planar, unilateral heel strike** (push-only ground, as in MuJoCo and on the robot; the
  pipeline's model, used by ``pdw maps`` and ``pdw check``): a period-one gait by
  :func:`pipeline.dynamics.gait.find_gait` by continuation in slope from the middle incline
  outwards (from the convention's default guess where that fails), confirmed by
  a forward walk; its max |λ|, step length, speed, and the two legs' step lengths and
  periods (the *leg mismatch*);
* **planar, bilateral heel strike** (the thesis's DAE convention, in which the ground pulls
  the trailing foot): the same, for comparison with the thesis;
* **3D** (:func:`pipeline.sim3d.ramps.simulate` on a constant slope): started from the planar
  (unilateral) fixed point at that incline (or, with none, the nearest incline that has
  one), walked up to ``steps`` steps: outcome, steps taken, mean step length and speed,
  the outer- and inner-stance steps' mean lengths and periods.

The thesis's Adams model walked on −0.9° … −4.7° and fell at −4.8° on its first ramp.

Writes ``generated/compare3d.json`` (no wall-clock times: the same inputs give the same
bytes) and ``generated/compare3d.png`` (steps walked against incline with the planar and
thesis bands; hip velocity of the planar gait and of the 3D run at one incline). The JSON's
``key`` is a digest of the planar parameters, the BOM digest, the options and the sources
of the models, so the report can tell a stale comparison from a fresh one.
"""

from __future__ import annotations

import io
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import matplotlib
import numpy as np
from tqdm import tqdm

from pipeline.core.atomic import dumps_json
from pipeline.core.outputs import OutputSet
from pipeline.core.cache import digest
from pipeline.core.errors import PdwError
from pipeline.core.numbers import round_sig_or_none
from pipeline.design.build import Design
from pipeline.dynamics.gait import find_gait, walks
from pipeline.dynamics.kneed import ENGINE_VERSION, HeelStrike, KneedWalker
from pipeline.sim3d import ramps
from pipeline.sim3d.mjcf import design_spec

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COMPARE_FILE = "compare3d.json"
COMPARE_PNG = "compare3d.png"
THESIS_ADAMS_RANGE_DEG = (-0.9, -4.7)   # thesis, Adams, ramp 1: walks to −4.7, falls at −4.8
DEFAULT_SLOPES_DEG = tuple(-0.5 - 0.5 * i for i in range(11))
DEFAULT_STEPS = 20
PLANAR_WALK_STEPS = 20
HIP_TRACE_STEPS = 4
# What the comparison computes (this module, ramps.py and mjcf.py): bump it when a change
# moves a number of compare3d.json; the planar side is versioned by kneed.ENGINE_VERSION.
# An edit that keeps behaviour keeps the stored comparison fresh.
VERSION = 2
_OTHER = {"outer": "inner", "inner": "outer"}


@dataclass(frozen=True)
class CompareOptions:
    """Inclines [deg] (negative downhill), 3D steps per incline, the incline [deg] of the
    hip-velocity panel (None: the middle incline where the planar gait walks)."""

    slopes_deg: tuple[float, ...] = DEFAULT_SLOPES_DEG
    steps: int = DEFAULT_STEPS
    trace_slope_deg: float | None = None
    ramps: tuple[int, ...] = (1, 2, 3)

    def __post_init__(self):
        if not self.slopes_deg:
            raise ValueError("at least one incline is needed")
        if not all(math.isfinite(s) for s in self.slopes_deg):
            raise ValueError(f"inclines must be finite, got {self.slopes_deg}")
        if self.steps < 1:
            raise ValueError(f"steps must be >= 1, got {self.steps}")
        bad = [r for r in self.ramps if r not in ramps.RAMPS]
        if bad:
            raise ValueError(f"unknown ramp(s) {bad}; allowed: {sorted(ramps.RAMPS)}")


def comparison_key(walker, bom_sha256: str, options: CompareOptions) -> str:
    """Digest of everything the comparison depends on (``walker``: the design's planar
    walker, ``bom_sha256``: its BOM digest)."""
    import mujoco

    return digest({"version": VERSION, "walker": walker.to_flat(), "bom": bom_sha256,
                   "slopes_deg": [float(s) for s in options.slopes_deg],
                   "steps": options.steps, "trace": options.trace_slope_deg,
                   "ramps": list(options.ramps),
                   "mujoco": mujoco.__version__,
                   "planar": {"kneed_engine": ENGINE_VERSION}})


def _f(x) -> float | None:
    """A finite float rounded to 10 significant digits (stable JSON), else None."""
    return round_sig_or_none(x, 10)


def _leg_split(lengths: Sequence[float], periods: Sequence[float], stances: Sequence[str]):
    """Mean step length [m] and period [s] per stance leg."""
    out = {}
    for leg in ("outer", "inner"):
        L = [l for l, s in zip(lengths, stances) if s == leg]
        T = [t for t, s in zip(periods, stances) if s == leg]
        out[leg] = {"step_length_m": _f(np.mean(L)) if L else None,
                    "period_s": _f(np.mean(T)) if T else None, "steps": len(L)}
    return out


def _planar(walker, slope: float, heel_strike, last: dict):
    """(row dict, gait) of the planar model with ``heel_strike`` at ``slope``: a period-one
    gait from the previous incline's fixed point (``last[heel_strike]``, continuation),
    else from the convention's default guess, confirmed by a forward walk."""
    model = KneedWalker(walker, heel_strike=heel_strike)
    g = None
    for guess in (last.get(heel_strike), model.default_guess(slope)):
        if guess is None:
            continue
        g = find_gait(model, slope, guess, try_period_two=False, settle_steps=10)
        if g.outcome.value == "converged":
            break
    if g.state is not None and g.stable:
        last[heel_strike] = g.state
    d = {"outcome": g.outcome.value, "stable": bool(g.stable),
         "max_abs_eigenvalue": _f(g.max_abs_eigenvalue), "step_length_m": _f(g.step_length),
         "speed_m_s": _f(g.speed), "walks": False, "legs": None, "detail": g.reason}
    if g.state is None:
        return d, g
    w = walks(model, g.state, slope, PLANAR_WALK_STEPS, record=False)
    d["walks"] = bool(g.stable and w.survived)
    if not w.survived:
        d["detail"] = f"walk from the fixed point: {w.outcome.value} at step {w.n_steps + 1}"
    st = w.steps[:2]
    if len(st) == 2 and all(s.outcome.value == "step" for s in st):
        d["legs"] = _leg_split([s.metrics["step_length"] for s in st],
                               [s.t_step for s in st], w.stance[:2])
    return d, g


def _mujoco_run(spec, walker, slope: float, g, steps: int, record: bool):
    if g is not None and g.state is not None and g.outcome.walks:
        start = ramps.Start(slope, np.asarray(g.state, dtype=float),
                            "planar fixed point at this incline")
    else:
        try:
            start = ramps.planar_start(walker, slope)
        except PdwError as e:
            return {"outcome": "no_start", "detail": str(e), "steps": 0, "walks": False}, None
    surf = ramps.surface((slope,), max(10.0, 0.6 * steps + 2.0))
    res = ramps.simulate(spec, walker, surf, start, max_steps=steps, record=record)
    st = res.steps
    d = {"outcome": res.outcome.value, "detail": res.detail, "steps": res.n_steps,
         "walks": res.n_steps >= steps, "start": start.note,
         "start_slope_deg": math.degrees(start.slope_rad), "scuffs": res.scuffs,
         "t_end_s": _f(res.t_end_s),
         "step_length_m": _f(np.mean([s.length_m for s in st])) if st else None,
         "speed_m_s": (_f(sum(s.length_m for s in st) / sum(s.period_s for s in st))
                       if st else None),
         # by the leg in stance *during* the step, as the planar rows (a StepEvent names
         # the leg that touched down)
         "legs": _leg_split([s.length_m for s in st], [s.period_s for s in st],
                            [_OTHER[s.stance] for s in st]) if st else None}
    return d, res


def _ramp_run(spec, walker, k: int, record: bool):
    """One of the thesis's ramps (:data:`pipeline.sim3d.ramps.RAMPS`) from the planar fixed
    point at its first plateau: per plateau walked / fell, steps, settling, step length,
    speed."""
    ramp = ramps.RAMPS[k]
    surf = ramps.ramp_surface(ramp)
    try:
        start = ramps.planar_start(walker, surf.plateau_slopes_rad[0])
    except PdwError as e:
        return {"ramp": k, "name": ramp.name, "outcome": "no_start", "detail": str(e),
                "plateaus": []}, None
    res = ramps.simulate(spec, walker, surf, start, record=record)
    plateaus = [{kk: (_f(v) if isinstance(v, float) else v) for kk, v in p.items()}
                for p in ramps.plateau_summary(res, surf)]
    walked = [p["slope_deg"] for p in plateaus if p["status"] == "walked"]
    fell = [p["slope_deg"] for p in plateaus if p["status"] not in ("walked", "not reached")]
    settle = [p["settle_steps"] for p in plateaus[1:] if p["status"] == "walked"
              and p["settle_steps"] is not None]
    return {"ramp": k, "name": ramp.name, "outcome": res.outcome.value, "detail": res.detail,
            "steps": res.n_steps, "start": start.note,
            "walked_deg": [walked[0], walked[-1]] if walked else None,
            "fell_at_deg": fell[0] if fell else None,
            "settle_steps_max": max(settle) if settle else None,
            "plateaus": plateaus}, res


def compare(design: Design, options: CompareOptions = CompareOptions(),
            progress: bool = False) -> tuple[dict, bytes]:
    """(document, PNG) of the comparison of ``design`` (module docstring)."""
    walker, spec = design.walker, design_spec(design)
    slopes = [math.radians(s) for s in options.slopes_deg]
    runs, gaits = {}, {}
    it = tqdm(total=len(slopes), desc="3D vs planar", unit="incline") if progress else None
    # continuation from the middle incline outwards (each side from the middle's gaits)
    mid = len(slopes) // 2
    order = list(range(mid, len(slopes))) + list(range(mid - 1, -1, -1))
    by_index, start_last = {}, None
    last = {HeelStrike.UNILATERAL: None, HeelStrike.BILATERAL: None}
    for i in order:
        if i == mid - 1 and start_last is not None:
            last = dict(start_last)
        s = slopes[i]
        uni, g = _planar(walker, s, HeelStrike.UNILATERAL, last)
        bi, _ = _planar(walker, s, HeelStrike.BILATERAL, last)
        if i == mid:
            start_last = dict(last)
        d3, res = _mujoco_run(spec, walker, s, g, options.steps, record=True)
        deg = math.degrees(s)
        by_index[i] = {"slope_deg": round(deg, 9), "planar_bilateral": bi,
                       "planar_unilateral": uni, "mujoco": d3}
        runs[deg], gaits[deg] = res, g
        if it is not None:
            it.update(1)
    if it is not None:
        it.close()
    rows = [by_index[i] for i in range(len(slopes))]
    walk_deg = [r["slope_deg"] for r in rows if r["planar_unilateral"]["walks"]]
    if options.trace_slope_deg is not None:
        target = options.trace_slope_deg
    elif walk_deg:
        target = sorted(walk_deg)[len(walk_deg) // 2]
    else:
        target = rows[len(rows) // 2]["slope_deg"]
    tdeg = min(runs, key=lambda d: abs(d - target))
    planar_trace = None
    g = gaits[tdeg]
    if g is not None and g.state is not None:
        w = walks(KneedWalker(walker), g.state, math.radians(tdeg), HIP_TRACE_STEPS,
                  record=True)   # the pipeline's (unilateral) model, as the 3D run
        if w.trajectories:
            planar_trace = (np.concatenate([tr.t for tr in w.trajectories]),
                            np.concatenate([tr.qd[:, 0] for tr in w.trajectories]))
    ramp_docs, ramp1 = [], None
    for k in options.ramps:
        d, res = _ramp_run(spec, walker, k, record=(k == options.ramps[0]))
        ramp_docs.append(d)
        if k == options.ramps[0]:
            ramp1 = (d, res)
    doc = {
        "key": comparison_key(walker, design.bom.hash, options),
        "ramps": ramp_docs,
        "units": {"slope": "deg (negative downhill)", "step_length": "m", "speed": "m/s",
                  "period": "s"},
        "options": {"slopes_deg": list(options.slopes_deg), "steps": options.steps,
                    "ramps": list(options.ramps), "trace_slope_deg": options.trace_slope_deg,
                    "planar_walk_steps": PLANAR_WALK_STEPS},
        "thesis_adams_range_deg": list(THESIS_ADAMS_RANGE_DEG),
        "planar_bilateral_range_deg": _span([r["slope_deg"] for r in rows
                                             if r["planar_bilateral"]["walks"]]),
        "planar_unilateral_range_deg": _span([r["slope_deg"] for r in rows
                                              if r["planar_unilateral"]["walks"]]),
        "mujoco_range_deg": _span([r["slope_deg"] for r in rows if r["mujoco"]["walks"]]),
        "trace_slope_deg": tdeg,
        "rows": rows,
    }
    png = figure(doc, planar_trace, runs[tdeg], ramp1)
    return doc, png


def _span(deg: Sequence[float]):
    """[gentlest, steepest] of the inclines [deg] listed, or None."""
    return [max(deg), min(deg)] if deg else None


def figure(doc: Mapping, planar_trace, run, ramp=None) -> bytes:
    """Steps walked against incline (planar and thesis bands shaded), the hip velocity of
    the planar gait and the 3D run at ``doc['trace_slope_deg']``, and (``ramp`` = (summary,
    SimResult)) the first ramp's hip velocity and plateau inclines against time."""
    rows = doc["rows"]
    deg = np.array([r["slope_deg"] for r in rows])
    n = 3 if ramp is not None and ramp[1] is not None else 2
    fig, ax = plt.subplots(n, 1, figsize=(9, 3.3 * n))
    a = ax[0]
    lo, hi = doc["thesis_adams_range_deg"]
    a.axvspan(hi, lo, color="0.85", label="thesis Adams: walks")
    for key, colour, lab, dy in (
            ("planar_unilateral", "tab:orange", "planar, unilateral heel strike", 2.0),
            ("planar_bilateral", "tab:green", "planar, thesis bilateral heel strike", 1.0)):
        ok = [r[key]["walks"] for r in rows]
        a.scatter(deg[ok], np.full(sum(ok), doc["options"]["steps"] + dy), marker="s",
                  color=colour, label=f"{lab}: stable gait")
    n3 = np.array([r["mujoco"]["steps"] for r in rows])
    a.bar(deg, n3, width=0.3, color="tab:blue", label="3D (MuJoCo): steps walked")
    a.axhline(doc["options"]["steps"], color="tab:blue", lw=0.6, ls="--")
    a.set_xlabel("incline [deg]")
    a.set_ylabel("steps walked (3D) [-]")
    a.set_xlim(deg.min() - 0.5, deg.max() + 0.5) if deg.size else None
    a.invert_xaxis()
    a.legend(fontsize=7, loc="center left")
    a.set_title("where the walker walks: 3D vs planar vs thesis", fontsize=9)
    b = ax[1]
    if planar_trace is not None:
        b.plot(planar_trace[0], planar_trace[1], color="tab:orange", lw=0.9,
               label="planar gait (unilateral heel strike)")
    if run is not None and run.trace.t:
        b.plot(run.trace.t, run.trace.hip_speed, color="tab:blue", lw=0.8,
               label=f"3D: {run.outcome.value} after {run.n_steps} steps")
        for s in run.steps:
            b.axvline(s.t_s, color="0.8", lw=0.5)
    b.set_xlabel("time [s]")
    b.set_ylabel("hip velocity along the slope [m/s]")
    b.set_title(f"hip velocity at {doc['trace_slope_deg']:.2f} deg (the two legs differ: "
                "alternating steps differ)", fontsize=9)
    b.legend(fontsize=7)
    if n == 3:
        summary, res = ramp
        c = ax[2]
        c.plot(res.trace.t, res.trace.hip_speed, color="k", lw=0.5)
        c.set_xlabel("time [s]")
        c.set_ylabel("hip velocity along the ground [m/s]")
        c2 = c.twinx()
        tt = [s_.t_s for s_ in res.steps]
        inc = [summary["plateaus"][s_.plateau]["slope_deg"] for s_ in res.steps]
        c2.step(tt, inc, where="post", color="tab:red", lw=0.8)
        c2.set_ylabel("plateau incline [deg]", color="tab:red")
        c.set_title(f"3D on {summary['name']}: {summary['outcome']} "
                    f"(walked {summary['walked_deg']} deg, fell at {summary['fell_at_deg']} deg; "
                    "thesis Adams: walks to -4.7, falls at -4.8)", fontsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def write(doc: Mapping, png: bytes, out_dir: Path | str) -> list[Path]:
    """Write the JSON and PNG into ``out_dir`` as one transaction; returns the files that
    changed."""
    outputs = OutputSet(out_dir)
    outputs.put_bytes(COMPARE_FILE, dumps_json(doc).encode())
    outputs.put_bytes(COMPARE_PNG, png)
    return outputs.commit().changed_paths


# -- the stored comparison ------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class StoredComparison:
    """``compare3d.json`` as ``pdw compare3d`` wrote it (:func:`compare`'s document) and its
    PNG (None when missing). ``fresh``: its key is the design's (same planar walker, BOM,
    options, models); a stale one was computed for another design or code."""

    document: Mapping
    fresh: bool
    png: bytes | None

    @property
    def rows(self) -> list[Mapping]:
        """One entry per incline: ``slope_deg``, ``planar_unilateral``,
        ``planar_bilateral``, ``mujoco`` (see :func:`compare`)."""
        return list(self.document["rows"])

    @property
    def ramps(self) -> list[Mapping]:
        """One entry per thesis ramp walked in 3D."""
        return list(self.document.get("ramps", []))

    @property
    def steps(self) -> int:
        """The 3D steps walked at most on each incline."""
        return int(self.document["options"]["steps"])

    def range_deg(self, model: str) -> list[float] | None:
        """[gentlest, steepest] incline [deg] where ``model`` ("planar_unilateral",
        "planar_bilateral", "mujoco") walks, or None."""
        return self.document.get(f"{model}_range_deg")


def load(out_dir: Path | str, design: Design) -> StoredComparison | str:
    """The comparison stored in ``out_dir`` with its freshness for ``design``, or why
    there is none (a sentence)."""
    out = Path(out_dir)
    try:
        doc = json.loads((out / COMPARE_FILE).read_text())
    except (OSError, ValueError):
        doc = None
    if not isinstance(doc, Mapping) or "rows" not in doc:
        return f"no {COMPARE_FILE} (run `pdw compare3d`)"
    try:
        o = doc["options"]
        key = comparison_key(design.walker, design.bom.hash, CompareOptions(
            tuple(o["slopes_deg"]), int(o["steps"]), o.get("trace_slope_deg"),
            tuple(o.get("ramps", ()))))
    except (KeyError, TypeError, ValueError) as e:
        return f"unreadable {COMPARE_FILE}: {e}"
    png = out / COMPARE_PNG
    return StoredComparison(doc, doc.get("key") == key,
                            png.read_bytes() if png.is_file() else None)


__all__ = ["COMPARE_FILE", "COMPARE_PNG", "CompareOptions", "StoredComparison",
           "THESIS_ADAMS_RANGE_DEG", "compare", "comparison_key", "figure", "load", "write"]
