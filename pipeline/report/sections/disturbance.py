"""Section 7, disturbance robustness: ``robustness/disturbance.json`` as ``pdw disturb
--design`` stored it (per required incline: max |λ|, the gait sensitivity norm, the largest
step down, step up and push survived; the rough-floor curve; the basin slice) with its
figures and its freshness (never computed here).

Hobbelen and Wisse (2007) showed that max |λ| of the stride map predicts disturbance
rejection poorly; the section says whether, on these inclines, the two measures rank the
inclines alike."""

from __future__ import annotations

import math
from typing import Mapping

from pipeline.core.numbers import round_sig
from pipeline.report.fmt import na
from pipeline.report.inputs import NotAvailable, StoredDisturbance
from pipeline.stability.disturbance import BASIN_PNG, DISTURB_FILE, LIMITS_PNG, ROUGH_PNG

FIGURES = {LIMITS_PNG: "disturb_limits", ROUGH_PNG: "disturb_rough", BASIN_PNG: "disturb_basin"}
CAPTIONS = {
    LIMITS_PNG: "max |λ|, the gait sensitivity norm and the largest step down and push "
                "survived on each required incline.",
    ROUGH_PNG: "Rough floor: mean steps before a fall against the floor roughness σ.",
    BASIN_PNG: "Basin of attraction: a slice through the fixed point, each start coloured "
               "by its outcome.",
}


def _num(x) -> float | None:
    return float(x) if isinstance(x, (int, float)) and not isinstance(x, bool) \
        and math.isfinite(x) else None


def _scaled(x, scale: float) -> float | None:
    v = _num(x)
    return None if v is None else round_sig(v * scale, 9)   # the document's 9 digits


def units_of(doc: Mapping) -> dict:
    """The table's units: steps in mm (when the document's are m), pushes as stored."""
    u = doc.get("units") or {}
    step, push = u.get("step", "m"), u.get("push", "N s")
    return {"step": "mm" if step == "m" else step, "step_scale": 1e3 if step == "m" else 1.0,
            "push": push}


def rows_of(doc: Mapping) -> list[dict]:
    """One row per incline of the document (steps scaled to the table's unit)."""
    sc = units_of(doc)["step_scale"]
    rows = []
    for e in doc.get("inclines") or []:
        rows.append({"incline_deg": _num(e.get("slope_deg")), "outcome": e.get("outcome"),
                     "max_abs_eigenvalue": _num(e.get("max_abs_eigenvalue")),
                     "gsn": _num(e.get("gait_sensitivity_norm")),
                     "gsn_simulated": _num(e.get("gait_sensitivity_norm_simulated")),
                     "step_down": _scaled(e.get("max_step_down"), sc),
                     "step_up": _scaled(e.get("max_step_up"), sc),
                     "push_forward": _num(e.get("max_push_forward")),
                     "push_backward": _num(e.get("max_push_backward"))})
    return rows


def comparison(rows: list[dict]) -> str:
    """Whether the incline of the smallest max |λ| is also that of the smallest gait
    sensitivity norm (a sentence from the numbers)."""
    both = [r for r in rows if r["max_abs_eigenvalue"] is not None and r["gsn"] is not None]
    if len(both) < 2:
        return ("Fewer than two inclines have both max |λ| and the gait sensitivity norm, so "
                "the two measures cannot be compared here.")
    lam = min(both, key=lambda r: r["max_abs_eigenvalue"])
    gsn = min(both, key=lambda r: r["gsn"])
    if lam is gsn:
        return (f"The incline with the smallest max |λ| ({lam['incline_deg']:g} deg, "
                f"{lam['max_abs_eigenvalue']:.3g}) also has the smallest gait sensitivity "
                f"norm ({gsn['gsn']:.3g}): here the two measures agree on the best incline "
                "(Hobbelen and Wisse 2007 showed max |λ| predicts disturbance rejection "
                "poorly in general).")
    return (f"The incline with the smallest max |λ| ({lam['incline_deg']:g} deg, "
            f"{lam['max_abs_eigenvalue']:.3g}) is not the one with the smallest gait "
            f"sensitivity norm ({gsn['incline_deg']:g} deg, {gsn['gsn']:.3g}): max |λ| "
            "does not rank these inclines by disturbance rejection, as Hobbelen and Wisse "
            "(2007) found.")


def rough_summary(rough: Mapping | None, step_unit: str, step_scale: float) -> dict | None:
    """The rough-floor curve: the first σ at which the mean steps before a fall drops
    below half of ``max_steps`` (None: beyond the largest σ tried)."""
    if not rough:
        return None
    sigmas, means = rough.get("sigmas") or [], rough.get("mean_steps") or []
    max_steps = rough.get("max_steps")
    half = None
    if isinstance(max_steps, (int, float)):
        for s, m in zip(sigmas, means):
            if m is not None and m < max_steps / 2:
                half = round_sig(s * step_scale, 9)
                break
    largest = round_sig(max(sigmas) * step_scale, 9) if sigmas else None
    return {"slope_deg": rough.get("slope_deg"), "max_steps": max_steps,
            "trials": rough.get("trials"), "seed": rough.get("seed"),
            "n_sigmas": len(sigmas), "largest_sigma": largest, "half_sigma": half,
            "unit": step_unit}


def column_summary(column, step_unit: str, step_scale: float) -> dict | None:
    """The largest step down along the maps' incline axis (the design's map column): the
    inclines where the design walks, and the smallest and largest limit there."""
    if not column:
        return None
    walking = [c for c in column if _num(c.get("max_step_down")) is not None]
    out = {"n": len(column), "n_walk": len(walking), "unit": step_unit}
    if walking:
        lo = min(walking, key=lambda c: c["max_step_down"])
        hi = max(walking, key=lambda c: c["max_step_down"])
        degs = [c["slope_deg"] for c in walking]
        out.update(gentlest=max(degs), steepest=min(degs),
                   smallest=round_sig(lo["max_step_down"] * step_scale, 9),
                   smallest_at=lo["slope_deg"],
                   largest=round_sig(hi["max_step_down"] * step_scale, 9),
                   largest_at=hi["slope_deg"])
    return out


def basin_summary(basin: Mapping | None) -> dict | None:
    """The basin slice: incline, grid, returning fraction, the plane's directions."""
    if not basin:
        return None
    return {"slope_deg": basin.get("slope_deg"), "grid": basin.get("grid"),
            "returning_fraction": _num(basin.get("returning_fraction")),
            "u_name": basin.get("u_name"), "v_name": basin.get("v_name")}


def section(stored: StoredDisturbance | NotAvailable) -> tuple[dict, dict[str, bytes]]:
    """(data; figures ``disturb_limits``, ``disturb_rough``, ``disturb_basin``)."""
    if isinstance(stored, NotAvailable):
        return {"available": False, "status": na(stored.reason), "rows": [], "images": []}, {}
    doc = stored.doc
    units = units_of(doc)
    rows = rows_of(doc)
    figs, images = {}, []
    for path, png in stored.images:
        key = FIGURES.get(path)
        im = {"path": path, "figure": None, "caption": CAPTIONS.get(path, path)}
        if png is not None and key is not None:
            figs[key] = png
            im["figure"] = key
        images.append(im)
    status = (f"{DISTURB_FILE} ({len(rows)} required incline(s))"
              + ("" if stored.fresh else " is stale: its figures are of another design or "
                 "other settings (run `pdw disturb --design`)"))
    return {"available": True, "fresh": stored.fresh, "status": status, "rows": rows,
            "units": units, "survival_steps": doc.get("survival_steps"),
            "return_tol": doc.get("return_tol"), "push_phase": doc.get("push_phase"),
            "comparison": comparison(rows),
            "rough": rough_summary(doc.get("rough_floor"), units["step"], units["step_scale"]),
            "basin": basin_summary(doc.get("basin")),
            "column": column_summary(doc.get("map_column"), units["step"], units["step_scale"]),
            "images": images}, figs


def values(stored: StoredDisturbance | NotAvailable) -> dict[str, dict]:
    """The flat values "what changed" compares: the per-incline figures of a fresh document
    (``{"disturbance: <incline> deg <figure>": {"group", "value", "unit"}}``)."""
    if isinstance(stored, NotAvailable) or not stored.fresh:
        return {}
    units = units_of(stored.doc)
    out = {}
    for r in rows_of(stored.doc):
        if r["incline_deg"] is None:
            continue
        for key, name, unit in (("max_abs_eigenvalue", "max |lambda|", ""),
                                ("gsn", "gait sensitivity norm", ""),
                                ("step_down", "largest step down", units["step"]),
                                ("step_up", "largest step up", units["step"]),
                                ("push_forward", "largest push forward", units["push"]),
                                ("push_backward", "largest push backward", units["push"])):
            out[f"disturbance: {r['incline_deg']:g} deg {name}"] = {
                "group": "disturbance", "value": r[key], "unit": unit}
    return out
