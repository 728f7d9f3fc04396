"""Section 8, stress: the rows of ``stress.json`` (``pdw stress``; never computed here)
next to the thesis's Table 4-1 peaks they carry (``bom/loads.yaml``), the gate's stress
verdict and the stored field pictures."""

from __future__ import annotations

from pipeline.report.fmt import na
from pipeline.report.inputs import NotAvailable, StoredStress
from pipeline.strength.stress import Row, STRESS_JSON


def row_label(r: Row) -> str:
    """A stress row's name in the report and in "what changed"."""
    return f"{r.part} / {r.component} / {r.method}"


def section(stored: StoredStress | NotAvailable) -> tuple[dict, dict[str, bytes]]:
    """(data: rows, Table 4-1, load; figures ``stress_<k>``)."""
    if isinstance(stored, NotAvailable):
        return {"available": False, "status": na(stored.reason), "rows": [], "thesis": [],
                "images": []}, {}
    rep = stored.report
    rows = []
    for r in rep.rows:
        d = r.detail
        rows.append({"label": row_label(r), "part": r.part, "component": r.component,
                     "method": r.method,
                     "von_mises_mpa": r.value if r.unit == "MPa" else None,
                     "strain": None if r.unit == "MPa" else r.value,
                     "thesis_mpa": r.thesis_mpa, "strength": r.strength,
                     "strength_unit": "MPa" if r.unit == "MPa" else "strain",
                     "safety_factor": r.safety_factor, "passed": r.passed,
                     "converged": d.get("converged"), "relative_change": d.get("relative_change"),
                     "peak_mpa": d.get("peak_mpa"),
                     "max_displacement_mm": d.get("max_displacement_mm")})
    figs, images = {}, []
    for k, (path, png) in enumerate(stored.images):
        im = {"path": path, "figure": None}
        if png is not None:
            figs[f"stress_{k}"] = png
            im["figure"] = f"stress_{k}"
        images.append(im)
    return {"available": True,
            "status": f"{len(rows)} rows from {STRESS_JSON}"
                      f"{'' if rep.passed else ', ' + str(len(rep.failed)) + ' failed'}",
            "load": {"factor": rep.factor, "mass_kg": rep.total_mass_kg, "load_n": rep.load_n,
                     "required": rep.required},
            "rows": rows, "images": images,
            "thesis": [{"part": r.part, "component": r.component, "mpa": r.thesis_mpa}
                       for r in rep.rows if r.thesis_mpa is not None]}, figs
