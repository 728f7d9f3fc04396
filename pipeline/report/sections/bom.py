"""Section 3, the bill of materials: every BOM line (quantity on the robot, spares, unit
and total mass, mass source), the placed mass by source, totals per segment and per
planar leg."""

from __future__ import annotations

from pipeline.design.build import Design
from pipeline.report.fmt import stored
from pipeline.report.plots import mass_share_figure

# printed parts: "measured" once weighed, else modelled from the STL and print settings
_SOURCE_OF_PRINTED = {True: "measured", False: "modelled"}


def segment_order(design: Design) -> list:
    """The segments by name (the order of ``massprops.json``)."""
    return sorted(design.segments.values(), key=lambda s: s.name.value)


def section(design: Design) -> tuple[dict, dict[str, bytes]]:
    """(section data, figures); masses in g in the data."""
    bom = design.bom
    lines = []
    for name in sorted([*bom.bought, *bom.printed]):
        unit_kg = stored(design.unit_props[name].mass_kg)
        if name in bom.printed:
            p = bom.printed[name]
            src = _SOURCE_OF_PRINTED[design.parts[name].fdm.weighed_mass_kg is not None]
            kind, material = "printed", p.material.name
        else:
            p = bom.bought[name]
            src = p.mass_source.value
            kind, material = "bought", "" if p.material is None else p.material.name
        lines.append({"name": name, "kind": kind, "description": p.description,
                      "material": material, "quantity": p.quantity, "spare": p.spare,
                      "unit_g": 1e3 * unit_kg, "total_g": 1e3 * unit_kg * p.quantity,
                      "source": src})
    source_of = {l["name"]: l["source"] for l in lines}
    seg_rows, by_source, seg_source = [], {}, {}
    for s in segment_order(design):
        sname = s.name.value
        seg_rows.append({"name": sname, "mass_g": 1e3 * stored(s.props.mass_kg),
                         "lines": len(s.contributions)})
        ss = seg_source.setdefault(sname, {})
        for c in s.contributions:
            src = source_of.get(c.part, "estimate")
            m = stored(c.props.mass_kg)
            by_source[src] = by_source.get(src, 0.0) + m
            ss[src] = ss.get(src, 0.0) + m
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
    data = {"lines": lines, "shares": shares, "segments": seg_rows, "legs": legs,
            "placed_g": 1e3 * placed, "bom_total_g": sum(l["total_g"] for l in lines),
            "robot_g": 1e3 * stored(design.total_mass_kg),
            "weighed_share_pct": next((s["pct"] for s in shares if s["source"] == "measured"),
                                      0.0)}
    return data, {"mass_share": mass_share_figure(seg_source)}
