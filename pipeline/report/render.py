"""The design report (issue 6): ``generated/report.html`` (self-contained, images inline as
base64 PNG) and ``generated/report.md`` (the same numbers as text tables), rendered from
the jinja2 templates in ``pipeline/report/templates/`` (autoescaped).

Data sources (each section says "not available: <why>" when its input is missing):

- the build, fresh from ``bom/`` (:func:`pipeline.design.build.compute`, cached parts): BOM lines,
  segments, planar parameters (the generated/ files are compared with it: a stale
  generated/ is flagged);
- stability maps: ``generated/maps/maps.json`` (``pdw maps``) and the map cache; never
  computed here. A map whose cache key differs from the current design's is *stale*;
- the design gait at a few inclines (continuation, :func:`pipeline.stability.maps.classify_slopes`);
- stress: ``generated/stress.json`` (``pdw stress``), read as found;
- "what changed": the previous report's ``report_data.json`` (the flat numbers below), or
  the generated/ files as they were before this run.

Units: SI in the data; the tables show the unit of every quantity (masses in g in the BOM).
The only line that differs between two runs with the same inputs is the timestamp.
"""

from __future__ import annotations

import base64
import datetime as _dt
import hashlib
import json
import math
import platform
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import yaml

from pipeline.core.atomic import dumps_json, write_bytes, write_text

REPO_ROOT = Path(__file__).resolve().parents[2]
TEMPLATES = Path(__file__).with_name("templates")
HTML_FILE, MD_FILE, DATA_FILE = "report.html", "report.md", "report_data.json"
DATA_VERSION = 1
GAIT_CONFIRM_STEPS = 15  # confirming walk of each gait-sweep cell (pdw maps/check: 30)
SECTIONS = ("verdict", "changes", "bom", "segments", "stability", "threed", "stress", "parts",
            "provenance")
SECTION_TITLES = {"verdict": "1. Verdict", "changes": "2. What changed since the previous build",
                  "bom": "3. Bill of materials", "segments": "4. Segments and model parameters",
                  "stability": "5. Stability", "threed": "6. 3D check (MuJoCo) against the planar model",
                  "stress": "7. Stress", "parts": "8. Parts", "provenance": "9. Provenance"}
THESIS_TABLE_4_1_MPA = {  # FACTS section 4, Table 4-1 von Mises peaks [MPa]
    ("outer thigh", "upper"): 0.834, ("outer thigh", "shaft"): 1.692,
    ("outer thigh", "lower"): 0.975, ("outer shank", "upper"): 1.670,
    ("outer shank", "shaft"): 3.409, ("outer shank", "foot"): 11.742,
    ("inner shank", "foot"): 11.221, ("inner shank", "upper"): 1.494,
    ("inner thigh", "upper"): 0.885, ("inner thigh", "lower"): 0.933,
    ("outer leg", "knee shaft"): 24.177, ("inner leg", "knee shaft"): 10.515,
    ("hip", "shaft, inner leg flying"): 99.81, ("hip", "shaft, outer leg flying"): 178.073}


@dataclass(frozen=True)
class ReportOptions:
    """Inputs of one report. ``gait_step_deg``: incline spacing of the gait sweep [deg];
    ``walk_inclines_deg``: inclines of the gait plots (default: the ends and middle of the
    required interval); ``walk_steps``: steps of each plotted walk; ``gait`` False skips the
    gait section; ``thumbnails`` False skips part rendering (tests)."""

    bom_dir: Path = REPO_ROOT / "bom"
    out_dir: Path = REPO_ROOT / "generated"
    maps_dir: Path | None = None
    maps_cache_dir: Path | None = None
    gait: bool = True
    gait_step_deg: float = 1.0
    walk_inclines_deg: tuple[float, ...] | None = None
    walk_steps: int = 8
    thumbnails: bool = True
    command: str = "pdw report"
    timestamp: str | None = None


@dataclass
class Report:
    """The collected data (JSON-able), the figures (key → PNG bytes) and the rendered text."""

    data: dict
    figures: dict[str, bytes] = field(default_factory=dict)
    html: str = ""
    md: str = ""
    paths: tuple[Path, ...] = ()


def na(why: str) -> str:
    return f"not available: {why}"


# ============================================================================ helpers
def _read_json(path: Path) -> Any | None:
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None


def _read_yaml(path: Path) -> Any | None:
    try:
        return yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError):
        return None


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _fin(x) -> float | None:
    return None if x is None or not isinstance(x, (int, float)) or not math.isfinite(x) else float(x)


def fmt(x, digits: int = 4) -> str:
    """Number formatting shared by both templates."""
    if x is None:
        return "–"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        if not math.isfinite(x):
            return str(x)
        return f"{x:.{digits}g}"
    return str(x)


# ============================================================================ flat values
def flatten(params: Mapping | None, massprops: Mapping | None, stress: Mapping | None = None,
            margins: Sequence[Mapping] | None = None, checks: Sequence[Mapping] | None = None,
            ) -> dict[str, dict]:
    """The numbers "what changed" compares: ``{key: {"value", "unit", "group"}}``, from the
    params.yaml and massprops.json documents, the stress rows, margins and criteria."""
    out: dict[str, dict] = {}

    def put(group, key, value, unit=""):
        out[f"{group}: {key}"] = {"group": group, "value": value, "unit": unit}

    if params:
        for leg, entries in (params.get("legs") or {}).items():
            for name, e in entries.items():
                put("parameter", f"{leg}.{name}", e.get("value"), e.get("unit", ""))
        for name, e in (params.get("hip") or {}).items():
            put("parameter", name, e.get("value"), e.get("unit", ""))
        tm = params.get("total_mass") or {}
        if "value" in tm:
            put("mass", "robot total", tm["value"], "kg")
    if massprops:
        for name, p in (massprops.get("parts") or {}).items():
            m = ((p.get("unit") or {}).get("mass") or {}).get("value")
            put("mass", f"part {name} (one unit)", m, "kg")
            put("bom", f"part {name} quantity", p.get("quantity"), "")
        for name, s in (massprops.get("segments") or {}).items():
            m = (((s.get("total") or {}).get("mass")) or {}).get("value")
            put("mass", f"segment {name}", m, "kg")
    for r in stress_rows(stress)[0]:
        v = r.get("von_mises_mpa")
        if v is not None:
            put("stress", r["label"], v, "MPa")
        if r.get("safety_factor") is not None:
            put("stress", f"{r['label']} safety factor", r["safety_factor"], "")
    for m in margins or ():
        put("margin", m["parameter"], m["margin"], m["unit"])
    for c in checks or ():
        put("check", c["criterion"], f"{c['value']} ({_passed_word(c['passed'])})", "")
    return out


def _passed_word(p) -> str:
    return "info" if p is None else ("pass" if p else "FAIL")


def diff_values(old: Mapping[str, dict], new: Mapping[str, dict], rel_tol: float = 1e-9
                ) -> list[dict]:
    """Rows of the "what changed" table: every key whose value moved, appeared or vanished
    (keys of a group the old record lacks entirely are not listed as added)."""
    rows = []
    old_groups = {e.get("group") for e in old.values()}
    for key in sorted(set(old) | set(new)):
        o, n = old.get(key), new.get(key)
        if o is None and n.get("group") not in old_groups:
            continue   # the previous record did not cover this group at all
        ov = None if o is None else o.get("value")
        nv = None if n is None else n.get("value")
        if isinstance(ov, (int, float)) and isinstance(nv, (int, float)) \
                and not isinstance(ov, bool) and not isinstance(nv, bool):
            if math.isclose(ov, nv, rel_tol=rel_tol, abs_tol=1e-15):
                continue
            delta = nv - ov
            pct = None if ov == 0 else 100.0 * delta / abs(ov)
        else:
            if ov == nv:
                continue
            delta = pct = None
        e = n or o
        rows.append({"group": e["group"], "quantity": key.split(": ", 1)[1], "old": ov,
                     "new": nv, "delta": delta, "delta_pct": pct, "unit": e.get("unit", ""),
                     "status": "added" if o is None else ("removed" if n is None else "changed")})
    order = {"check": 0, "margin": 1, "parameter": 2, "stress": 3, "mass": 4, "bom": 5}
    rows.sort(key=lambda r: (order.get(r["group"], 9), r["quantity"]))
    return rows


# ============================================================================ BOM
_SOURCE_OF_PRINTED = {True: "measured", False: "modelled"}


def bom_section(massprops: Mapping, bom) -> dict:
    """Every BOM line (quantity on the robot, spares, unit and total mass, mass source), the
    shares of the placed mass by source, totals per segment and per planar leg."""
    lines = []
    for name, p in sorted(massprops["parts"].items()):
        unit_kg = p["unit"]["mass"]["value"]
        if p["kind"] == "printed":
            src = _SOURCE_OF_PRINTED[p["fdm"].get("weighed_mass_kg") is not None]
            desc = bom.printed[name].description if name in bom.printed else ""
            material = p.get("material", "")
        else:
            src = p["mass_source"]
            b = bom.bought.get(name)
            desc = b.description if b is not None else ""
            material = "" if b is None or b.material is None else b.material.name
        lines.append({"name": name, "kind": p["kind"], "description": desc,
                      "material": material, "quantity": p["quantity"],
                      "spare": p.get("spare", 0), "unit_g": 1e3 * unit_kg,
                      "total_g": 1e3 * unit_kg * p["quantity"], "source": src})
    source_of = {l["name"]: l["source"] for l in lines}
    seg_rows, by_source, seg_source = [], {}, {}
    for sname, s in massprops["segments"].items():
        m = s["total"]["mass"]["value"]
        seg_rows.append({"name": sname, "mass_g": 1e3 * m, "lines": len(s["contributions"])})
        ss = seg_source.setdefault(sname, {})
        for c in s["contributions"]:
            src = source_of.get(c["part"], "estimate")
            by_source[src] = by_source.get(src, 0.0) + c["mass_kg"]
            ss[src] = ss.get(src, 0.0) + c["mass_kg"]
    placed = sum(by_source.values())
    shares = [{"source": k, "mass_g": 1e3 * v, "pct": 100 * v / placed if placed else None}
              for k, v in sorted(by_source.items(), key=lambda kv: -kv[1])]
    seg_mass = {r["name"]: r["mass_g"] for r in seg_rows}
    legs = []
    for leg in ("outer", "inner"):
        parts = [f"{leg}_thigh", f"{leg}_shank"]
        if all(p in seg_mass for p in parts):
            legs.append({"leg": leg, "mass_g": sum(seg_mass[p] for p in parts),
                         "segments": " + ".join(parts)})
    bom_total = sum(l["total_g"] for l in lines)
    return {"lines": lines, "shares": shares, "segments": seg_rows, "legs": legs,
            "placed_g": 1e3 * placed, "bom_total_g": bom_total,
            "robot_g": 1e3 * massprops["robot"]["mass_kg"], "segment_sources": seg_source,
            "weighed_share_pct": next((s["pct"] for s in shares if s["source"] == "measured"), 0.0)}


# ============================================================================ parameters
def params_section(params: Mapping) -> dict:
    """Both planar legs next to the Table 3-2 nominal and range, deviations, leg mismatch."""
    legs = params["legs"]
    names = list(legs["outer"])
    rows = []
    for n in names:
        o, i = legs["outer"][n], legs["inner"][n]
        mm = o["value"] - i["value"]
        scale = o["nominal"] if o.get("nominal") else None
        rows.append({"name": n, "unit": o["unit"], "nominal": o["nominal"], "range": o["range"],
                     "outer": o["value"], "inner": i["value"],
                     "dev_outer": o["deviation"], "dev_inner": i["deviation"],
                     "dev_pct_outer": o["deviation_pct"], "dev_pct_inner": i["deviation_pct"],
                     "in_range_outer": o["in_range"], "in_range_inner": i["in_range"],
                     "mismatch": mm, "mismatch_pct": None if not scale else 100 * mm / scale})
    hip = [{"name": n, **e} for n, e in params.get("hip", {}).items()]
    out_of_range = [f"{leg}.{r['name']}" for r in rows for leg in ("outer", "inner")
                    if r[f"in_range_{leg}"] is False]
    return {"rows": rows, "hip": hip, "total_mass": params.get("total_mass", {}),
            "convention": params.get("convention", {}), "out_of_range": out_of_range}


# ============================================================================ maps
def maps_section(walker, targets, maps_dir: Path, cache_dir: Path | None) -> dict:
    """Cached maps with their freshness (never computed here), margins from them."""
    from pipeline.stability.envelope import StoredMaps, margin_from_map
    from pipeline.stability.maps import (KneedSpec, MapCache, MapOptions, MapResult, map_key,
                               requests_from_targets)

    doc = _read_json(maps_dir / "maps.json")
    opts = MapOptions()
    spec = KneedSpec(walker)
    try:
        reqs = requests_from_targets(spec, targets, opts)
    except ValueError as e:
        return {"status": na(str(e)), "items": [], "margins": []}
    cache = MapCache(cache_dir)
    committed = StoredMaps(maps_dir / "maps.json")
    interval = tuple(sorted(targets.walk_incline_rad))
    items, margins = [], []
    stored = (doc or {}).get("maps", {}) if isinstance(doc, Mapping) else {}
    for req in reqs:
        name = req.axis.name
        key = map_key(spec, req, opts)
        hit, fresh, where = cache.get(key), True, "map cache"
        if hit is None:
            hit, where = committed.get(key), "generated/maps/maps.json"
        if hit is None and name in stored:
            hit, fresh, where = stored[name], False, "generated/maps/maps.json (stale)"
        if hit is None:
            items.append({"name": name, "fresh": None, "source": na("no cached map (run `pdw maps`)"),
                          "figure": None})
            continue
        try:
            res = MapResult.from_dict(hit, opts)
        except (KeyError, ValueError, TypeError, IndexError) as e:
            items.append({"name": name, "fresh": None, "source": na(f"unreadable map: {e}"),
                          "figure": None})
            continue
        m = margin_from_map(res, interval, targets.parameters[name].margin).to_dict()
        m["stale"] = not fresh
        margins.append(m)
        mask = res.walk_mask()
        items.append({"name": name, "fresh": fresh, "source": where, "figure": f"map_{name}",
                      "result": res, "cells_walk": int(mask.sum()), "cells": int(mask.size)})
    n_fresh = sum(1 for i in items if i["fresh"])
    n_stale = sum(1 for i in items if i["fresh"] is False)
    n_missing = sum(1 for i in items if i["fresh"] is None)
    status = (f"{n_fresh} fresh, {n_stale} stale (computed for another design: run `pdw maps`),"
              f" {n_missing} missing of {len(items)} maps")
    return {"status": status, "items": items, "margins": margins, "n_fresh": n_fresh,
            "n_stale": n_stale, "n_missing": n_missing}


def design_range_from_maps(items: Sequence[Mapping], required_deg: Sequence[float]):
    """(gentlest, steepest) walking incline [deg] of the design column of a fresh map: the
    contiguous walking run containing the middle of the required interval; or None."""
    import numpy as np

    for it in items:
        if it.get("fresh") and it.get("result") is not None:
            r = it["result"]
            col = r.walk_mask()[r.axis.design_index]
            deg = np.degrees(np.asarray(r.slopes))
            return _run_around(list(deg), list(col), float(np.mean(required_deg))), it["name"]
    return None, None


def _run_around(deg: Sequence[float], ok: Sequence[bool], centre: float):
    """The contiguous run of ``ok`` (by sorted incline) nearest ``centre`` [deg]."""
    order = sorted(range(len(deg)), key=lambda i: deg[i])
    d = [deg[i] for i in order]
    k = [bool(ok[i]) for i in order]
    runs, start = [], None
    for j, v in enumerate(k + [False]):
        if v and start is None:
            start = j
        if not v and start is not None:
            runs.append((start, j - 1))
            start = None
    if not runs:
        return None
    best = min(runs, key=lambda r: 0 if d[r[0]] <= centre <= d[r[1]]
               else min(abs(d[r[0]] - centre), abs(d[r[1]] - centre)))
    return (d[best[1]], d[best[0]])   # (gentlest = largest, steepest = most negative)


# ============================================================================ gait
def gait_section(walker, targets, step_deg: float, walk_inclines_deg, walk_steps: int):
    """The design's gait on the map incline axis thinned to ``step_deg`` and recorded walks
    at a few inclines. Returns (section dict, {figure key: PNG})."""
    import numpy as np

    from pipeline.stability.maps import (KneedSpec, MapOptions, SeedJob, classify_slopes, incline_slopes,
                               run_seed, seed_order)
    from pipeline.report.plots import gait_vs_incline_figure, walk_figure
    from pipeline.dynamics.gait import walks

    req = sorted(targets.walk_incline_deg)
    allv = incline_slopes(targets)
    deg_all = np.degrees(allv)
    def on_grid(d, h):
        return abs(d / h - round(d / h)) < 1e-6

    keep = [s for s, d in zip(allv, deg_all)    # ``step_deg`` apart; 0.5 deg inside req
            if on_grid(d, step_deg) or any(abs(d - r) < 1e-6 for r in req)
            or (req[0] - 1e-9 <= d <= req[1] + 1e-9 and on_grid(d, min(step_deg, 0.5)))]
    slopes = tuple(sorted(keep))
    spec = KneedSpec(walker)
    model = spec.model()
    req_rad = tuple(s for s in slopes if req[0] - 1e-9 <= math.degrees(s) <= req[1] + 1e-9)
    opts = MapOptions(confirm_steps=GAIT_CONFIRM_STEPS)
    seed = run_seed(SeedJob(spec, slopes, seed_order(slopes, req_rad or slopes),
                            opts.seed_tries))
    if seed is None:
        return {"status": na("no period-one gait of the design found near the required "
                             "inclines"), "rows": [], "walks": []}, {}
    seeds = [(int(np.argmin(np.abs(np.asarray(slopes) - seed[0]))), seed[1])]
    gaits, cells = classify_slopes(model, slopes, seeds, spec.guess, opts)
    rows = []
    for s, g, c in zip(slopes, gaits, cells):
        rows.append({"incline_deg": math.degrees(s),
                     "label": None if c is None else c.label.value,
                     "walks": bool(c is not None and c.walks),
                     "step_length_m": None if g is None else _fin(g.step_length),
                     "speed_m_s": None if g is None else _fin(g.speed),
                     "step_period_s": None if g is None else _fin(g.step_period),
                     "max_abs_eigenvalue": None if g is None else _fin(g.max_abs_eigenvalue)})
    figs = {"gait_vs_incline": gait_vs_incline_figure(rows, req)}
    if walk_inclines_deg is None:   # gentlest, middle and steepest walking incline
        ok_deg = sorted((r["incline_deg"] for r in rows if r["walks"]), reverse=True)
        walk_inclines_deg = tuple(dict.fromkeys(
            ok_deg[i] for i in (0, len(ok_deg) // 2, len(ok_deg) - 1))) if ok_deg \
            else (req[1], 0.5 * (req[0] + req[1]), req[0])
    plotted = []
    for k, want in enumerate(walk_inclines_deg):
        j = int(np.argmin([abs(math.degrees(s) - want) for s in slopes]))
        g = gaits[j]
        entry = {"incline_deg": math.degrees(slopes[j]), "figure": None}
        if g is None or g.state is None:
            entry["status"] = na("no period-one gait at this incline")
        else:
            w = walks(model, g.state, slopes[j], walk_steps, record=True)
            entry["status"] = (f"{w.n_steps} steps from the fixed point, "
                               f"{'survived' if w.survived else w.outcome.value}")
            if w.trajectories:
                key = f"walk_{k}"
                figs[key] = walk_figure(model, w, f"design at {math.degrees(slopes[j]):.2f} deg: "
                                        f"{w.n_steps} steps from the period-one fixed point")
                entry["figure"] = key
        plotted.append(entry)
    ok = [r["walks"] for r in rows]
    rng = _run_around([r["incline_deg"] for r in rows], ok, 0.5 * (req[0] + req[1]))
    req_rows = [r for r in rows if req[0] - 1e-9 <= r["incline_deg"] <= req[1] + 1e-9]
    lams = [r["max_abs_eigenvalue"] for r in req_rows if r["max_abs_eigenvalue"] is not None]
    return {"status": f"{sum(ok)}/{len(rows)} inclines walk (spacing {step_deg:g} deg, "
                      f"{min(step_deg, 0.5):g} deg on the required inclines; "
                      f"each gait confirmed by a {GAIT_CONFIRM_STEPS}-step walk)",
            "rows": rows, "walks": plotted, "range_deg": rng,
            "required_walk": all(r["walks"] for r in req_rows) and bool(req_rows),
            "required_bad": [f"{r['incline_deg']:.3g} deg: {r['label']}" for r in req_rows
                             if not r["walks"]],
            "required_max_lambda": max(lams) if lams else None,
            "required_count": (sum(r["walks"] for r in req_rows), len(req_rows))}, figs


# ============================================================================ 3D check
def threed_section(out_dir: Path, walker, bom_sha256: str) -> dict:
    """``generated/compare3d.json`` (``pdw compare3d``; never computed here) with its
    freshness: the stored key against the current design's."""
    from pipeline.sim3d.compare3d import (COMPARE_FILE, COMPARE_PNG, THESIS_ADAMS_RANGE_DEG,
                                    CompareOptions, comparison_key)

    doc = _read_json(out_dir / COMPARE_FILE)
    base = {"available": False, "rows": [], "ramps": [],
            "thesis_range_deg": list(THESIS_ADAMS_RANGE_DEG)}
    if not isinstance(doc, Mapping) or "rows" not in doc:
        return {**base, "status": na(f"no {COMPARE_FILE} (run `pdw compare3d`)")}
    try:
        o = doc["options"]
        key = comparison_key(walker, bom_sha256, CompareOptions(
            tuple(o["slopes_deg"]), int(o["steps"]), o.get("trace_slope_deg"),
            tuple(o.get("ramps", ()))))
    except (KeyError, TypeError, ValueError) as e:
        return {**base, "status": na(f"unreadable {COMPARE_FILE}: {e}")}
    fresh = doc.get("key") == key
    rows = []
    for r in doc["rows"]:
        b, u, m = r["planar_bilateral"], r["planar_unilateral"], r["mujoco"]
        rows.append({"slope_deg": r["slope_deg"],
                     "bilateral": "walks" if b["walks"] else b["outcome"],
                     "bilateral_lambda": b.get("max_abs_eigenvalue"),
                     "bilateral_legs_m": _leg_lengths(b),
                     "unilateral": "walks" if u["walks"] else u["outcome"],
                     "unilateral_lambda": u.get("max_abs_eigenvalue"),
                     "unilateral_legs_m": _leg_lengths(u),
                     "mujoco": m["outcome"], "mujoco_steps": m["steps"],
                     "mujoco_detail": m.get("detail", ""), "mujoco_legs_m": _leg_lengths(m)})
    ramps = [{"ramp": d.get("ramp"), "name": d.get("name"), "outcome": d.get("outcome"),
              "walked_deg": d.get("walked_deg"), "fell_at_deg": d.get("fell_at_deg"),
              "settle_steps_max": d.get("settle_steps_max"), "steps": d.get("steps"),
              "detail": d.get("detail", "")} for d in doc.get("ramps", [])]
    png = out_dir / COMPARE_PNG
    state = "fresh" if fresh else "stale (computed for another design or code: run `pdw compare3d`)"
    return {**base, "available": True, "fresh": fresh, "rows": rows, "ramps": ramps,
            "steps": doc["options"]["steps"],
            "status": f"{COMPARE_FILE}: {state}; {len(rows)} inclines, the 3D model walked up "
                      f"to {doc['options']['steps']} steps on each",
            "planar_bilateral_range_deg": doc.get("planar_bilateral_range_deg"),
            "planar_unilateral_range_deg": doc.get("planar_unilateral_range_deg"),
            "mujoco_range_deg": doc.get("mujoco_range_deg"),
            "trace_slope_deg": doc.get("trace_slope_deg"),
            "png": png if png.is_file() else None}


def _leg_lengths(x: Mapping) -> list:
    """[outer-stance, inner-stance] mean step length [m] (None where missing)."""
    lg = x.get("legs") or {}
    return [(lg.get(k) or {}).get("step_length_m") for k in ("outer", "inner")]


# ============================================================================ stress
_TEXT_KEYS = ("label", "part", "name", "component", "segment", "method", "case", "material")
_LABEL_KEYS = ("label", "part", "name", "component", "segment", "method")


def stress_rows(doc) -> tuple[list[dict], list[str]]:
    """Rows of ``stress.json`` whatever its exact layout (a list of dicts under ``rows``,
    ``parts``, ``results``, ``checks`` or ``cases``, or a dict of dicts), each with
    ``label``, ``von_mises_mpa``, ``thesis_mpa``, ``safety_factor``, ``passed`` when present,
    plus the original scalar fields; and the image paths the document names."""
    if not isinstance(doc, Mapping):
        return [], []
    raw = None
    for k in ("rows", "parts", "results", "checks", "cases", "table"):
        if k in doc:
            raw = doc[k]
            break
    if isinstance(raw, Mapping):
        raw = [{"name": k, **v} if isinstance(v, Mapping) else {"name": k, "value": v}
               for k, v in raw.items()]
    rows, images = [], []
    for r in raw or []:
        if not isinstance(r, Mapping):
            continue
        flat = {}
        for k, v in r.items():
            if isinstance(v, Mapping):
                for k2, v2 in v.items():
                    if isinstance(v2, (int, float, str, bool)) or v2 is None:
                        flat[f"{k}.{k2}"] = v2
            elif isinstance(v, (int, float, str, bool)) or v is None:
                flat[k] = v
        label = " / ".join(str(flat[k]) for k in _LABEL_KEYS if isinstance(flat.get(k), str)) \
            or str(flat.get("case", ""))
        out = {"label": label or "row", "fields": flat}
        for k, v in flat.items():
            kl = k.lower()
            if isinstance(v, str) and kl.endswith((".png", "png", "image", "picture", "figure")):
                images.append(v)
            if isinstance(v, bool) and ("pass" in kl or kl == "ok"):
                out["passed"] = v
            if not isinstance(v, (int, float)) or isinstance(v, bool):
                continue
            if "thesis" in kl and "von_mises_mpa" not in out.get("_thesis_key", ""):
                out["thesis_mpa"] = v / 1e6 if kl.endswith("_pa") else v
            elif ("von_mises" in kl or "vm" in kl.split("_")) and "thesis" not in kl:
                if "von_mises_mpa" not in out or "max" in kl or "peak" in kl or "robust" in kl:
                    out["von_mises_mpa"] = v / 1e6 if kl.endswith("_pa") else v
            elif "safety" in kl or kl in ("sf", "factor_of_safety"):
                out["safety_factor"] = v
        if "von_mises_mpa" not in out and isinstance(flat.get("value"), (int, float)) \
                and str(flat.get("unit", "")).lower() == "mpa":
            out["von_mises_mpa"] = flat["value"]     # pipeline/strength/stress.py layout
        rows.append(out)
    for k in ("images", "figures", "pictures"):
        for v in (doc.get(k) or []) if isinstance(doc.get(k), list) else (doc.get(k) or {}).values() \
                if isinstance(doc.get(k), Mapping) else []:
            if isinstance(v, str):
                images.append(v)
    return rows, images


def stress_section(out_dir: Path, bom_dir: Path) -> dict:
    path = out_dir / "stress.json"
    doc = _read_json(path)
    if doc is None:
        return {"available": False,
                "status": na(f"{path.name} missing or unreadable (run `pdw stress`)"),
                "rows": [], "images": [], "passed": None}
    rows, images = stress_rows(doc)
    passed = doc.get("passed") if isinstance(doc.get("passed"), bool) else None
    if passed is None and rows and all("passed" in r for r in rows):
        passed = all(r["passed"] for r in rows)
    if passed is None and rows and all(r.get("safety_factor") is not None for r in rows):
        req = doc.get("required_safety_factor") or doc.get("safety_factor_required")
        if isinstance(req, (int, float)):
            passed = all(r["safety_factor"] >= req for r in rows)
    ranked = sorted((r for r in rows if r.get("von_mises_mpa") is not None),
                    key=lambda r: -r["von_mises_mpa"])
    cols = []
    for r in rows:
        for k in r["fields"]:
            if k not in cols and k not in _TEXT_KEYS:
                cols.append(k)
    failed = [r for r in rows if r.get("passed") is False]
    if (out_dir / "stress").is_dir():          # pipeline/strength/stress.py: stress/<part>.png
        images += sorted(f"stress/{p.name}" for p in (out_dir / "stress").glob("*.png"))
    imgs = []
    for rel in dict.fromkeys(images):
        p = (out_dir / rel) if not Path(rel).is_absolute() else Path(rel)
        imgs.append({"path": rel, "exists": p.is_file(), "file": p})
    top_labels = {r["label"] for r in ranked[:3]}
    imgs.sort(key=lambda im: (not any(l and l.split(" / ")[0] in im["path"] for l in top_labels),
                              im["path"]))
    return {"available": True, "status": f"{len(rows)} rows from {path.name}", "rows": rows,
            "ranked": ranked, "images": imgs[:6], "passed": passed, "failed": failed,
            "columns": cols[:10], "doc_keys": sorted(k for k in doc if not isinstance(doc[k], (list, dict)))[:20],
            "doc_scalars": {k: doc[k] for k in sorted(doc) if isinstance(doc[k], (int, float, str, bool))}}


# ============================================================================ parts
def parts_section(massprops: Mapping, bom, out_dir: Path, built, thumbnails: bool):
    from pipeline.report.plots import part_thumbnail

    rows, figs = [], {}
    for name, p in sorted(massprops["parts"].items()):
        if p["kind"] != "printed":
            continue
        f = p["fdm"]
        pp = bom.printed.get(name)
        ps = pp.print if pp is not None else None
        row = {"name": name, "material": p.get("material"), "quantity": p["quantity"],
               "modelled_g": 1e3 * f["predicted_mass_kg"],
               "solid_g": 1e3 * f["solid_mass_kg"],
               "weighed_g": None if f["weighed_mass_kg"] is None else 1e3 * f["weighed_mass_kg"],
               "correction": f["correction"] if f["weighed_mass_kg"] is not None else None,
               "used_g": 1e3 * p["unit"]["mass"]["value"], "layers": f.get("layers"),
               "print": None if ps is None else {
                   "profile": ps.name, "layer_mm": 1e3 * ps.layer_height_m,
                   "line_width_mm": 1e3 * ps.line_width_m, "perimeters": ps.perimeters,
                   "top": ps.top_layers, "bottom": ps.bottom_layers,
                   "infill_pct": 100 * ps.infill_fraction},
               "figure": None}
        stl = built[name].stl if built is not None and name in built else None
        if stl is None:
            sp = out_dir / p.get("stl", f"stl/{name}.stl")
            stl = sp.read_bytes() if sp.is_file() else None
        if thumbnails and stl is not None:
            figs[f"part_{name}"] = part_thumbnail(stl, name)
            row["figure"] = f"part_{name}"
        elif stl is None:
            row["status"] = na("no STL")
        rows.append(row)
    return rows, figs


# ============================================================================ provenance
def _versions() -> dict[str, str]:
    from importlib import metadata

    out = {"python": platform.python_version()}
    for pkg in ("numpy", "scipy", "matplotlib", "jinja2", "pyyaml", "trimesh", "manifold3d",
                "numba", "sympy", "scikit-fem", "tetgen", "pdw"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            pass
    return out


def _git_commit() -> str:
    try:
        r = subprocess.run(["git", "-C", str(REPO_ROOT), "rev-parse", "HEAD"],
                           capture_output=True, text=True, timeout=10)
        head = r.stdout.strip() or "unknown"
        d = subprocess.run(["git", "-C", str(REPO_ROOT), "status", "--porcelain", "--",
                            "pipeline", "parts", "bom"], capture_output=True, text=True,
                           timeout=10)
        return head + (" (+ uncommitted changes)" if d.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def provenance(opts: ReportOptions, bom, files: Mapping[str, bytes], out_dir: Path,
               maps_dir: Path) -> dict:
    inputs = [{"path": p.name, "sha256": _sha(p.read_bytes())} for p in bom.source_files]
    inputs.append({"path": "BOM (combined)", "sha256": bom.hash})
    for rel in ("params.yaml", "massprops.json"):
        if rel in files:
            inputs.append({"path": f"{out_dir.name}/{rel} (fresh build)", "sha256": _sha(files[rel])})
    for p in (out_dir / "stress.json", maps_dir / "maps.json"):
        if p.is_file():
            inputs.append({"path": f"{p.parent.name}/{p.name}", "sha256": _sha(p.read_bytes())})
    src = hashlib.sha256()
    for p in sorted((REPO_ROOT / "pipeline").rglob("*.py")):
        src.update(p.relative_to(REPO_ROOT).as_posix().encode())
        src.update(p.read_bytes())
    return {"inputs": inputs, "pipeline_sha256": src.hexdigest(), "versions": _versions(),
            "command": opts.command, "git": _git_commit(), "platform": platform.platform()}


# ============================================================================ collect
def _previous_values(out_dir: Path) -> tuple[dict | None, str]:
    snap = _read_json(out_dir / DATA_FILE)
    if isinstance(snap, Mapping) and snap.get("version") == DATA_VERSION \
            and isinstance(snap.get("values"), Mapping):
        return dict(snap["values"]), f"the previous report ({out_dir.name}/{DATA_FILE})"
    params = _read_yaml(out_dir / "params.yaml")
    mp = _read_json(out_dir / "massprops.json")
    stress = _read_json(out_dir / "stress.json")
    if params is None and mp is None:
        return None, ""
    return flatten(params, mp, stress), f"the {out_dir.name}/ files found before this report"


def collect(opts: ReportOptions, previous: tuple[dict | None, str] | None = None) -> Report:
    """Gather every section's data and figures (see the module docstring)."""
    from pipeline.design.build import MASSPROPS_FILE, PARAMS_FILE, compute
    from pipeline.core.store import default_root
    from pipeline.report.plots import (leg_alignment_figure, margins_figure, mass_share_figure,
                                      segment_figure)

    out_dir = Path(opts.out_dir)
    maps_dir = Path(opts.maps_dir) if opts.maps_dir else out_dir / "maps"
    prev_values, prev_source = previous if previous is not None else _previous_values(out_dir)
    r = compute(Path(opts.bom_dir), progress=False)
    bom, walker, targets = r.bom, r.derivation.walker, r.bom.targets
    params = yaml.safe_load(r.files[PARAMS_FILE].decode())
    mprops = json.loads(r.files[MASSPROPS_FILE].decode())
    figs: dict[str, bytes] = {}
    stale_generated = [rel for rel in (PARAMS_FILE, MASSPROPS_FILE)
                       if not (out_dir / rel).is_file() or (out_dir / rel).read_bytes() != r.files[rel]]
    data: dict[str, Any] = {"title": "pdw design report", "sections": SECTION_TITLES,
                            "timestamp": opts.timestamp or _dt.datetime.now(_dt.timezone.utc)
                            .strftime("%Y-%m-%d %H:%M:%S UTC"),
                            "stale_generated": stale_generated}
    # 3, 4: BOM, parameters, segments
    data["bom"] = bom_section(mprops, bom)
    figs["mass_share"] = mass_share_figure(
        {k: {s: v for s, v in d.items()} for k, d in data["bom"]["segment_sources"].items()})
    data["params"] = params_section(params)
    segs = []
    for name, s in mprops["segments"].items():
        key = f"segment_{name}"
        figs[key] = segment_figure(name, s["length_m"], s["contributions"],
                                   s["total"]["com"]["value"])
        I = s["total"]["inertia_about_com"]["value"]
        segs.append({"name": name, "mass_g": 1e3 * s["total"]["mass"]["value"],
                     "length_mm": None if s["length_m"] is None else 1e3 * s["length_m"],
                     "com_mm": [1e3 * c for c in s["total"]["com"]["value"]],
                     "izz": I[2][2], "figure": key})
    data["segments"] = segs
    from pipeline.stability.envelope import locked_leg_alignment
    legs = {leg: walker.leg(leg) for leg in ("outer", "inner")}
    data["alignment"] = [{"leg": leg, "offset_mm": 1e3 * locked_leg_alignment(l).offset_m,
                          "along_mm": 1e3 * locked_leg_alignment(l).along_m}
                         for leg, l in legs.items()]
    figs["alignment"] = leg_alignment_figure(legs)
    # 5: stability
    cache_dir = opts.maps_cache_dir if opts.maps_cache_dir is not None else default_root()
    maps = maps_section(walker, targets, maps_dir, cache_dir)
    from pipeline.stability.plots import map_figure_bytes
    for it in maps["items"]:
        if it.get("result") is not None:
            png = maps_dir / f"{it['name']}.png"
            figs[it["figure"]] = (png.read_bytes() if it["fresh"] and png.is_file()
                                  else map_figure_bytes(it["result"], targets.walk_incline_deg))
    if maps["margins"]:
        figs["margins"] = margins_figure(maps["margins"])
    if opts.gait:
        try:
            gait, gfigs = gait_section(walker, targets, opts.gait_step_deg,
                                       opts.walk_inclines_deg, opts.walk_steps)
        except (ImportError, ArithmeticError, ValueError) as e:
            gait, gfigs = {"status": na(f"gait computation failed: {e}"), "rows": [],
                           "walks": []}, {}
        figs.update(gfigs)
    else:
        gait = {"status": na("gait section disabled (--no-gait)"), "rows": [], "walks": []}
    data["maps"] = {k: v for k, v in maps.items() if k != "items"}
    mr, mname = design_range_from_maps(maps["items"], targets.walk_incline_deg)
    data["maps"]["design_range_deg"] = None if mr is None else list(mr)
    data["maps"]["design_range_map"] = mname
    data["maps"]["entries"] = [{k: v for k, v in it.items() if k != "result"} for it in maps["items"]]
    data["gait"] = gait
    # 6: 3D check
    threed = threed_section(out_dir, walker, mprops["bom_sha256"])
    png = threed.pop("png", None)
    if png is not None:
        figs["threed"] = png.read_bytes()
        threed["figure"] = "threed"
    else:
        threed["figure"] = None
    data["threed"] = threed
    # 7: stress
    st = stress_section(out_dir, Path(opts.bom_dir))
    for k, im in enumerate(st.get("images", [])):
        if im["exists"] and str(im["file"]).lower().endswith(".png"):
            figs[f"stress_{k}"] = im["file"].read_bytes()
            im["figure"] = f"stress_{k}"
        im.pop("file", None)
    st["thesis"] = [{"part": p, "component": c, "mpa": v} for (p, c), v in THESIS_TABLE_4_1_MPA.items()]
    data["stress"] = st
    # 8: parts
    parts, pfigs = parts_section(mprops, bom, out_dir, r.parts, opts.thumbnails)
    figs.update(pfigs)
    data["parts"] = parts
    # 1: verdict
    data["verdict"] = verdict(data, targets)
    # 2: what changed
    checks = data["verdict"]["criteria"]
    values = flatten(params, mprops, None, maps["margins"], checks)
    for row in st.get("rows", []):
        if row.get("von_mises_mpa") is not None:
            values[f"stress: {row['label']}"] = {"group": "stress", "value": row["von_mises_mpa"],
                                                 "unit": "MPa"}
        if row.get("safety_factor") is not None:
            values[f"stress: {row['label']} safety factor"] = {
                "group": "stress", "value": row["safety_factor"], "unit": ""}
    if prev_values is None:
        data["changes"] = {"available": False, "status": na("no previous build or report in "
                                                            f"{out_dir}"), "rows": []}
    else:
        rows = diff_values(prev_values, values)
        data["changes"] = {"available": True, "source": prev_source, "rows": rows,
                           "status": f"{len(rows)} value(s) changed since {prev_source}"}
    data["values"] = values
    # 9: provenance
    data["provenance"] = provenance(opts, bom, r.files, out_dir, maps_dir)
    return Report(data, figs)


def verdict(data: Mapping, targets) -> dict:
    """Criteria rows (criterion, value, limit, passed: True/False/None, detail) and the two
    headline answers: inside the walking envelope, stress pass."""
    crit = []
    g = data["gait"]
    lo, hi = sorted(targets.walk_incline_deg)
    if g.get("rows"):
        n_ok, n = g["required_count"]
        crit.append({"criterion": "walks on the required inclines", "value": f"{n_ok}/{n} inclines",
                     "limit": f"all of [{hi:g}, {lo:g}] deg", "passed": g["required_walk"],
                     "detail": "; ".join(g["required_bad"])})
        lam = g.get("required_max_lambda")
        if lam is not None:
            crit.append({"criterion": "max |lambda| on the required inclines",
                         "value": f"{lam:.4g}", "limit": "< 1",
                         "passed": bool(lam < 1.0 and g["required_walk"]),
                         "detail": "" if g["required_walk"] else
                         "counts as failed: the design does not walk on every required incline"})
    else:
        crit.append({"criterion": "walks on the required inclines", "value": g["status"],
                     "limit": f"all of [{hi:g}, {lo:g}] deg", "passed": None, "detail": ""})
    maps = data["maps"]
    for m in sorted(maps["margins"], key=lambda m: m["parameter"]):
        lb = "" if (m["below_found"] and m["above_found"]) or m["margin"] == 0 else ">= "
        crit.append({"criterion": f"margin {m['parameter']}" + (" (stale map)" if m["stale"] else ""),
                     "value": f"{lb}{m['margin']:.4g} {m['unit']} ({100 * m['share_of_range']:.3g}% of range)",
                     "limit": f">= {m['limit']:.4g} {m['unit']} ({100 * (m['limit_share'] or 0):.3g}%)",
                     "passed": m["passed"], "detail": m["reason"]})
    if maps.get("n_missing") or not maps["margins"]:
        crit.append({"criterion": "margins of the maps without a cached map",
                     "value": na(f"{maps.get('n_missing', 0)} map(s) not cached (run `pdw maps`)"),
                     "limit": "-", "passed": None, "detail": ""})
    st = data["stress"]
    if st["available"]:
        worst = st["ranked"][0] if st.get("ranked") else None
        crit.append({"criterion": "stress (fall load)",
                     "value": "-" if worst is None else f"{worst['von_mises_mpa']:.4g} MPa peak ({worst['label']})",
                     "limit": f"safety factor >= {targets.stress_safety_factor:g}",
                     "passed": st["passed"],
                     "detail": "; ".join(f"{r['label']}: SF {fmt(r.get('safety_factor'))}"
                                         for r in st.get("failed", []))})
    else:
        crit.append({"criterion": "stress (fall load)", "value": st["status"], "limit": "-",
                     "passed": None, "detail": ""})
    td = data.get("threed") or {}
    if td.get("available"):
        rng3 = td.get("mujoco_range_deg")
        crit.append({"criterion": "3D (MuJoCo) walks (info)" + ("" if td["fresh"] else " (stale)"),
                     "value": ("nowhere" if rng3 is None else f"{rng3[0]:g} … {rng3[1]:g} deg")
                     + f" ({td['steps']} steps)",
                     "limit": f"thesis Adams {td['thesis_range_deg'][0]:g} … {td['thesis_range_deg'][1]:g} deg",
                     "passed": None, "detail": "see section 6"})
    p = data["params"]
    crit.append({"criterion": "parameters inside the Table 3-2 ranges (info)",
                 "value": f"{len(p['out_of_range'])} outside", "limit": "0", "passed": None,
                 "detail": ", ".join(p["out_of_range"])})
    tm = p["total_mass"]
    if tm:
        crit.append({"criterion": "robot mass (info)", "value": f"{tm['value']:.4g} kg",
                     "limit": f"target {tm.get('target', float('nan')):.4g} kg", "passed": None,
                     "detail": ""})
    for a in data["alignment"]:
        crit.append({"criterion": f"efficiency: {a['leg']} locked-leg CoM off the hip-foot line (info)",
                     "value": f"{a['offset_mm']:+.2f} mm", "limit": "0 (thesis future work)",
                     "passed": None, "detail": ""})
    env_rows = [c for c in crit if c["criterion"].startswith(("walks", "max |lambda|", "margin"))]
    if any(c["passed"] is False for c in env_rows):
        env = "FAIL"
    elif any(c["passed"] is None for c in env_rows) or any(m["stale"] for m in maps["margins"]):
        env = "UNKNOWN"
    else:
        env = "PASS"
    stress = "UNKNOWN" if st["passed"] is None else ("PASS" if st["passed"] else "FAIL")
    rng = g.get("range_deg")
    return {"envelope": env, "stress": stress, "criteria": crit,
            "failed": [c for c in crit if c["passed"] is False],
            "range_maps_deg": maps.get("design_range_deg"),
            "range_maps_source": maps.get("design_range_map"),
            "range_deg": rng, "range_source": "design gait sweep, see section 5" if rng else None, "target_deg": [hi, lo]}


# ============================================================================ render
def _env():
    import jinja2

    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATES)),
                             autoescape=jinja2.select_autoescape(["html", "j2"]),
                             undefined=jinja2.StrictUndefined, trim_blocks=True,
                             lstrip_blocks=True, keep_trailing_newline=True)
    env.filters["f"] = fmt
    env.filters["word"] = _passed_word
    return env


def render(report: Report) -> Report:
    """Fill ``report.html`` and ``report.md`` from the data and figures."""
    import jinja2

    env = _env()
    uris = {k: "data:image/png;base64," + base64.b64encode(v).decode("ascii")
            for k, v in report.figures.items()}
    ctx = dict(d=report.data, img=uris, sections=SECTION_TITLES)
    report.html = env.get_template("report.html.j2").render(**ctx)
    md_env = _env()
    md_env.autoescape = False
    md_env.filters["cell"] = lambda s: str(s).replace("|", "\\|").replace("\n", " ")
    report.md = md_env.get_template("report.md.j2").render(**ctx)
    del jinja2
    return report


def snapshot(report: Report) -> str:
    """``report_data.json``: the flat values the next report compares with."""
    return dumps_json({"version": DATA_VERSION,
                       "note": "numbers of the last `pdw report` (the next one diffs against "
                               "them); generated, do not edit", "values": report.data["values"]})


def write_report(opts: ReportOptions, previous=None) -> Report:
    """Collect, render and write report.html, report.md and report_data.json in out_dir."""
    rep = render(collect(opts, previous))
    out = Path(opts.out_dir)
    rep.paths = (out / HTML_FILE, out / MD_FILE, out / DATA_FILE)
    for path, text in zip(rep.paths, (rep.html, rep.md, snapshot(rep))):
        write_text(path, text)
    return rep


__all__ = ["Report", "ReportOptions", "collect", "diff_values", "flatten", "fmt", "render",
           "stress_rows", "write_report", "DATA_FILE", "HTML_FILE", "MD_FILE", "SECTIONS"]
