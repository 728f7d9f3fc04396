"""Section 7, the 3D (MuJoCo) check against the planar model: ``compare3d.json`` as
``pdw compare3d`` stored it, with its freshness (never computed here)."""

from __future__ import annotations

from typing import Mapping

from pipeline.report.fmt import na
from pipeline.report.inputs import NotAvailable
from pipeline.sim3d.compare3d import COMPARE_FILE, THESIS_ADAMS_RANGE_DEG, StoredComparison


def _leg_lengths(x: Mapping) -> list:
    """[outer-stance, inner-stance] mean step length [m] (None where missing)."""
    lg = x.get("legs") or {}
    return [(lg.get(k) or {}).get("step_length_m") for k in ("outer", "inner")]


def section(comparison: StoredComparison | NotAvailable) -> tuple[dict, dict[str, bytes]]:
    """(data; figure ``threed`` when the PNG is there)."""
    base = {"available": False, "rows": [], "ramps": [], "figure": None,
            "thesis_range_deg": list(THESIS_ADAMS_RANGE_DEG)}
    if isinstance(comparison, NotAvailable):
        return {**base, "status": na(comparison.reason)}, {}
    rows = []
    for r in comparison.rows:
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
              "detail": d.get("detail", "")} for d in comparison.ramps]
    state = ("fresh" if comparison.fresh else
             "stale (computed for another design or code: run `pdw compare3d`)")
    figs = {} if comparison.png is None else {"threed": comparison.png}
    return {**base, "available": True, "fresh": comparison.fresh, "rows": rows, "ramps": ramps,
            "steps": comparison.steps, "figure": "threed" if figs else None,
            "status": f"{COMPARE_FILE}: {state}; {len(rows)} inclines, the 3D model walked up "
                      f"to {comparison.steps} steps on each",
            "planar_bilateral_range_deg": comparison.range_deg("planar_bilateral"),
            "planar_unilateral_range_deg": comparison.range_deg("planar_unilateral"),
            "mujoco_range_deg": comparison.range_deg("mujoco"),
            "trace_slope_deg": comparison.document.get("trace_slope_deg")}, figs
