"""Section 4, segments and model parameters: both planar legs next to the Table 3-2
nominal and range (deviations, leg mismatch), the hip, the locked legs' alignment (the
thesis's efficiency criterion, from the gate) and each segment's mass properties."""

from __future__ import annotations

from pipeline.design.build import Design, entry_document
from pipeline.model import LEG_NAMES
from pipeline.report.figures import NO_FIGURE_CACHE, FigureCache
from pipeline.report.fmt import stored, stored_vec
from pipeline.report.plots import leg_alignment_figure, segment_figure
from pipeline.report.sections.bom import segment_order
from pipeline.stability.envelope import CheckReport


def parameters(design: Design) -> dict:
    """Both legs' parameters side by side, the hip, the robot mass, the convention."""
    legs = {leg: {n: entry_document(e) for n, e in entries.items()}
            for leg, entries in design.leg_parameters.items()}
    rows = []
    for n in legs["outer"]:
        o, i = legs["outer"][n], legs["inner"][n]
        mm = o["value"] - i["value"]
        scale = o["nominal"] if o.get("nominal") else None
        rows.append({"name": n, "unit": o["unit"], "nominal": o["nominal"], "range": o["range"],
                     "outer": o["value"], "inner": i["value"],
                     "dev_outer": o["deviation"], "dev_inner": i["deviation"],
                     "dev_pct_outer": o["deviation_pct"], "dev_pct_inner": i["deviation_pct"],
                     "in_range_outer": o["in_range"], "in_range_inner": i["in_range"],
                     "mismatch": mm, "mismatch_pct": None if not scale else 100 * mm / scale})
    hip = [{"name": n, **entry_document(e)} for n, e in design.hip_parameters.items()]
    out_of_range = [f"{leg}.{r['name']}" for r in rows for leg in LEG_NAMES
                    if r[f"in_range_{leg}"] is False]
    d = design.derivation
    target = design.bom.targets.total_mass_kg
    return {"rows": rows, "hip": hip,
            "total_mass": {"value": stored(d.total_mass_kg), "unit": "kg",
                           "target": stored(target),
                           "deviation": stored(d.total_mass_kg - target)},
            "convention": {"value": d.convention.value}, "out_of_range": out_of_range}


def section(design: Design, check: CheckReport, figures: FigureCache = NO_FIGURE_CACHE
            ) -> tuple[dict, dict[str, bytes]]:
    """(data: ``params``, ``alignment``, ``segments``; figures, through ``figures``)."""
    figs: dict[str, bytes] = {}
    segs = []
    for s in segment_order(design):
        name, key = s.name.value, f"segment_{s.name.value}"
        length = None if s.length_m is None else stored(s.length_m)
        com = stored_vec(s.props.com_m)
        figs[key] = figures.figure(segment_figure, name, length, [
            {"mass_kg": stored(c.props.mass_kg), "com_m": stored_vec(c.props.com_m)}
            for c in s.contributions], com)
        segs.append({"name": name, "mass_g": 1e3 * stored(s.props.mass_kg),
                     "length_mm": None if length is None else 1e3 * length,
                     "com_mm": [1e3 * c for c in com],
                     "izz": stored(s.props.inertia_com_kg_m2[2, 2]), "figure": key})
    legs = {leg: design.walker.leg(leg) for leg in check.alignments}
    alignment = [{"leg": leg, "offset_mm": 1e3 * a.offset_m, "along_mm": 1e3 * a.along_m}
                 for leg, a in check.alignments.items()]
    if legs:
        figs["alignment"] = figures.figure(leg_alignment_figure, legs, check.alignments)
    return {"params": parameters(design), "alignment": alignment, "segments": segs}, figs
